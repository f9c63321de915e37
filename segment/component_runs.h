// The pieces of the run-based connected-component labelling (components.cpp) that more than one
// labelling needs: the in-memory labelling of a whole mask, and the streaming one by z-slabs
// (slab_components.h), which joins the runs of a slab's first plane to the previous slab's last
// plane exactly as the in-memory labelling joins the rows of consecutive z. Both join the pairs
// of runs that touch under the shared neighbour table and tolerance (the in-memory labelling
// finds the overlapping pairs of tolerance 0 from the rows' mask words, which gives the same
// pairs as the touching-run merge), which is what keeps both partitions identical. Internal to
// segment.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "atlas/core/mask.h"
#include "atlas/core/parallel.h"
#include "segment/components.h"

namespace cryoatlas::segment {

/// A neighbour row already scanned in raster order, at (y + dy, z + dz), and the x tolerance at
/// which runs of the two rows touch (0: overlapping x, 1: diagonal too).
struct NeighbourRow {
    int64_t dy;
    int64_t dz;
    uint32_t tolerance;
};

/// The earlier rows a row is joined to under `c`: rows (y-1, z) and (y, z-1) with tolerance 0
/// for 6-connectivity and 1 for 18 and 26; rows (y-1, z-1) and (y+1, z-1) with tolerance 0 for
/// 18 and 1 for 26 (none for 6).
std::vector<NeighbourRow> neighbourRows(Connectivity c);

/// Calls touch(i, j) for every pair of runs a[i], b[j] (each list sorted by x, disjoint) that
/// touch at `tolerance`, in merge order: i and j never decrease, so a caller may cache per-run
/// work across consecutive calls. Advances the run ending first, so a run is compared only with
/// the runs it may touch.
template <class Touch>
inline void forEachTouchingPair(const ComponentRun* a, int64_t na, const ComponentRun* b,
                                int64_t nb, uint32_t tolerance, Touch&& touch) {
    int64_t i = 0, j = 0;
    while (i < na && j < nb) {
        const ComponentRun ra = a[i], rb = b[j];
        if (uint64_t(ra.x1) + tolerance > rb.x0 && uint64_t(rb.x1) + tolerance > ra.x0) touch(i, j);
        if (ra.x1 < rb.x1)
            ++i;
        else
            ++j;
    }
}

/// Union-find root with path halving; parent[i] <= i is kept when every link puts the larger
/// root under the smaller, so roots are the smallest element of their set.
template <class Index>
inline Index findRoot(Index* parent, Index x) {
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

/// Sets bits [x0, x1) of a row (x0 < x1).
inline void setBits(uint64_t* row, int64_t x0, int64_t x1) {
    int64_t w0 = x0 >> 6;
    const int64_t w1 = (x1 - 1) >> 6;
    const uint64_t first = ~uint64_t(0) << (x0 & 63);
    const uint64_t last = ~uint64_t(0) >> (63 - ((x1 - 1) & 63));
    if (w0 == w1) {
        row[w0] |= first & last;
        return;
    }
    row[w0++] |= first;
    for (; w0 < w1; ++w0) row[w0] = ~uint64_t(0);
    row[w1] |= last;
}

/// ORs into `out` (the labelling's dims) every run whose label satisfies paint(label); rows in
/// parallel, each written by one thread, so the result is independent of threads.
template <class Paint>
void paintRuns(const ComponentRuns& t, Mask& out, Paint&& paint, bool threaded) {
    const int64_t ny = t.dims[1];
    parallelChunks(
        0, out.rowCount(), 1024,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r) {
                uint64_t* row = out.row(r % ny, r / ny);
                for (int64_t i = t.rowStart[size_t(r)]; i < t.rowStart[size_t(r + 1)]; ++i) {
                    const ComponentRun& run = t.runs[size_t(i)];
                    if (paint(run.label)) setBits(row, run.x0, run.x1);
                }
            }
        },
        threaded);
}

/// The seeds of a Seeds or RemoveSeeds choice: the voxel seeds, then the world seeds converted
/// under `geometry`. InputError when there are none.
std::vector<VoxelIndex> choiceSeeds(const ComponentChoice& choice, const Geometry& geometry);

/// InputError naming the seed when it lies outside a volume of `dims`.
void checkSeedInside(const VoxelIndex& seed, const Dims& dims);

/// The InputError for a seed on a background voxel.
[[noreturn]] void throwSeedOnBackground(const VoxelIndex& seed);

/// InputError when a MinimumSize or NLargest choice has a number below 1.
void checkChoiceNumbers(const ComponentChoice& choice);

/// The order in which Largest and NLargest pick components: larger first, ties by the lower
/// raster-order id. A total order, so the choice is unique.
inline bool rankedBefore(int64_t sizeA, int64_t idA, int64_t sizeB, int64_t idB) {
    return sizeA != sizeB ? sizeA > sizeB : idA < idB;
}

}  // namespace cryoatlas::segment
