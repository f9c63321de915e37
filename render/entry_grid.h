// An entry's mask as the ray caster reads it: the OpenVDB MaskGrid of the atlas entry (voxel
// index space of its source) flattened into a table of 8^3 bricks over the mask's bounding box:
// each brick is empty, full (a tile) or points at its leaf's 512 bits. A lookup is then one
// table read and one bit test, with no tree walk, and memory stays proportional to the surface.
//
// Rays march on the trilinearly interpolated mask, whose 0.5 level catches every set voxel
// (even a single one). Where no classifier explains the boundary, the surface is the 0.5 crossing
// of the filtered mask nearby: the interpolated mask averaged over the 8 points p +- 0.5 voxel
// (per axis a 3-voxel kernel, flat in the middle), which removes most of the voxel staircase.
// Measured on the phantom's exact labels (bench/render.cpp), the trilinear crossing lies 0.24
// voxel from the true surface (mean, along the ray) with normals 11 degrees off; the filtered
// crossing with the wider gradient below, 0.14 voxel and under 4 degrees. (The quadratic
// B-spline, a narrower kernel, gave 0.21 voxel and 9 degrees.)
//
// Empty space is skipped with a second, "dual" occupancy map: dual brick b covers the sample
// positions p in [8b, 8b + 8) of index space, whose trilinear stencils read voxels 8b .. 8b + 8,
// so it is occupied when one of those voxels (in the 8 bricks b + {0,1}^3) is set; and each of
// its 8 octants, of 4^3 sample positions, likewise. A ray marches only through occupied octants
// of occupied dual bricks, and the interpolated mask is exactly 0 everywhere else.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>
#include <openvdb/openvdb.h>

#include "atlas/core/geometry.h"
#include "atlas/core/fast_floor.h"

namespace cryoatlas::render {

/// The trilinear interpolation of the 8 corners cXYZ (X: x + 1, ...) at fractions f, in the one
/// order every evaluation keeps.
inline double trilinear(double c000, double c001, double c010, double c011, double c100,
                        double c101, double c110, double c111, double fx, double fy, double fz) {
    const double c00 = c000 + fx * (c100 - c000), c10 = c010 + fx * (c110 - c010),
                 c01 = c001 + fx * (c101 - c001), c11 = c011 + fx * (c111 - c011);
    const double c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
}

class EntryGrid {
public:
    /// Flattens `grid` (active voxels must lie in [0, dims)); InputError otherwise. Threaded over
    /// leaves when `threaded`.
    EntryGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
              bool threaded = true);

    const Dims& dims() const { return mDims; }
    const Geometry& geometry() const { return mGeometry; }
    const glm::dmat4& worldFromVoxel() const { return mWorldFromVoxel; }
    const glm::dmat4& voxelFromWorld() const { return mVoxelFromWorld; }
    bool empty() const { return mEmpty; }
    /// Inclusive voxel bounds of the set voxels (meaningless when empty()).
    const std::array<int64_t, 3>& lo() const { return mLo; }
    const std::array<int64_t, 3>& hi() const { return mHi; }
    /// The world box of the set voxels' cubes (mm).
    glm::dvec3 worldMin() const { return mWorldMin; }
    glm::dvec3 worldMax() const { return mWorldMax; }

    /// The voxel (false outside the volume). Pure, thread-safe.
    bool voxel(int64_t x, int64_t y, int64_t z) const {
        const int64_t bx = (x >> 3) - mBrickLo[0], by = (y >> 3) - mBrickLo[1],
                      bz = (z >> 3) - mBrickLo[2];
        if (bx < 0 || by < 0 || bz < 0 || bx >= mBrickDims[0] || by >= mBrickDims[1] ||
            bz >= mBrickDims[2])
            return false;
        const int32_t b = mBricks[size_t(bx + mBrickDims[0] * (by + mBrickDims[1] * bz))];
        if (b < 0) return b == kFull;
        // OpenVDB leaf order: offset = x << 6 | y << 3 | z within the leaf.
        return (mLeaves[size_t(b)][x & 7] >> ((y & 7) << 3 | (z & 7))) & 1u;
    }
    /// The trilinearly interpolated mask (0..1) at index position p. Pure, thread-safe.
    double interpolated(const glm::dvec3& p) const;
    /// The mean of interpolated() at the 8 points p + (+-h, +-h, +-h), h in [0, 1], evaluated
    /// directly as a separable kernel of at most 4 taps per axis.
    double smoothed(const glm::dvec3& p, double h) const;
    /// The filtered mask (see the file comment): smoothed(p, 0.5), evaluated as the trilinear
    /// interpolation of a grid of corner means (filteredCell). Pure, thread-safe.
    double filtered(const glm::dvec3& p) const { return filteredCell(p).value(p); }

