// Plain values and vectors of plain values packed into bytes and read back, for what ranks
// exchange (ranks.h): the same machine kind on both ends, so no byte order or versioning. A read
// past the end throws UsageError (a protocol bug, not bad input).
#pragma once

#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "atlas/core/error.h"

namespace cryoatlas {

class BytePacker {
public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        mBytes.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    template <class T>
    void put(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        put(uint64_t(v.size()));
        mBytes.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
    void put(const std::string& s) {
        put(uint64_t(s.size()));
        mBytes.append(s);
    }
    std::string take() { return std::move(mBytes); }

private:
    std::string mBytes;
};

class ByteUnpacker {
public:
    explicit ByteUnpacker(const std::string& bytes) : mBytes(bytes) {}

    template <class T>
    T get() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        std::memcpy(&v, take(sizeof(T)), sizeof(T));
        return v;
    }
    template <class T>
    std::vector<T> getVector() {
        const auto n = get<uint64_t>();
        if (n > (mBytes.size() - mAt) / sizeof(T)) overrun(n * sizeof(T));
        std::vector<T> v(n);
        if (n) std::memcpy(v.data(), take(n * sizeof(T)), n * sizeof(T));
        return v;
    }
    std::string getString() {
        const auto n = get<uint64_t>();
        const char* p = take(n);
        return std::string(p, n);
    }
    bool done() const { return mAt == mBytes.size(); }

private:
    const char* take(size_t n) {
        if (n > mBytes.size() - mAt) overrun(n);
        const char* p = mBytes.data() + mAt;
        mAt += n;
        return p;
    }
    [[noreturn]] void overrun(size_t n) const {
        throw UsageError("unpacking " + std::to_string(n) + " bytes at offset " +
                         std::to_string(mAt) + " of " + std::to_string(mBytes.size()));
    }

    const std::string& mBytes;
    size_t mAt = 0;
};

}  // namespace cryoatlas
