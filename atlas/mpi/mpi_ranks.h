// The processes of an MPI job as Ranks (core/ranks.h): MPI_COMM_WORLD, initialised and finalised
// by one MpiSession per process (made first thing in main, before any thread starts). The
// atlas/mpi module is built with CRYOATLAS_WITH_MPI; nothing else links MPI.
#pragma once

#include <memory>

#include "atlas/core/ranks.h"

namespace cryoatlas::mpi {

class MpiSession {
public:
    /// MPI_Init_thread (serialized); IoError when MPI cannot start.
    MpiSession(int* argc, char*** argv);
    ~MpiSession();  ///< MPI_Finalize
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;

    Ranks& ranks();

private:
    std::unique_ptr<Ranks> mRanks;
};

}  // namespace cryoatlas::mpi