    /// One cell of a trilinearly interpolated grid whose nodes lie at i + offset: every point p
    /// with floor(p - offset) = i0 is interpolated from the same 8 node values, so the several
    /// evaluations of a crossing search close together cost a few multiplications each.
    struct Cell {
        int64_t i0[3] = {0, 0, 0};
        double offset = 0.0;
        double g[8] = {};  ///< the node values, [X Y Z] as bits 2, 1, 0 of the index
        bool contains(const glm::dvec3& p) const {
            return floorInt(p.x - offset) == i0[0] && floorInt(p.y - offset) == i0[1] &&
                   floorInt(p.z - offset) == i0[2];
        }
        /// The interpolated value at p; p must be contained.
        double value(const glm::dvec3& p) const {
            return trilinear(g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], p.x - offset - double(i0[0]),
                             p.y - offset - double(i0[1]), p.z - offset - double(i0[2]));
        }
    };
    /// The cell of interpolated() around p (nodes at the voxels, offset 0): value() gives the
    /// same double as interpolated().
    Cell interpolatedCell(const glm::dvec3& p) const;
    /// The cell of filtered() around p. smoothed(p, 0.5) puts, per axis, the weights
    /// 0.5 (1 - f), 0.5, 0.5 f on voxels i0 .. i0 + 2 (i0 = floor(p - 0.5), f = p - 0.5 - i0):
    /// the linear interpolation, at f, of the means of voxels i0, i0 + 1 and of i0 + 1, i0 + 2.
    /// So the filtered mask is the trilinear interpolation of the means of the 2x2x2 voxels
    /// around each voxel corner (offset 0.5), 8 means from 27 voxels per cell.
    Cell filteredCell(const glm::dvec3& p) const;
    /// The normal's gradient: central differences at +-1 voxel of smoothed(p, 0.75), per index
    /// axis (a wider kernel than filtered(): normals need more averaging than positions). The six
    /// values are those of smoothed(), bit for bit, read from one gathered block.
    glm::dvec3 filteredGradient(const glm::dvec3& p) const;

    /// The voxels of a box of at most 8 per axis, as rows along z: bit k of rows[i][j] is
    /// voxel(x0 + i, y0 + j, z0 + k). `uniform` is 0 or 1 when the box lies in one brick that is
    /// empty (or outside the table) or a full tile, and -1 otherwise.
    struct Block {
        int64_t x0 = 0, y0 = 0, z0 = 0;
        int uniform = -1;
        uint32_t rows[8][8];  ///< only [0, nx) x [0, ny) is written
        bool bit(int64_t x, int64_t y, int64_t z) const {
            return (rows[x - x0][y - y0] >> (z - z0)) & 1u;
        }
    };
    /// Gathers the box [x0, x0 + nx) x [y0, y0 + ny) x [z0, z0 + nz), 1 <= n <= 8, reading each
    /// brick it spans (at most 2 per axis) once.
    void gather(int64_t x0, int64_t y0, int64_t z0, int nx, int ny, int nz, Block& out) const;
    static constexpr double kFilterHalfWidth = 0.5, kGradientHalfWidth = 0.75;

    /// Dual-brick occupancy (see the file comment) by octants: bit (a << 2 | b << 1 | c) is set
    /// when a voxel that the samples of octant (a, b, c) of dual brick (bx, by, bz) (absolute
    /// brick coordinates) read is set, the samples [8 bx + 4 a, 8 bx + 4 a + 4) per axis. 0: the
    /// interpolated mask is 0 in the whole dual brick.
    uint8_t dualOctants(int64_t bx, int64_t by, int64_t bz) const;
    bool dualOccupied(int64_t bx, int64_t by, int64_t bz) const { return dualOctants(bx, by, bz) != 0; }
    /// The 8 bricks b + {0,1}^3 that the samples of dual brick b read, resolved once: the march
    /// evaluates its samples there with interpolatedIn(), without a table lookup each.
    struct DualView {
        int64_t x0 = 0, y0 = 0, z0 = 0;  ///< the dual brick's first voxel, 8 b
        const uint64_t* words[2][2][2];  ///< [x][y][z]: 8 words each (brickWords)
    };
    DualView dualView(int64_t bx, int64_t by, int64_t bz) const;
    /// interpolated(p), the same double, for p in the view's dual brick (any other p goes to
    /// interpolated()), inline: a stencil whose 8 bits are all clear or all set is 0 or 1 from
    /// its bits alone.
    double interpolatedIn(const DualView& v, const glm::dvec3& p) const;
    /// Brick occupancy for blocky traversal: any set voxel in brick (bx, by, bz).
    bool brickOccupied(int64_t bx, int64_t by, int64_t bz) const;
    /// The absolute brick range [brickLo, brickLo + brickDims) that the tables cover.
    const std::array<int64_t, 3>& brickLo() const { return mBrickLo; }
    const std::array<int64_t, 3>& brickDims() const { return mBrickDims; }

    /// Leaves, full bricks and table bytes (for reports).
    int64_t leafCount() const { return int64_t(mLeaves.size()); }
    int64_t memoryBytes() const;

