cryoatlas_module(core
    bit_count.cpp
    chunked_zstd.cpp
    error.h
    geometry.cpp
    hash.cpp
    image_file.cpp
    json_file.cpp
    json_schema.cpp
    log.cpp
    mask.cpp
    mask_grid.cpp
    mask_stats.cpp
    parallel.cpp
    progress.cpp
    ranks.cpp
    row_spool.cpp
    slab_reader.cpp
    text.cpp
    uninitialised_allocator.cpp
    volume.cpp
    voxel.cpp
)
target_link_libraries(cryoatlas_core
    PUBLIC glm::glm TBB::tbb nlohmann_json::nlohmann_json OpenVDB::openvdb
    PRIVATE OpenSSL::Crypto ZLIB::ZLIB zstd::libzstd_shared ${CMAKE_DL_LIBS})

# OpenImageIO is loaded at run time from this plugin (see image_file.h for why), which lands
# beside the executables so that they find it wherever the build tree is. Whatever links core
# may read or write an image, so the plugin is built whenever core is.
add_library(cryoatlas_imageio MODULE imageio/image_plugin_oiio.cpp)
target_include_directories(cryoatlas_imageio PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(cryoatlas_imageio PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas_imageio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(cryoatlas_imageio PROPERTIES
    PREFIX "lib" OUTPUT_NAME cryoatlas_imageio
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
    CXX_VISIBILITY_PRESET hidden)
add_dependencies(cryoatlas_core cryoatlas_imageio)
target_compile_definitions(cryoatlas_core PRIVATE
    CRYOATLAS_PLUGIN_BUILD_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
