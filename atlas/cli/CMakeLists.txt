# The command line (command_line.h): the commands as a library, and two executables over it.
# cryoatlas runs the catalog commands and links no grid code (--as-needed drops OpenVDB, whose
# loading alone costs 60 ms), and executes cryoatlas-full, which has every command, for the rest.
file(GLOB _cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
list(REMOVE_ITEM _cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/catalog_main.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/mpi_main.cpp)
add_library(cryoatlas_cli STATIC ${_cli_sources})
target_include_directories(cryoatlas_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(cryoatlas_cli PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas_cli PUBLIC cryoatlas::app cryoatlas::server CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(cryoatlas-full main.cpp)
target_compile_options(cryoatlas-full PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas-full PRIVATE cryoatlas_cli)

add_executable(cryoatlas catalog_main.cpp)
target_compile_options(cryoatlas PRIVATE ${CRYOATLAS_WARNINGS})
target_link_libraries(cryoatlas PRIVATE cryoatlas_cli)
target_link_options(cryoatlas PRIVATE LINKER:--as-needed)
add_dependencies(cryoatlas cryoatlas-full)

# cryoatlas-mpi: the commands an MPI job shares (mpi_main.cpp); only it links MPI.
if(CRYOATLAS_WITH_MPI)
    add_executable(cryoatlas-mpi mpi_main.cpp)
    target_compile_options(cryoatlas-mpi PRIVATE ${CRYOATLAS_WARNINGS})
    target_link_libraries(cryoatlas-mpi PRIVATE cryoatlas_cli cryoatlas::mpi)
endif()
