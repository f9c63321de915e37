file(GLOB _ingest_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
cryoatlas_module(ingest ${_ingest_sources})
target_link_libraries(cryoatlas_ingest
    PUBLIC cryoatlas::core nlohmann_json::nlohmann_json
    PRIVATE ZLIB::ZLIB Eigen3::Eigen ${CMAKE_DL_LIBS})

# OpenImageIO is loaded at run time from this plugin (see image_file.h for why), which lands
# beside the executables so that they find it wherever the build tree is.
add_library(cryoatlas_imageio MODULE imageio/image_plugin_oiio.cpp)
target_include_directories(cryoatlas_imageio PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(cryoatlas_imageio PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas_imageio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(cryoatlas_imageio PROPERTIES
    PREFIX "lib" OUTPUT_NAME cryoatlas_imageio
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
    CXX_VISIBILITY_PRESET hidden)
add_dependencies(cryoatlas_ingest cryoatlas_imageio)
target_compile_definitions(cryoatlas_ingest PRIVATE
    CRYOATLAS_PLUGIN_BUILD_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
