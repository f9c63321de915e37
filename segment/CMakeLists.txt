file(GLOB _segment_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
cryoatlas_module(segment ${_segment_sources})
target_link_libraries(cryoatlas_segment
    PUBLIC cryoatlas::core nlohmann_json::nlohmann_json
    PRIVATE cryoatlas::schema Eigen3::Eigen)
