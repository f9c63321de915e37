#include "segment/components.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "atlas/core/bit_count.h"
#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/component_runs.h"

namespace cryoatlas::segment {

namespace {

using Run = ComponentRun;

using RunLabelling = ComponentRuns;

// Run starts and ends of one word: bit p of `starts` set where voxel p is set and p - 1 is not,
// bit p of `ends` set where p is clear and p - 1 set (the run ended at p, exclusive).
struct Edges {
    uint64_t starts;
    uint64_t ends;
};
inline Edges edges(uint64_t w, uint64_t carry) {
    const uint64_t shifted = (w << 1) | carry;
    return {w & ~shifted, ~w & shifted};
}

/// The runs that start in a row of `words` words.
CRYOATLAS_POPCNT_CLONES int64_t runStarts(const uint64_t* row, int64_t words) {
    int64_t n = 0;
    uint64_t carry = 0;
    for (int64_t i = 0; i < words; ++i) {
        n += std::popcount(edges(row[i], carry).starts);
        carry = row[i] >> 63;
    }
    return n;
}

void extractRuns(const Mask& mask, RunLabelling& out, bool threaded) {
    const int64_t words = mask.wordsPerRow(), ny = mask.dim(1), rows = mask.rowCount();
    constexpr int64_t kRowGrain = 1024;
    out.rowStart.assign(size_t(rows + 1), 0);
    parallelChunks(
        0, rows, kRowGrain,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r)
                out.rowStart[size_t(r + 1)] = runStarts(mask.row(r % ny, r / ny), words);
        },
        threaded);
    for (int64_t r = 0; r < rows; ++r) out.rowStart[size_t(r + 1)] += out.rowStart[size_t(r)];
    const int64_t total = out.rowStart[size_t(rows)];
    if (total >= int64_t(std::numeric_limits<uint32_t>::max()))
        throw InputError("mask " + formatDims(mask.dims()) + " has " + std::to_string(total) +
                         " runs of set voxels; connected components handles fewer than 2^32 - 1");
    out.runs.resize(size_t(total));
    parallelChunks(
        0, rows, kRowGrain,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r) {
                const uint64_t* row = mask.row(r % ny, r / ny);
                Run* runs = out.runs.data() + out.rowStart[size_t(r)];
                int64_t ns = 0, ne = 0;
                uint64_t carry = 0;
                for (int64_t i = 0; i < words; ++i) {
                    Edges e = edges(row[i], carry);
                    carry = row[i] >> 63;
                    const uint32_t base = uint32_t(64 * i);
                    // Starts and ends alternate, so filling them separately pairs them up.
                    for (; e.starts; e.starts &= e.starts - 1)
                        runs[ns++].x0 = base + uint32_t(std::countr_zero(e.starts));
                    for (; e.ends; e.ends &= e.ends - 1)
                        runs[ne++].x1 = base + uint32_t(std::countr_zero(e.ends));
                }
                if (ne < ns)
                    runs[ne].x1 = uint32_t(64 * words);  // run reaches dims.x (x % 64 == 0)
            }
        },
        threaded);
}

// Links the sets of run i of a row and run j of an earlier neighbour row, for the joins below.
// Both roots are cached between calls, since consecutive pairs share a run (the pairs come in x
// order): only the join of this row pair links these sets meanwhile, and after a link both
// caches hold the new (smaller) root.
struct RowPairUnion {
    uint32_t* parent;
    uint32_t ci = ~uint32_t(0), cj = ~uint32_t(0), ri = 0, rj = 0;

    void operator()(uint32_t i, uint32_t j) {
        if (i != ci) {
            ci = i;
            ri = findRoot(parent, i);
        }
        if (j != cj) {
            cj = j;
            rj = findRoot(parent, j);
        }
        if (ri < rj) {
            parent[rj] = ri;
            rj = ri;
        } else if (rj < ri) {
            parent[ri] = rj;
            ri = rj;
        }
    }
};

