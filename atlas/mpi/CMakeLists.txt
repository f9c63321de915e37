# Ranks (core/ranks.h) over MPI, for cryoatlas-mpi (atlas/cli/mpi_main.cpp).
cryoatlas_module(mpi mpi_ranks.cpp)
target_link_libraries(cryoatlas_mpi PUBLIC cryoatlas::core PRIVATE MPI::MPI_C)
# The C API only: mpi.h from C++ would pull the deprecated C++ bindings, which MPI_C does not link.
target_compile_definitions(cryoatlas_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
