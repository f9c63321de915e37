cryoatlas_module(core
    error.h
    geometry.cpp
    hash.cpp
    json_schema.cpp
    log.cpp
    mask.cpp
    mask_grid.cpp
    mask_stats.cpp
    parallel.cpp
    progress.cpp
    text.cpp
    volume.cpp
    voxel.cpp
)
target_link_libraries(cryoatlas_core
    PUBLIC glm::glm TBB::tbb nlohmann_json::nlohmann_json OpenVDB::openvdb
    PRIVATE OpenSSL::Crypto ZLIB::ZLIB)