// Joins the runs of row `cur` to the touching runs of an earlier neighbour row `nb`, by the
// merge of their run lists.
inline void joinRows(const RunLabelling& t, uint32_t* parent, int64_t cur, int64_t nb,
                     uint32_t tol) {
    const int64_t ib = t.rowStart[size_t(cur)], jb = t.rowStart[size_t(nb)];
    const Run* runs = t.runs.data();
    RowPairUnion join{parent};
    forEachTouchingPair(runs + ib, t.rowStart[size_t(cur + 1)] - ib, runs + jb,
                        t.rowStart[size_t(nb + 1)] - jb, tol, [&](int64_t i, int64_t j) {
                            join(uint32_t(ib + i), uint32_t(jb + j));
                        });
}

// The same for tolerance 0, from the rows' mask words instead of their run lists: two runs
// overlap iff they share a voxel, so the overlapping pairs are exactly the runs of a & b, one
// pair per run; each pair's run indices are the number of run starts up to the overlap's start
// in each row (popcounts). On fragmented masks this visits the pairs alone, where the two-pointer
// merge takes a data-dependent step for every run of both rows; the union is the same, in the
// same order, so the roots (and so the labels) come out identical.
CRYOATLAS_POPCNT_CLONES void joinOverlappingRows(const RunLabelling& t, uint32_t* parent,
                                                 int64_t cur, int64_t nb, const uint64_t* a,
                                                 const uint64_t* b, int64_t first, int64_t last) {
    uint32_t ca = uint32_t(t.rowStart[size_t(cur)]), cb = uint32_t(t.rowStart[size_t(nb)]);
    uint64_t carryA = 0, carryB = 0, carryAb = 0;
    RowPairUnion join{parent};
    for (int64_t w = first; w <= last; ++w) {
        const uint64_t wa = a[w], wb = b[w], ab = wa & wb;
        const uint64_t startsA = edges(wa, carryA).starts, startsB = edges(wb, carryB).starts;
        for (uint64_t segments = edges(ab, carryAb).starts; segments; segments &= segments - 1) {
            const int p = std::countr_zero(segments);
            const uint64_t upTo = p == 63 ? ~uint64_t(0) : (uint64_t(2) << p) - 1;
            join(ca + uint32_t(std::popcount(startsA & upTo)) - 1,
                 cb + uint32_t(std::popcount(startsB & upTo)) - 1);
        }
        ca += uint32_t(std::popcount(startsA));
        cb += uint32_t(std::popcount(startsB));
        carryA = wa >> 63;
        carryB = wb >> 63;
        carryAb = ab >> 63;
    }
}

