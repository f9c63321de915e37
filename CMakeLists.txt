cmake_minimum_required(VERSION 3.25)
# C as well: ITK's CMake config (the peer of tests/itk and bench/) runs FindHDF5, which needs it.
project(cryoatlas VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Debug, Release, RelWithDebInfo or Sanitize" FORCE)
endif()

option(CRYOATLAS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CRYOATLAS_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(CRYOATLAS_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz.sh)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

include(cmake/CryoatlasOptions.cmake)
include(cmake/CryoatlasDependencies.cmake)

# One static library per module (DESIGN.md section 2); the repository root is the include root,
# so headers are included as "ingest/nrrd.h" or "atlas/core/volume.h".
add_subdirectory(atlas/core)
add_subdirectory(schema)
add_subdirectory(ingest)
add_subdirectory(segment)
add_subdirectory(store)
add_subdirectory(render)
add_subdirectory(interop)
add_subdirectory(atlas/app)
add_subdirectory(atlas/server)
if(CRYOATLAS_WITH_MPI)
    add_subdirectory(atlas/mpi)
endif()
add_subdirectory(atlas/cli)

if(CRYOATLAS_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(CRYOATLAS_BUILD_BENCH)
    add_subdirectory(bench)
endif()
if(CRYOATLAS_BUILD_FUZZ)
    add_subdirectory(fuzz)
endif()
