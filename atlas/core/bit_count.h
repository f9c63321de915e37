// Counting set bits where it is hot (mask voxel counts, statistics, the run labelling): the
// default x86-64 target has no POPCNT instruction, so std::popcount compiles to a call into
// libgcc (__popcountdi2 was 5 to 9% of a recipe's profile). CRYOATLAS_POPCNT_CLONES gives a
// function a second body built for POPCNT, which the loader picks on CPUs that have it (GCC and
// clang function multi-versioning); elsewhere the default body runs, with the same results.
#pragma once

#include <cstddef>
#include <cstdint>

// Sanitizer builds keep one body: their runtime starts after the loader runs the resolvers.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CRYOATLAS_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define CRYOATLAS_SANITIZED 1
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(CRYOATLAS_SANITIZED)
#define CRYOATLAS_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define CRYOATLAS_POPCNT_CLONES
#endif

namespace cryoatlas {

/// The set bits of words[0 .. n).
int64_t countBits(const uint64_t* words, size_t n);

}  // namespace cryoatlas
