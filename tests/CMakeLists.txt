include(GoogleTest)

# One test executable per module: tests/<module>/*_test.cpp. Each test binary knows where the
# repository and the real data live (CRYOATLAS_DATA overrides the data path at run time).
function(cryoatlas_test_suite module)
    file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
    if(NOT _sources)
        return()
    endif()
    set(_target cryoatlas_${module}_tests)
    add_executable(${_target} ${_sources})
    target_compile_options(${_target} PRIVATE ${CRYOATLAS_WARNINGS})
    target_include_directories(${_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${_target} PRIVATE
        CRYOATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        CRYOATLAS_BINARY="$<TARGET_FILE:cryoatlas>")
    target_link_libraries(${_target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    if(module STREQUAL "cli" OR module STREQUAL "realdata" OR module STREQUAL "server")
        add_dependencies(${_target} cryoatlas)
    endif()
    gtest_discover_tests(${_target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module})
endfunction()

cryoatlas_test_suite(core cryoatlas::core ZLIB::ZLIB)
cryoatlas_test_suite(ingest cryoatlas::ingest)
cryoatlas_test_suite(segment cryoatlas::segment OpenVDB::openvdb)
cryoatlas_test_suite(store cryoatlas::store cryoatlas::schema SQLite::SQLite3)
cryoatlas_test_suite(integration cryoatlas::ingest cryoatlas::segment)
cryoatlas_test_suite(render cryoatlas::render cryoatlas::ingest cryoatlas::segment)
cryoatlas_test_suite(interop cryoatlas::interop cryoatlas::ingest cryoatlas::core TinyGLTF::TinyGLTF)
cryoatlas_test_suite(app cryoatlas::app)
# The HTTP API against a server on 127.0.0.1, driven by cpp-httplib's client.
cryoatlas_test_suite(server cryoatlas::server cryoatlas::app PkgConfig::HTTPLIB)
cryoatlas_test_suite(cli cryoatlas::core cryoatlas::ingest nlohmann_json::nlohmann_json SQLite::SQLite3)
# Walkthroughs on ../shared/data (frog, Visible Human CT head and colour slice): each test skips
# with "skipped: no real data" when the data is absent.
cryoatlas_test_suite(realdata cryoatlas::core cryoatlas::ingest cryoatlas::segment nlohmann_json::nlohmann_json)
# Differential tests against ITK (segment operations as partitions or exact masks, and interop
# conformance of the NRRD, NIfTI and MetaImage files both sides write).
# mpirun -np 1 .. 4 cryoatlas-mpi as a user runs it (tests/mpi); built without MPI too, where
# its tests skip saying why.
cryoatlas_test_suite(mpi cryoatlas::core nlohmann_json::nlohmann_json)
if(CRYOATLAS_WITH_MPI)
    target_compile_definitions(cryoatlas_mpi_tests PRIVATE
        CRYOATLAS_MPI_BINARY="$<TARGET_FILE:cryoatlas-mpi>")
    add_dependencies(cryoatlas_mpi_tests cryoatlas cryoatlas-mpi)
else()
    target_compile_definitions(cryoatlas_mpi_tests PRIVATE CRYOATLAS_MPI_BINARY="")
    add_dependencies(cryoatlas_mpi_tests cryoatlas)
endif()
if(TARGET cryoatlas::itk_peer)
    cryoatlas_test_suite(itk cryoatlas::segment cryoatlas::ingest cryoatlas::interop cryoatlas::itk_peer)
endif()