// The same for tolerance 1 (diagonal neighbours too), from the mask words: A touches B iff A
// meets B grown by a voxel on each side, so every touching pair shows in a run S of a & d, where
// d is b grown by a voxel (its runs may merge runs of b). S lies in one run A of a, and the runs
// B of b that touch A through S are an interval of indices: those with b1 >= s0 (counted by b's
// run ends before s0) and b0 <= s1 (b's run starts up to s1). Roots are the smallest member of
// their set whatever the order of the unions, so the labels are those of the merge.
CRYOATLAS_POPCNT_CLONES void joinTouchingRows(const RunLabelling& t, uint32_t* parent, int64_t cur,
                                              int64_t nb, const uint64_t* a, const uint64_t* b,
                                              int64_t first, int64_t last, int64_t words) {
    const uint32_t baseB = uint32_t(t.rowStart[size_t(nb)]);
    uint32_t ca = uint32_t(t.rowStart[size_t(cur)]), startsBefore = 0, endsBefore = 0;
    uint64_t carryA = 0, carryB = 0, carryAd = 0;
    uint32_t i = 0, jFirst = 0;
    RowPairUnion join{parent};
    auto joinInterval = [&](uint32_t jLast) {
        for (uint32_t j = jFirst; j <= jLast; ++j) join(i, j);
    };
    for (int64_t w = first; w <= last; ++w) {
        const uint64_t wa = a[w], wb = b[w];
        const uint64_t below = w > 0 ? b[w - 1] >> 63 : 0, above = w + 1 < words ? b[w + 1] << 63 : 0;
        const uint64_t ad = wa & (wb | (wb << 1) | below | (wb >> 1) | above);
        const Edges ea = edges(wa, carryA), eb = edges(wb, carryB), segments = edges(ad, carryAd);
        for (uint64_t events = segments.starts | segments.ends; events; events &= events - 1) {
            const int p = std::countr_zero(events);
            const uint64_t bit = uint64_t(1) << p;
            if (segments.starts & bit) {
                i = ca + uint32_t(std::popcount(ea.starts & (bit | (bit - 1)))) - 1;
                jFirst = baseB + endsBefore + uint32_t(std::popcount(eb.ends & (bit - 1)));
            } else {
                joinInterval(baseB + startsBefore +
                             uint32_t(std::popcount(eb.starts & (bit | (bit - 1)))) - 1);
            }
        }
        ca += uint32_t(std::popcount(ea.starts));
        startsBefore += uint32_t(std::popcount(eb.starts));
        endsBefore += uint32_t(std::popcount(eb.ends));
        carryA = wa >> 63;
        carryB = wb >> 63;
        carryAd = ad >> 63;
    }
    // A run of a & d that reaches past `last`: every run of b starts before its end.
    if (carryAd) joinInterval(baseB + startsBefore - 1);
}

// Joins row `cur` to an earlier neighbour row `nb` at `tolerance` (rows a and b of the mask).
// The merge of the run lists takes a step per run of both rows, the word joins a step per word
// of the rows' span plus one per pair: the merge is cheaper for long runs (organ-like masks, a
// few runs a row), the words for fragmented ones (white noise, a run every 4 voxels). The span
// starts at the first word of either row, so neither row has a run before it.
void joinRowPair(const RunLabelling& t, uint32_t* parent, int64_t cur, int64_t nb,
                 uint32_t tolerance, const uint64_t* a, const uint64_t* b, int64_t words) {
    const int64_t ia = t.rowStart[size_t(cur)], na = t.rowStart[size_t(cur + 1)] - ia;
    const int64_t ib = t.rowStart[size_t(nb)], nbRuns = t.rowStart[size_t(nb + 1)] - ib;
    if (na == 0 || nbRuns == 0) return;
    const int64_t first = int64_t(std::min(t.runs[size_t(ia)].x0, t.runs[size_t(ib)].x0)) >> 6;
    const int64_t last = (int64_t(std::max(t.runs[size_t(ia + na - 1)].x1,
                                           t.runs[size_t(ib + nbRuns - 1)].x1)) -
                          1) >> 6;
    constexpr int64_t kRunsPerWord = 4;
    if (na + nbRuns <= kRunsPerWord * (last - first + 1))
        joinRows(t, parent, cur, nb, tolerance);
    else if (tolerance == 0)
        joinOverlappingRows(t, parent, cur, nb, a, b, first, last);
    else
        joinTouchingRows(t, parent, cur, nb, a, b, first, last, words);
}

