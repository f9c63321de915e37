#include "segment/mask_resample.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

// The source index nearest to coordinate c (half away from zero), or -1 outside [0, n).
inline int64_t nearestIndex(double c, int64_t n) {
    const double r = std::round(c);
    return r >= 0.0 && r < double(n) ? int64_t(r) : -1;
}

}  // namespace

bool sameGrid(const Dims& a, const Geometry& ga, const Dims& b, const Geometry& gb) {
    if (a != b) return false;
    const glm::dmat4 ma = ga.worldFromVoxel(), mb = gb.worldFromVoxel();
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!(std::abs(ma[c][r] - mb[c][r]) <= 1e-9)) return false;
    return true;
}

Mask resampleMask(const Mask& mask, const Dims& dims, const Geometry& geometry, bool threaded) {
    mask.geometry().validate("resample: source mask geometry");
    geometry.validate("resample: target geometry");
    if (sameGrid(mask.dims(), mask.geometry(), dims, geometry)) {
        Mask out = mask;
        out.geometry() = geometry;
        return out;
    }
    Mask out(dims, geometry);
    if (out.empty() || mask.empty()) return out;
    const glm::dmat4 sourceFromTarget =
        mask.geometry().voxelFromWorld() * geometry.worldFromVoxel();
    const glm::dvec3 step(sourceFromTarget[0]);  // source index change per target x
    const Dims& src = mask.dims();
    // Rows map onto rows when a step in target x changes only the source x.
    const bool rowToRow = step.y == 0.0 && step.z == 0.0;
    parallelFor(
        0, dims[2], 1,
        [&](int64_t z) {
            for (int64_t y = 0; y < dims[1]; ++y) {
                const glm::dvec3 base(sourceFromTarget[1] * double(y) +
                                      sourceFromTarget[2] * double(z) + sourceFromTarget[3]);
                uint64_t* row = out.row(y, z);
                if (rowToRow) {
                    const int64_t sy = nearestIndex(base.y, src[1]),
                                  sz = nearestIndex(base.z, src[2]);
                    if (sy < 0 || sz < 0) continue;
                    const uint64_t* from = mask.row(sy, sz);
                    for (int64_t x = 0; x < dims[0]; ++x) {
                        const int64_t sx = nearestIndex(step.x * double(x) + base.x, src[0]);
                        if (sx >= 0 && ((from[sx >> 6] >> (sx & 63)) & 1u))
                            row[x >> 6] |= uint64_t(1) << (x & 63);
                    }
                    continue;
                }
                for (int64_t x = 0; x < dims[0]; ++x) {
                    const glm::dvec3 s = step * double(x) + base;
                    const int64_t sx = nearestIndex(s.x, src[0]), sy = nearestIndex(s.y, src[1]),
                                  sz = nearestIndex(s.z, src[2]);
                    if (sx >= 0 && sy >= 0 && sz >= 0 && mask.get(sx, sy, sz))
                        row[x >> 6] |= uint64_t(1) << (x & 63);
                }
            }
        },
        threaded);
    return out;
}

}  // namespace cryoatlas::segment
