# Benchmarks print figures (ours beside a peer's, measured in the same run, and their ratio).
# They are not tests; run them by hand: ./build/bin/bench_<name>.
function(cryoatlas_bench name)
    add_executable(bench_${name} ${name}.cpp)
    target_compile_options(bench_${name} PRIVATE ${CRYOATLAS_WARNINGS})
    target_include_directories(bench_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(bench_${name} PRIVATE CRYOATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_libraries(bench_${name} PRIVATE ${ARGN})
    if(CRYOATLAS_BUILD_TESTS)
        add_test(NAME bench_${name}.arguments
                 COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:bench_${name}>
                         -P ${CMAKE_CURRENT_SOURCE_DIR}/check_arguments.cmake)
        set_tests_properties(bench_${name}.arguments PROPERTIES LABELS bench TIMEOUT 30)
    endif()
endfunction()

cryoatlas_bench(ingest_throughput cryoatlas::ingest)
cryoatlas_bench(classify cryoatlas::segment cryoatlas::ingest)
cryoatlas_bench(morphology cryoatlas::segment OpenVDB::openvdb)
cryoatlas_bench(components cryoatlas::segment OpenVDB::openvdb)
# ITK's ConnectedComponentImageFilter is its second peer where ITK is found.
if(TARGET cryoatlas::itk_peer)
    target_link_libraries(bench_components PRIVATE cryoatlas::itk_peer)
    target_compile_definitions(bench_components PRIVATE CRYOATLAS_HAVE_ITK=1)
endif()
cryoatlas_bench(recipe cryoatlas::segment cryoatlas::ingest)
cryoatlas_bench(entry_blob cryoatlas::core cryoatlas::ingest)
cryoatlas_bench(atlas_ls cryoatlas::store)
target_compile_definitions(bench_atlas_ls PRIVATE CRYOATLAS_BINARY="$<TARGET_FILE:cryoatlas>")
add_dependencies(bench_atlas_ls cryoatlas)
cryoatlas_bench(render cryoatlas::render cryoatlas::ingest cryoatlas::segment)
# Ours against OpenVDB's LevelSetRayIntersector on topologyToLevelSet level sets of the same masks.
cryoatlas_bench(render_peer cryoatlas::render cryoatlas::segment cryoatlas::ingest
    OpenVDB::openvdb TBB::tbb)
# Ours against the mesh route: export's meshes of the same masks traced by Embree 3; built only
# where Embree is found.
if(TARGET embree)
    cryoatlas_bench(render_mesh_peer cryoatlas::render cryoatlas::segment cryoatlas::ingest
        cryoatlas::interop OpenVDB::openvdb TBB::tbb embree)
endif()
# Fill between slices on 512 x 512 x 200 from 40 key slices, against the goal of 1 s on 2 cores.
cryoatlas_bench(slice_interpolation cryoatlas::segment)
# Segment operations (fill holes, binary median, ball dilation, connected components) against
# ITK 5.2's filters on the same mask; built only where ITK is found (the itk_peer target).
if(TARGET cryoatlas::itk_peer)
    cryoatlas_bench(segment_peers cryoatlas::segment OpenVDB::openvdb cryoatlas::itk_peer)
endif()
# The HTTP API on the real `cryoatlas serve` process over loopback: slices, previews, renders,
# jobs and a bounded load test, each beside its goal.
cryoatlas_bench(server cryoatlas::app PkgConfig::HTTPLIB)
target_compile_definitions(bench_server PRIVATE CRYOATLAS_BINARY="$<TARGET_FILE:cryoatlas>")
add_dependencies(bench_server cryoatlas)
# Out of core: the full-resolution Visible Human's grid as a phantom into an atlas, and .raw
# slices of it ingested, each as a whole process, against the disk's direct read bandwidth.
cryoatlas_bench(scale cryoatlas::app)
# Blosc (libblosc-dev, which OpenVDB depends on) and zstd for the bricked layout it compares.
find_path(BLOSC_INCLUDE_DIR blosc.h REQUIRED)
find_library(BLOSC_LIBRARY blosc REQUIRED)
target_include_directories(bench_scale PRIVATE ${BLOSC_INCLUDE_DIR})
target_link_libraries(bench_scale PRIVATE ${BLOSC_LIBRARY} zstd::libzstd_shared)
target_compile_definitions(bench_scale PRIVATE CRYOATLAS_BINARY="$<TARGET_FILE:cryoatlas>")
add_dependencies(bench_scale cryoatlas)
# Across processes: the 6-step recipe by `mpirun -np N cryoatlas-mpi commit` against one
# process, strong scaling at 1 and 2 processes and weak scaling at 1 .. 4.
if(CRYOATLAS_WITH_MPI)
    cryoatlas_bench(mpi nlohmann_json::nlohmann_json)
    target_compile_definitions(bench_mpi PRIVATE CRYOATLAS_BINARY="$<TARGET_FILE:cryoatlas>"
                                                 CRYOATLAS_MPI_BINARY="$<TARGET_FILE:cryoatlas-mpi>")
    add_dependencies(bench_mpi cryoatlas cryoatlas-mpi)
endif()
