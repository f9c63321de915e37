// The processes that share one run, each taking a part of the volume's z range (MPI ranks; one
// process alone is rank 0 of 1). segment and atlas/app speak to them through this interface;
// atlas/mpi backs it with MPI, and tests back it with threads. Every rank calls the collective
// operations in the same order.
//
// Errors. A rank that fails between two collectives must still take part in the next one, or the
// others wait for ever: agree() is the collective that carries a failure. Each rank gives its
// payload or the error it caught; when any rank failed, every rank throws the first failure (by
// rank) with its type, message and field, so all leave the run at the same point with the same
// error line.
#pragma once

#include <exception>
#include <string>
#include <vector>

namespace cryoatlas {

class Ranks {
public:
    virtual ~Ranks() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;

    /// Collective: every rank's bytes, in rank order, on every rank.
    virtual std::vector<std::string> allGather(const std::string& bytes) = 0;
    /// Point to point, blocking until the receiver has the bytes or buffered them.
    virtual void send(int to, const std::string& bytes) = 0;
    /// The next bytes that rank `from` sent to this rank.
    virtual std::string receive(int from) = 0;

    /// One process: rank 0 of 1 (its allGather returns its own bytes; send and receive throw).
    static Ranks& single();
};

/// Collective allGather that carries failures (see the file comment): `failure` is the error
/// this rank caught since the last collective, or null. Returns every rank's payload when none
/// failed; otherwise throws the first failure on every rank.
std::vector<std::string> agree(Ranks& ranks, const std::string& payload,
                               std::exception_ptr failure = nullptr);

/// A failure packed for another rank and thrown there again (agree() and point-to-point
/// protocols that carry an error instead of data).
std::string packFailure(std::exception_ptr failure);
[[noreturn]] void throwPackedFailure(const std::string& packed);

}  // namespace cryoatlas