private:
    static constexpr int32_t kEmpty = -1, kFull = -2;
    /// The 8 words of absolute brick (bx, by, bz): a leaf's, or all zeros (empty, outside the
    /// table) or all ones (a full tile); `uniform` as in Block for this brick alone.
    const uint64_t* brickWords(int64_t bx, int64_t by, int64_t bz, int& uniform) const;
    Dims mDims;
    Geometry mGeometry;
    glm::dmat4 mWorldFromVoxel{1.0}, mVoxelFromWorld{1.0};
    bool mEmpty = true;
    std::array<int64_t, 3> mLo{0, 0, 0}, mHi{-1, -1, -1};
    glm::dvec3 mWorldMin{0.0}, mWorldMax{0.0};
    std::array<int64_t, 3> mBrickLo{0, 0, 0}, mBrickDims{0, 0, 0};
    std::vector<int32_t> mBricks;
    std::vector<std::array<uint64_t, 8>> mLeaves;
    std::vector<uint8_t> mDual;  ///< octant bits, over brickLo - 1 .. brickLo + brickDims (absolute)
};

inline double EntryGrid::interpolatedIn(const DualView& v, const glm::dvec3& p) const {
    const double fx0 = floorReal(p.x), fy0 = floorReal(p.y), fz0 = floorReal(p.z);
    const int64_t lx = int64_t(fx0) - v.x0, ly = int64_t(fy0) - v.y0, lz = int64_t(fz0) - v.z0;
    // Rounding can put a sample on the far side of the dual brick's face.
    if (uint64_t(lx) > 7 || uint64_t(ly) > 7 || uint64_t(lz) > 7) return interpolated(p);
    const auto corner = [&](int64_t x, int64_t y, int64_t z) {
        return (v.words[x >> 3][y >> 3][z >> 3][x & 7] >> ((y & 7) << 3 | (z & 7))) & 1u;
    };
    uint64_t c[8];  // [X Y Z] as bits 2, 1, 0 of the index
    if (lx < 7 && ly < 7 && lz < 7) {
        // The whole stencil in brick b.
        const uint64_t* w = v.words[0][0][0];
        const int shift = int(ly << 3 | lz);
        const uint64_t w0 = w[lx] >> shift, w1 = w[lx + 1] >> shift;
        const uint64_t bits = (w0 & 0x303u) | ((w1 & 0x303u) << 2);
        if (bits == 0) return 0.0;
        if (bits == 0xf0fu) return 1.0;
        c[0] = w0 & 1u, c[1] = (w0 >> 1) & 1u, c[2] = (w0 >> 8) & 1u, c[3] = (w0 >> 9) & 1u;
        c[4] = w1 & 1u, c[5] = (w1 >> 1) & 1u, c[6] = (w1 >> 8) & 1u, c[7] = (w1 >> 9) & 1u;
    } else {
        uint64_t all = 0;
        for (int i = 0; i < 8; ++i) {
            c[i] = corner(lx + (i >> 2), ly + ((i >> 1) & 1), lz + (i & 1));
            all += c[i];
        }
        if (all == 0) return 0.0;
        if (all == 8) return 1.0;
    }
    return trilinear(double(c[0]), double(c[1]), double(c[2]), double(c[3]), double(c[4]),
                     double(c[5]), double(c[6]), double(c[7]), p.x - fx0, p.y - fy0, p.z - fz0);
}

}  // namespace cryoatlas::render
