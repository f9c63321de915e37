#include "atlas/mpi/mpi_ranks.h"

#include <mpi.h>

#include <cstdint>
#include <limits>

#include "atlas/core/error.h"

namespace cryoatlas::mpi {

namespace {

void check(int rc, const char* what) {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int n = 0;
    MPI_Error_string(rc, text, &n);
    throw IoError(std::string(what) + " failed: " + std::string(text, size_t(n)));
}

// Messages larger than an int's count go as that many bytes in pieces of kPiece.
constexpr int64_t kPiece = int64_t(1) << 30;
constexpr int kTag = 7;

class WorldRanks final : public Ranks {
public:
    WorldRanks() {
        check(MPI_Comm_rank(MPI_COMM_WORLD, &mRank), "MPI_Comm_rank");
        check(MPI_Comm_size(MPI_COMM_WORLD, &mSize), "MPI_Comm_size");
    }
    int rank() const override { return mRank; }
    int size() const override { return mSize; }

    std::vector<std::string> allGather(const std::string& bytes) override {
        if (bytes.size() > size_t(std::numeric_limits<int>::max()))
            throw UsageError("allGather of " + std::to_string(bytes.size()) +
                             " bytes: more than one collective takes");
        const int mine = int(bytes.size());
        std::vector<int> counts(static_cast<size_t>(mSize)), offsets(static_cast<size_t>(mSize));
        check(MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD),
              "MPI_Allgather");
        int64_t total = 0;
        for (int r = 0; r < mSize; ++r) {
            offsets[size_t(r)] = int(total);
            total += counts[size_t(r)];
        }
        if (total > std::numeric_limits<int>::max())
            throw UsageError("allGather of " + std::to_string(total) +
                             " bytes in all: more than one collective takes");
        std::string all(size_t(total), '\0');
        check(MPI_Allgatherv(bytes.data(), mine, MPI_BYTE, all.data(), counts.data(),
                             offsets.data(), MPI_BYTE, MPI_COMM_WORLD),
              "MPI_Allgatherv");
        std::vector<std::string> out;
        for (int r = 0; r < mSize; ++r)
            out.push_back(all.substr(size_t(offsets[size_t(r)]), size_t(counts[size_t(r)])));
        return out;
    }

    void send(int to, const std::string& bytes) override {
        const auto n = uint64_t(bytes.size());
        check(MPI_Send(&n, 1, MPI_UINT64_T, to, kTag, MPI_COMM_WORLD), "MPI_Send");
        for (uint64_t at = 0; at < n; at += uint64_t(kPiece)) {
            const int count = int(std::min<uint64_t>(uint64_t(kPiece), n - at));
            check(MPI_Send(bytes.data() + at, count, MPI_BYTE, to, kTag, MPI_COMM_WORLD), "MPI_Send");
        }
    }

    std::string receive(int from) override {
        uint64_t n = 0;
        check(MPI_Recv(&n, 1, MPI_UINT64_T, from, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
              "MPI_Recv");
        std::string out(size_t(n), '\0');
        for (uint64_t at = 0; at < n; at += uint64_t(kPiece)) {
            const int count = int(std::min<uint64_t>(uint64_t(kPiece), n - at));
            check(MPI_Recv(out.data() + at, count, MPI_BYTE, from, kTag, MPI_COMM_WORLD,
                           MPI_STATUS_IGNORE),
                  "MPI_Recv");
        }
        return out;
    }

private:
    int mRank = 0, mSize = 1;
};

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
    int provided = 0;
    // Serialized: the run calls MPI from whichever thread runs it (a task arena's), one at a time.
    check(MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
    if (provided < MPI_THREAD_SERIALIZED) {
        MPI_Finalize();
        throw IoError("this MPI library does not let a process call it from more than one thread");
    }
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    mRanks = std::make_unique<WorldRanks>();
}

MpiSession::~MpiSession() {
    mRanks.reset();
    MPI_Finalize();
}

Ranks& MpiSession::ranks() { return *mRanks; }

}  // namespace cryoatlas::mpi
