#include "atlas/core/mask_stats.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "atlas/core/bit_count.h"
#include "atlas/core/parallel.h"

namespace cryoatlas {

namespace {

struct Partial {
    int64_t voxels = 0;
    Dims lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{-1, -1, -1};
};

/// Row (y, z) of `words` words into q: its voxels and their bounds.
CRYOATLAS_POPCNT_CLONES void addRow(const uint64_t* row, int64_t words, int64_t y, int64_t z,
                                    Partial& q) {
    for (int64_t w = 0; w < words; ++w) {
        if (!row[w]) continue;
        q.voxels += std::popcount(row[w]);
        const int64_t x0 = w * 64 + std::countr_zero(row[w]);
        const int64_t x1 = w * 64 + 63 - std::countl_zero(row[w]);
        q.lo = {std::min(q.lo[0], x0), std::min(q.lo[1], y), std::min(q.lo[2], z)};
        q.hi = {std::max(q.hi[0], x1), std::max(q.hi[1], y), std::max(q.hi[2], z)};
    }
}

}  // namespace

MaskStats maskStats(const Mask& mask, bool threaded) {
    MaskStatsBuilder b;
    b.add(mask, 0, threaded);
    return b.finish(mask.geometry());
}

void MaskStatsBuilder::add(const Mask& mask, int64_t z0, bool threaded) {
    const Dims& d = mask.dims();
    const Partial p = parallelReduce(
        int64_t(0), d[2], int64_t(1), Partial{},
        [&](int64_t zb, int64_t ze) {
            Partial q;
            for (int64_t z = zb; z < ze; ++z)
                for (int64_t y = 0; y < d[1]; ++y) addRow(mask.row(y, z), mask.wordsPerRow(), y, z, q);
            return q;
        },
        [](Partial a, const Partial& b) {
            a.voxels += b.voxels;
            for (int i = 0; i < 3; ++i) {
                a.lo[i] = std::min(a.lo[i], b.lo[i]);
                a.hi[i] = std::max(a.hi[i], b.hi[i]);
            }
            return a;
        },
        threaded);
    mVoxels += p.voxels;
    if (p.voxels == 0) return;
    for (int i = 0; i < 3; ++i) {
        mLo[i] = std::min(mLo[i], p.lo[i] + (i == 2 ? z0 : 0));
        mHi[i] = std::max(mHi[i], p.hi[i] + (i == 2 ? z0 : 0));
    }
}

MaskStats MaskStatsBuilder::finish(const Geometry& geometry) const {
    MaskStats s;
    s.voxels = mVoxels;
    const glm::dmat4 w = geometry.worldFromVoxel();
    s.volumeMm3 = double(mVoxels) * geometry.voxelVolumeMm3();
    s.empty = mVoxels == 0;
    if (s.empty) return s;
    const Partial p{mVoxels, mLo, mHi};
    s.minVoxel = p.lo;
    s.maxVoxel = p.hi;
    s.minMm = glm::dvec3(INFINITY);
    s.maxMm = glm::dvec3(-INFINITY);
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 corner((c & 1) ? p.hi[0] + 0.5 : p.lo[0] - 0.5,
                                (c & 2) ? p.hi[1] + 0.5 : p.lo[1] - 0.5,
                                (c & 4) ? p.hi[2] + 0.5 : p.lo[2] - 0.5);
        const glm::dvec3 q = glm::dvec3(w * glm::dvec4(corner, 1.0));
        s.minMm = glm::min(s.minMm, q);
        s.maxMm = glm::max(s.maxMm, q);
    }
    return s;
}

nlohmann::json toJson(const MaskStats& s) {
    nlohmann::json j = {{"voxels", s.voxels}, {"volumeMm3", s.volumeMm3}};
    if (!s.empty)
        j["bounds"] = {{"minVoxel", s.minVoxel},
                       {"maxVoxel", s.maxVoxel},
                       {"minMm", {s.minMm.x, s.minMm.y, s.minMm.z}},
                       {"maxMm", {s.maxMm.x, s.maxMm.y, s.maxMm.z}}};
    else
        j["bounds"] = nullptr;
    return j;
}

}  // namespace cryoatlas
