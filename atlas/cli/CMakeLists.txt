# The cryoatlas executable: flag parsing and text output over atlas/app.
file(GLOB _cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cryoatlas ${_cli_sources})
target_compile_options(cryoatlas PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas PRIVATE cryoatlas::app cryoatlas::server CLI11::CLI11 nlohmann_json::nlohmann_json)
