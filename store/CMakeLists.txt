file(GLOB _store_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
cryoatlas_module(store ${_store_sources})
target_link_libraries(cryoatlas_store
    PUBLIC cryoatlas::core nlohmann_json::nlohmann_json
    PRIVATE cryoatlas::schema SQLite::SQLite3)