RunLabelling labelRuns(const Mask& mask, Connectivity connectivity, bool threaded) {
    if (mask.dim(0) >= (int64_t(1) << 32))
        throw InputError("mask " + formatDims(mask.dims()) +
                         " is too wide for connected components (dims.x must be < 2^32)");
    const std::vector<NeighbourRow> nbs = neighbourRows(connectivity);
    RunLabelling t;
    t.dims = mask.dims();
    extractRuns(mask, t, threaded);
    const int64_t n = int64_t(t.runs.size()), ny = mask.dim(1), nz = mask.dim(2);
    std::vector<uint32_t, UninitialisedAllocator<uint32_t>> parentStore(static_cast<size_t>(n));
    uint32_t* parent = parentStore.data();
    parallelChunks(
        0, n, int64_t(1) << 20,
        [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) parent[i] = uint32_t(i);
        },
        threaded);

    // Slabs of z: unions inside a slab touch only that slab's runs, so slabs run concurrently.
    constexpr int64_t kSlabDepth = 8;
    auto joinRow = [&](int64_t y, int64_t z, bool boundaryOnly, int64_t zMin) {
        const int64_t cur = y + ny * z;
        for (const NeighbourRow& nb : nbs) {
            if (boundaryOnly && nb.dz == 0) continue;
            const int64_t yy = y + nb.dy, zz = z + nb.dz;
            if (yy < 0 || yy >= ny || zz < zMin) continue;
            joinRowPair(t, parent, cur, yy + ny * zz, nb.tolerance, mask.row(y, z),
                        mask.row(yy, zz), mask.wordsPerRow());
        }
    };
    parallelChunks(
        0, nz, kSlabDepth,
        [&](int64_t z0, int64_t z1) {
            for (int64_t z = z0; z < z1; ++z)
                for (int64_t y = 0; y < ny; ++y) joinRow(y, z, false, z0);
        },
        threaded);
    for (int64_t z = kSlabDepth; z < nz; z += kSlabDepth)
        for (int64_t y = 0; y < ny; ++y) joinRow(y, z, true, 0);

    // Roots in ascending order are the components in raster order of their first voxel; a
    // parent precedes its child, so its label is known when the child is reached.
    uint32_t count = 0;
    Run* runs = t.runs.data();
    for (int64_t i = 0; i < n; ++i) {
        const uint32_t p = parent[i];
        runs[i].label = p == uint32_t(i) ? ++count : runs[p].label;
    }
    t.count = count;
    t.sizes.assign(count, 0);
    for (int64_t i = 0; i < n; ++i) t.sizes[runs[i].label - 1] += int64_t(runs[i].x1 - runs[i].x0);
    return t;
}

// Writes one row of dense labels from its runs (sorted by x, disjoint): every voxel once or more,
// background 0. The row is zeroed first; then each run stores kSpan copies of its label at x0 and
// kSpan zeros at x1, fixed-width stores that the next run's overwrite, so a short run costs two
// stores whatever its length. On a fragmented mask (a run every 4 voxels) that replaced a
// std::fill per run and per gap, whose lengths no branch predicts. Runs longer than kSpan, and
// those whose stores would pass the row's end, are filled exactly.
void writeRowLabels(const Run* begin, const Run* end, uint32_t* dst, int64_t nx) {
    constexpr int64_t kSpan = 16;
    std::fill(dst, dst + nx, uint32_t(0));
    for (const Run* run = begin; run != end; ++run) {
        const int64_t x0 = run->x0, x1 = run->x1;
        if (x1 - x0 <= kSpan && x1 + kSpan <= nx) {
            uint32_t* d = dst + x0;
            for (int64_t k = 0; k < kSpan; ++k) d[k] = run->label;
            d = dst + x1;
            for (int64_t k = 0; k < kSpan; ++k) d[k] = 0;
        } else {
            std::fill(dst + x0, dst + x1, run->label);
        }
    }
}

std::string formatSeed(const VoxelIndex& s) {
    return "(" + std::to_string(s[0]) + ", " + std::to_string(s[1]) + ", " + std::to_string(s[2]) +
           ")";
}

}  // namespace

std::vector<NeighbourRow> neighbourRows(Connectivity c) {
    switch (c) {
        case Connectivity::Face6:
            return {{-1, 0, 0}, {0, -1, 0}};
        case Connectivity::FaceEdge18:
            return {{-1, 0, 1}, {0, -1, 1}, {-1, -1, 0}, {1, -1, 0}};
        case Connectivity::Full26:
            return {{-1, 0, 1}, {0, -1, 1}, {-1, -1, 1}, {1, -1, 1}};
    }
    throw UsageError("connectivity must be 6, 18 or 26");
}

