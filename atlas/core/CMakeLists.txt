cryoatlas_module(core
    error.h
    geometry.cpp
    hash.cpp
    log.cpp
    mask.cpp
    parallel.cpp
    progress.cpp
    text.cpp
    volume.cpp
    voxel.cpp
)
target_link_libraries(cryoatlas_core
    PUBLIC glm::glm TBB::tbb
    PRIVATE OpenSSL::Crypto)
