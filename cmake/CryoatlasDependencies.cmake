# Every dependency is a Debian 12 package (scripts/install-deps.sh installs them).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)

find_package(TBB REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(glm REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenSSL REQUIRED)
find_package(ZLIB REQUIRED)
# zstd (libzstd-dev ships a CMake config): the codec of the entry blobs (atlas/core/mask_grid.h).
find_package(zstd 1.4 REQUIRED CONFIG)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenImageIO REQUIRED)
# glTF 2.0 export (interop); Debian ships tinygltf as a shared library with a CMake config.
find_package(TinyGLTF REQUIRED)

# Debian's OpenImageIO config names /usr/include/opencv4 as an include directory even though
# OpenImageIO's headers never need it; configuring fails when it is absent, so drop it.
foreach(_oiio_target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
    if(TARGET ${_oiio_target})
        foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
            get_target_property(_dirs ${_oiio_target} ${_prop})
            if(_dirs)
                list(FILTER _dirs EXCLUDE REGEX "opencv4")
                set_target_properties(${_oiio_target} PROPERTIES ${_prop} "${_dirs}")
            endif()
        endforeach()
    endif()
endforeach()

if(CRYOATLAS_BUILD_TESTS)
    find_package(GTest REQUIRED)
endif()

# ITK (Debian's libinsighttoolkit5-dev) is the peer of the differential tests (tests/itk) and of
# the segment benchmarks; no library of the project links it. scripts/install-deps.sh installs it;
# without it those tests and benchmarks are not built, and configuring says so.
if(CRYOATLAS_BUILD_TESTS OR CRYOATLAS_BUILD_BENCH)
    set(CRYOATLAS_ITK_COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIONIFTI ITKIOMeta
        ITKBinaryMathematicalMorphology ITKMathematicalMorphology ITKLabelMap
        ITKConnectedComponents ITKDistanceMap ITKSmoothing ITKImageIntensity ITKThresholding)
    find_package(ITK 5.2 QUIET COMPONENTS ${CRYOATLAS_ITK_COMPONENTS})
    if(ITK_FOUND)
        # One imported target for the peer code, so no ITK include path leaks into the project.
        add_library(cryoatlas_itk_peer INTERFACE)
        add_library(cryoatlas::itk_peer ALIAS cryoatlas_itk_peer)
        target_include_directories(cryoatlas_itk_peer SYSTEM INTERFACE ${ITK_INCLUDE_DIRS})
        target_link_libraries(cryoatlas_itk_peer INTERFACE ${ITK_LIBRARIES})
    else()
        message(WARNING "ITK 5.2 not found (libinsighttoolkit5-dev): tests/itk and the ITK peers "
                        "of bench/ are not built")
    endif()
endif()

# Embree 3 (Debian's libembree-dev ships embree-config.cmake, target `embree`) traces the meshes of
# the mesh-route peer of the renderer benchmark (bench/render_mesh_peer.cpp); nothing else uses it.
if(CRYOATLAS_BUILD_BENCH)
    find_package(embree 3 CONFIG QUIET)
    if(NOT embree_FOUND)
        message(WARNING "Embree 3 not found (libembree-dev): bench_render_mesh_peer is not built")
    endif()
endif()

# MPI (Debian's libopenmpi-dev and openmpi-bin) runs recipes across processes: atlas/mpi and the
# cryoatlas-mpi executable. CRYOATLAS_WITH_MPI is on by default where MPI is found; without it
# nothing else changes (one process runs everything, and the MPI tests are not built).
find_package(MPI QUIET COMPONENTS C)
option(CRYOATLAS_WITH_MPI "Build atlas/mpi and cryoatlas-mpi (needs MPI: libopenmpi-dev)" ${MPI_C_FOUND})
if(CRYOATLAS_WITH_MPI AND NOT MPI_C_FOUND)
    message(FATAL_ERROR "CRYOATLAS_WITH_MPI is on but MPI was not found; install libopenmpi-dev "
                        "and openmpi-bin (scripts/install-deps.sh does) or configure with "
                        "-DCRYOATLAS_WITH_MPI=OFF")
elseif(NOT CRYOATLAS_WITH_MPI)
    message(WARNING "MPI not used (libopenmpi-dev not found or CRYOATLAS_WITH_MPI=OFF): "
                    "cryoatlas-mpi and its tests are not built")
endif()