std::vector<VoxelIndex> choiceSeeds(const ComponentChoice& choice, const Geometry& geometry) {
    std::vector<VoxelIndex> seeds = choice.seeds;
    for (const glm::dvec3& w : choice.worldSeeds) seeds.push_back(voxelFromWorldSeed(geometry, w));
    if (seeds.empty()) throw InputError("component choice by seeds needs at least one seed point");
    return seeds;
}

void checkSeedInside(const VoxelIndex& s, const Dims& dims) {
    if (s[0] < 0 || s[1] < 0 || s[2] < 0 || s[0] >= dims[0] || s[1] >= dims[1] || s[2] >= dims[2])
        throw InputError("component seed " + formatSeed(s) + " lies outside the volume " +
                         formatDims(dims) + " (valid: 0 <= x < " + std::to_string(dims[0]) +
                         ", and so on)");
}

void throwSeedOnBackground(const VoxelIndex& s) {
    throw InputError("component seed " + formatSeed(s) +
                     " lies on a background voxel; seeds must be on the mask");
}

void checkChoiceNumbers(const ComponentChoice& choice) {
    using Mode = ComponentChoice::Mode;
    if (choice.mode == Mode::MinimumSize && choice.minimumSize < 1)
        throw InputError("component minimum size must be >= 1 voxel, got " +
                         std::to_string(choice.minimumSize));
    if (choice.mode == Mode::NLargest && choice.count < 1)
        throw InputError("component count to keep (the n largest) must be >= 1, got " +
                         std::to_string(choice.count));
}

Connectivity connectivityFromInt(int neighbours) {
    switch (neighbours) {
        case 6:
            return Connectivity::Face6;
        case 18:
            return Connectivity::FaceEdge18;
        case 26:
            return Connectivity::Full26;
        default:
            throw InputError("connectivity " + std::to_string(neighbours) +
                             " is not supported; valid: 6, 18, 26");
    }
}

uint32_t ComponentRuns::labelAt(int64_t x, int64_t y, int64_t z) const {
    if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) return 0;
    const int64_t r = y + dims[1] * z;
    const ComponentRun* b = runs.data() + rowStart[size_t(r)];
    const ComponentRun* e = runs.data() + rowStart[size_t(r + 1)];
    // The last run starting at or before x, if it reaches past x.
    const ComponentRun* it = std::upper_bound(
        b, e, uint64_t(x), [](uint64_t v, const ComponentRun& run) { return v < run.x0; });
    return it != b && uint64_t(x) < (it - 1)->x1 ? (it - 1)->label : 0;
}

ComponentRuns labelComponentRuns(const Mask& mask, Connectivity connectivity, bool threaded) {
    return labelRuns(mask, connectivity, threaded);
}

ComponentLabels labelComponents(const Mask& mask, Connectivity connectivity, bool threaded) {
    RunLabelling t = labelRuns(mask, connectivity, threaded);
    ComponentLabels out;
    // Unwritten: the write-out below writes every voxel (background too), row chunks in
    // parallel, so the first-touch page faults are spread over the threads as well.
    out.labels = Volume<uint32_t>::uninitialised(mask.dims(), mask.geometry());
    out.count = t.count;
    const int64_t nx = mask.dim(0);
    if (mask.empty()) return out;  // rows of zero width have no voxels to address
    parallelChunks(
        0, mask.rowCount(), 1024,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r)
                writeRowLabels(t.runs.data() + t.rowStart[size_t(r)],
                               t.runs.data() + t.rowStart[size_t(r + 1)],
                               out.labels.data() + nx * r, nx);
        },
        threaded);
    out.sizes = std::move(t.sizes);
    return out;
}

