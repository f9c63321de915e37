#include "atlas/core/bit_count.h"

#include <bit>

namespace cryoatlas {

CRYOATLAS_POPCNT_CLONES int64_t countBits(const uint64_t* words, size_t n) {
    int64_t count = 0;
    for (size_t i = 0; i < n; ++i) count += std::popcount(words[i]);
    return count;
}

}  // namespace cryoatlas
