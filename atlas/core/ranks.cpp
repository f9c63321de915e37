#include "atlas/core/ranks.h"

#include <cstdint>

#include "atlas/core/byte_pack.h"
#include "atlas/core/error.h"

namespace cryoatlas {

namespace {

class SingleRank final : public Ranks {
public:
    int rank() const override { return 0; }
    int size() const override { return 1; }
    std::vector<std::string> allGather(const std::string& bytes) override { return {bytes}; }
    void send(int to, const std::string&) override { noPeer(to); }
    std::string receive(int from) override { noPeer(from); }

private:
    [[noreturn]] static void noPeer(int r) {
        throw UsageError("rank " + std::to_string(r) + " does not exist in a run of 1 process");
    }
};

// The error types that cross ranks, by code; anything else travels as an Error.
enum class Kind : uint8_t { Error, Input, Usage, NotFound, Conflict, Verification, Io, Cancelled, Other };

}  // namespace

Ranks& Ranks::single() {
    static SingleRank r;
    return r;
}

std::string packFailure(std::exception_ptr failure) {
    Kind kind = Kind::Other;
    std::string what = "unknown error", field;
    try {
        std::rethrow_exception(failure);
    } catch (const Error& e) {
        kind = dynamic_cast<const InputError*>(&e)          ? Kind::Input
               : dynamic_cast<const UsageError*>(&e)        ? Kind::Usage
               : dynamic_cast<const NotFoundError*>(&e)     ? Kind::NotFound
               : dynamic_cast<const ConflictError*>(&e)     ? Kind::Conflict
               : dynamic_cast<const VerificationError*>(&e) ? Kind::Verification
               : dynamic_cast<const IoError*>(&e)           ? Kind::Io
               : dynamic_cast<const CancelledError*>(&e)    ? Kind::Cancelled
                                                            : Kind::Error;
        what = e.what();
        field = e.field();
    } catch (const std::exception& e) {
        what = e.what();
    } catch (...) {
    }
    BytePacker p;
    p.put(uint8_t(kind));
    p.put(what);
    p.put(field);
    return p.take();
}

void throwPackedFailure(const std::string& packed) {
    ByteUnpacker u(packed);
    const auto kind = Kind(u.get<uint8_t>());
    const std::string what = u.getString(), field = u.getString();
    switch (kind) {
        case Kind::Input: throw InputError(what, field);
        case Kind::Usage: throw UsageError(what, field);
        case Kind::NotFound: throw NotFoundError(what, field);
        case Kind::Conflict: throw ConflictError(what, field);
        case Kind::Verification: throw VerificationError(what, field);
        case Kind::Io: throw IoError(what, field);
        case Kind::Cancelled: throw CancelledError(what, field);
        case Kind::Error: throw Error(what, field);
        case Kind::Other: break;
    }
    throw std::runtime_error(what);
}

std::vector<std::string> agree(Ranks& ranks, const std::string& payload,
                               std::exception_ptr failure) {
    BytePacker p;
    p.put(uint8_t(failure ? 1 : 0));
    p.put(failure ? packFailure(failure) : payload);
    std::vector<std::string> all = ranks.allGather(p.take());
    std::vector<std::string> out;
    out.reserve(all.size());
    for (const std::string& bytes : all) {
        ByteUnpacker u(bytes);
        const bool failed = u.get<uint8_t>() != 0;
        std::string body = u.getString();
        if (failed) throwPackedFailure(body);
        out.push_back(std::move(body));
    }
    return out;
}

}  // namespace cryoatlas