std::vector<int64_t> componentSizes(const Mask& mask, Connectivity connectivity, bool threaded) {
    return labelRuns(mask, connectivity, threaded).sizes;
}

VoxelIndex voxelFromWorldSeed(const Geometry& geometry, const glm::dvec3& world) {
    if (!std::isfinite(world.x) || !std::isfinite(world.y) || !std::isfinite(world.z))
        throw InputError("component seed (" + std::to_string(world.x) + ", " +
                         std::to_string(world.y) + ", " + std::to_string(world.z) +
                         ") mm is not finite");
    const glm::dvec4 v = geometry.voxelFromWorld() * glm::dvec4(world, 1.0);
    VoxelIndex out{};
    for (int a = 0; a < 3; ++a) {
        // Far outside any volume: clamp before converting so the conversion is defined.
        const double c = std::clamp(std::round(v[a]), -9.0e15, 9.0e15);
        out[size_t(a)] = int64_t(c);
    }
    return out;
}

Mask selectComponents(const Mask& mask, const ComponentChoice& choice, bool threaded) {
    return selectComponentsCounted(mask, choice, threaded).mask;
}

ComponentSelection selectComponentsCounted(const Mask& mask, const ComponentChoice& choice,
                                           bool threaded) {
    using Mode = ComponentChoice::Mode;
    std::vector<VoxelIndex> seeds;
    if (choice.mode == Mode::Seeds || choice.mode == Mode::RemoveSeeds) {
        seeds = choiceSeeds(choice, mask.geometry());
        for (const VoxelIndex& s : seeds) {
            checkSeedInside(s, mask.dims());
            if (!mask.get(s[0], s[1], s[2])) throwSeedOnBackground(s);
        }
    }
    checkChoiceNumbers(choice);

    const RunLabelling t = labelRuns(mask, choice.connectivity, threaded);
    std::vector<uint8_t> keep(t.sizes.size() + 1, 0);  // by 1-based id
    switch (choice.mode) {
        case Mode::Seeds:
            for (const VoxelIndex& s : seeds) {
                keep[t.labelAt(s[0], s[1], s[2])] = 1;  // non-zero: the seed is on the mask
            }
            break;
        case Mode::Largest: {
            int64_t best = -1;
            for (size_t i = 0; i < t.sizes.size(); ++i)
                if (best < 0 || t.sizes[i] > t.sizes[size_t(best)]) best = int64_t(i);
            if (best >= 0) keep[size_t(best + 1)] = 1;
            break;
        }
        case Mode::MinimumSize:
            for (size_t i = 0; i < t.sizes.size(); ++i)
                keep[i + 1] = t.sizes[i] >= choice.minimumSize;
            break;
        case Mode::NLargest: {
            // Ids in rankedBefore order (a total order, so the choice is unique).
            std::vector<uint32_t> ids(t.sizes.size());
            for (size_t i = 0; i < ids.size(); ++i) ids[i] = uint32_t(i);
            const size_t n = size_t(std::min<int64_t>(choice.count, int64_t(ids.size())));
            std::partial_sort(ids.begin(), ids.begin() + ptrdiff_t(n), ids.end(),
                              [&](uint32_t a, uint32_t b) {
                                  return rankedBefore(t.sizes[a], a, t.sizes[b], b);
                              });
            for (size_t i = 0; i < n; ++i) keep[ids[i] + 1] = 1;
            break;
        }
        case Mode::RemoveSeeds:
            std::fill(keep.begin() + 1, keep.end(), uint8_t(1));
            for (const VoxelIndex& s : seeds) keep[t.labelAt(s[0], s[1], s[2])] = 0;
            break;
    }

    ComponentSelection result{Mask(mask.dims(), mask.geometry()), t.count};
    paintRuns(t, result.mask, [&](uint32_t label) { return keep[label] != 0; }, threaded);
    return result;
}

}  // namespace cryoatlas::segment
