#include "render/entry_grid.h"
#include "atlas/core/fast_floor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "atlas/core/error.h"
#include "atlas/core/mask_grid.h"

namespace cryoatlas::render {

EntryGrid::EntryGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                     bool threaded)
    : mDims(dims), mGeometry(geometry), mWorldFromVoxel(geometry.worldFromVoxel()),
      mVoxelFromWorld(geometry.voxelFromWorld()) {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) return;
    for (int a = 0; a < 3; ++a) {
        if (box.min()[a] < 0 || box.max()[a] >= dims[a])
            throw InputError("entry grid has set voxels outside its volume " + formatDims(dims));
        mLo[a] = box.min()[a];
        mHi[a] = box.max()[a];
        mBrickLo[a] = mLo[a] >> 3;
        mBrickDims[a] = (mHi[a] >> 3) - mBrickLo[a] + 1;
    }
    mEmpty = false;
    mBricks.assign(size_t(mBrickDims[0] * mBrickDims[1] * mBrickDims[2]), kEmpty);
    const auto brickIndex = [&](int64_t bx, int64_t by, int64_t bz) {
        return size_t((bx - mBrickLo[0]) + mBrickDims[0] * ((by - mBrickLo[1]) +
                                                            mBrickDims[1] * (bz - mBrickLo[2])));
    };

    // Leaves keep their 512 bits; the tree order gives the same table for any thread count.
    std::vector<const openvdb::MaskGrid::TreeType::LeafNodeType*> leaves;
    // Leaves without active voxels (a tree that was not pruned) may lie outside the active box.
    for (auto it = grid.tree().cbeginLeaf(); it; ++it)
        if (!it->isEmpty()) leaves.push_back(&*it);
    mLeaves.resize(leaves.size());
    const auto fillLeaves = [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            const auto& mask = leaves[i]->getValueMask();
            for (openvdb::Index w = 0; w < 8; ++w) mLeaves[i][w] = mask.template getWord<uint64_t>(w);
            const openvdb::Coord o = leaves[i]->origin();
            mBricks[brickIndex(o.x() >> 3, o.y() >> 3, o.z() >> 3)] = int32_t(i);
        }
    };
    if (threaded)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 256),
                          [&](const auto& r) { fillLeaves(r.begin(), r.end()); });
    else
        fillLeaves(0, leaves.size());

    // Active tiles (above the leaf level) cover whole bricks.
    auto tiles = grid.tree().cbeginValueOn();
    tiles.setMaxDepth(openvdb::MaskGrid::TreeType::DEPTH - 2);
    for (; tiles; ++tiles) {
        if (!tiles.isTileValue()) continue;
        openvdb::CoordBBox tb;
        tiles.getBoundingBox(tb);
        for (int64_t bz = tb.min().z() >> 3; bz <= tb.max().z() >> 3; ++bz)
            for (int64_t by = tb.min().y() >> 3; by <= tb.max().y() >> 3; ++by)
                for (int64_t bx = tb.min().x() >> 3; bx <= tb.max().x() >> 3; ++bx)
                    mBricks[brickIndex(bx, by, bz)] = kFull;
    }

    // Dual occupancy over absolute bricks brickLo - 1 .. brickLo + brickDims - 1, by octants:
    // octant (a, b, c) of dual brick D holds the samples [8 D + 4 a, 8 D + 4 a + 4) per axis,
    // which read voxels 8 D + 4 a .. 8 D + 4 a + 4: the octants 2 D + a and 2 D + a + 1 (global
    // octant coordinates) of the bricks D and D + 1.
    std::vector<uint8_t> octants(mBricks.size(), 0);
    for (size_t i = 0; i < mBricks.size(); ++i) {
        const int32_t b = mBricks[i];
        if (b == kEmpty) continue;
        if (b == kFull) {
            octants[i] = 0xff;
            continue;
        }
        const auto& w = mLeaves[size_t(b)];
        for (int a = 0; a < 2; ++a) {
            const uint64_t any = w[size_t(4 * a)] | w[size_t(4 * a + 1)] | w[size_t(4 * a + 2)] | w[size_t(4 * a + 3)];
            for (int yb = 0; yb < 2; ++yb)
                for (int zc = 0; zc < 2; ++zc) {
                    // Bytes y = 4 yb .. 4 yb + 3 of the word, their low or high nibble (z).
                    const uint64_t sel = uint64_t(zc ? 0xf0f0f0f0u : 0x0f0f0f0fu) << (32 * yb);
                    if (any & sel) octants[i] |= uint8_t(1u << (a << 2 | yb << 1 | zc));
                }
        }
    }
    const auto brickOctants = [&](int64_t x, int64_t y, int64_t z) -> uint8_t {
        if (x < 0 || y < 0 || z < 0 || x >= mBrickDims[0] || y >= mBrickDims[1] || z >= mBrickDims[2]) return 0;
        return octants[size_t(x + mBrickDims[0] * (y + mBrickDims[1] * z))];
    };
    const int64_t dx = mBrickDims[0] + 1, dy = mBrickDims[1] + 1, dz = mBrickDims[2] + 1;
    mDual.assign(size_t(dx * dy * dz), 0);
    for (int64_t z = 0; z < dz; ++z)
        for (int64_t y = 0; y < dy; ++y)
            for (int64_t x = 0; x < dx; ++x) {
                // Dual index x is absolute dual brick brickLo - 1 + x: it reads bricks x - 1, x.
                uint8_t oct[2][2][2];
                bool any = false;
                for (int i = 0; i < 2; ++i)
                    for (int j = 0; j < 2; ++j)
                        for (int k = 0; k < 2; ++k) {
                            oct[i][j][k] = brickOctants(x - 1 + i, y - 1 + j, z - 1 + k);
                            any = any || oct[i][j][k] != 0;
                        }
                if (!any) continue;
                uint8_t cells = 0;
                for (int c = 0; c < 8; ++c) {
                    const int a = c >> 2, b = (c >> 1) & 1, cz = c & 1;
                    bool set = false;
                    for (int e = 0; e < 8 && !set; ++e) {
                        const int X = a + (e >> 2), Y = b + ((e >> 1) & 1), Z = cz + (e & 1);
                        set = (oct[X >> 1][Y >> 1][Z >> 1] >> ((X & 1) << 2 | (Y & 1) << 1 | (Z & 1))) & 1u;
                    }
                    if (set) cells |= uint8_t(1u << c);
                }
                mDual[size_t(x + dx * (y + dy * z))] = cells;
            }

    // World box of the set voxels' cubes: the 8 corners of [lo - 0.5, hi + 0.5].
    mWorldMin = glm::dvec3(std::numeric_limits<double>::infinity());
    mWorldMax = -mWorldMin;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec4 p((c & 1) ? mHi[0] + 0.5 : mLo[0] - 0.5, (c & 2) ? mHi[1] + 0.5 : mLo[1] - 0.5,
                           (c & 4) ? mHi[2] + 0.5 : mLo[2] - 0.5, 1.0);
        const glm::dvec3 w = glm::dvec3(mWorldFromVoxel * p);
        mWorldMin = glm::min(mWorldMin, w);
        mWorldMax = glm::max(mWorldMax, w);
    }
}

double EntryGrid::interpolated(const glm::dvec3& p) const {
    const double fx0 = floorReal(p.x), fy0 = floorReal(p.y), fz0 = floorReal(p.z);
    const int64_t x = int64_t(fx0), y = int64_t(fy0), z = int64_t(fz0);
    const double fx = p.x - fx0, fy = p.y - fy0, fz = p.z - fz0;
    if ((x & 7) != 7 && (y & 7) != 7 && (z & 7) != 7) {
        // The whole stencil lies in one brick: one table read.
        const int64_t bx = (x >> 3) - mBrickLo[0], by = (y >> 3) - mBrickLo[1], bz = (z >> 3) - mBrickLo[2];
        if (bx < 0 || by < 0 || bz < 0 || bx >= mBrickDims[0] || by >= mBrickDims[1] || bz >= mBrickDims[2])
            return 0.0;
        const int32_t b = mBricks[size_t(bx + mBrickDims[0] * (by + mBrickDims[1] * bz))];
        if (b == kEmpty) return 0.0;
        if (b == kFull) return 1.0;
        const auto& w = mLeaves[size_t(b)];
        const int shift = int((y & 7) << 3 | (z & 7));
        const uint64_t w0 = w[size_t(x & 7)] >> shift, w1 = w[size_t((x & 7) + 1)] >> shift;
        // Bits 0, 1 (z, z + 1) and 8, 9 (y + 1) of each word.
        return trilinear(double(w0 & 1), double((w0 >> 1) & 1), double((w0 >> 8) & 1),
                         double((w0 >> 9) & 1), double(w1 & 1), double((w1 >> 1) & 1),
                         double((w1 >> 8) & 1), double((w1 >> 9) & 1), fx, fy, fz);
    }
    // The stencil crosses a brick face: the (at most 8) bricks it spans, each read once.
    Block b;
    gather(x, y, z, 2, 2, 2, b);
    return trilinear(b.bit(x, y, z), b.bit(x, y, z + 1), b.bit(x, y + 1, z), b.bit(x, y + 1, z + 1),
                     b.bit(x + 1, y, z), b.bit(x + 1, y, z + 1), b.bit(x + 1, y + 1, z),
                     b.bit(x + 1, y + 1, z + 1), fx, fy, fz);
}

const uint64_t* EntryGrid::brickWords(int64_t bx, int64_t by, int64_t bz, int& uniform) const {
    static constexpr std::array<uint64_t, 8> kZeros{};
    static constexpr std::array<uint64_t, 8> kOnes{~0ull, ~0ull, ~0ull, ~0ull,
                                                   ~0ull, ~0ull, ~0ull, ~0ull};
    const int64_t x = bx - mBrickLo[0], y = by - mBrickLo[1], z = bz - mBrickLo[2];
    if (x < 0 || y < 0 || z < 0 || x >= mBrickDims[0] || y >= mBrickDims[1] || z >= mBrickDims[2]) {
        uniform = 0;
        return kZeros.data();
    }
    const int32_t b = mBricks[size_t(x + mBrickDims[0] * (y + mBrickDims[1] * z))];
    uniform = b == kEmpty ? 0 : b == kFull ? 1 : -1;
    if (b == kEmpty) return kZeros.data();
    if (b == kFull) return kOnes.data();
    return mLeaves[size_t(b)].data();
}

void EntryGrid::gather(int64_t x0, int64_t y0, int64_t z0, int nx, int ny, int nz, Block& out) const {
    out.x0 = x0;
    out.y0 = y0;
    out.z0 = z0;
    const int64_t bx0 = x0 >> 3, by0 = y0 >> 3, bz0 = z0 >> 3;
    const int cx = int(((x0 + nx - 1) >> 3) - bx0) + 1, cy = int(((y0 + ny - 1) >> 3) - by0) + 1,
              cz = int(((z0 + nz - 1) >> 3) - bz0) + 1;
    const uint64_t* words[2][2][2] = {};
    int uniform = -1;
    for (int a = 0; a < cx; ++a)
        for (int b = 0; b < cy; ++b)
            for (int c = 0; c < cz; ++c) words[a][b][c] = brickWords(bx0 + a, by0 + b, bz0 + c, uniform);
    out.uniform = cx * cy * cz == 1 ? uniform : -1;
    // OpenVDB leaf order: word x & 7, byte y & 7 holds the 8 voxels along z.
    const int sz = int(z0 & 7);
    const uint32_t keep = (1u << nz) - 1u;
    for (int i = 0; i < nx; ++i) {
        const int64_t x = x0 + i;
        const int a = int((x >> 3) - bx0), wx = int(x & 7);
        for (int j = 0; j < ny; ++j) {
            const int64_t y = y0 + j;
            const int b = int((y >> 3) - by0), sy = int(y & 7) << 3;
            uint32_t row = uint32_t((words[a][b][0][wx] >> sy) & 0xffu) >> sz;
            if (cz == 2) row |= uint32_t((words[a][b][1][wx] >> sy) & 0xffu) << (8 - sz);
            out.rows[i][j] = row & keep;
        }
    }
}

namespace {

/// Per-axis taps of the mean of two tents centred at p - h and p + h (h <= 1): at most 4
/// consecutive voxels from `first`, weights summing to 1.
struct Taps {
    int64_t first = 0;
    int count = 0;
    double w[4] = {0.0, 0.0, 0.0, 0.0};
};

inline Taps boxTentTaps(double p, double h) {
    Taps t;
    const double a = p - h, b = p + h;
    const double a0 = floorReal(a), b0 = floorReal(b);
    const int k = int(b0 - a0);
    t.first = int64_t(a0);
    t.count = k + 2;
    t.w[0] += 0.5 * (1.0 - (a - a0));
    t.w[1] += 0.5 * (a - a0);
    t.w[k] += 0.5 * (1.0 - (b - b0));
    t.w[k + 1] += 0.5 * (b - b0);
    return t;
}

/// The separable sum of the taps over the gathered block, in the order tx, ty, tz (the order
/// every evaluation of the kernel keeps, so that the same taps give the same double). NX, NY, NZ:
/// the tap counts when known at compile time (0: the taps' own).
template <int NX, int NY, int NZ>
double tapSumOf(const EntryGrid::Block& b, const Taps& tx, const Taps& ty, const Taps& tz) {
    const int nx = NX ? NX : tx.count, ny = NY ? NY : ty.count, nz = NZ ? NZ : tz.count;
    double sum = 0.0;
    for (int i = 0; i < nx; ++i) {
        double plane = 0.0;
        for (int j = 0; j < ny; ++j) {
            const uint32_t row = b.rows[tx.first + i - b.x0][ty.first + j - b.y0] >> (tz.first - b.z0);
            double r = 0.0;
            for (int k = 0; k < nz; ++k) r += tz.w[k] * double((row >> k) & 1u);
            plane += ty.w[j] * r;
        }
        sum += tx.w[i] * plane;
    }
    return sum;
}

/// tapSumOf() unrolled for the counts the filter and the gradient use (3 or 4 per axis).
double tapSum(const EntryGrid::Block& b, const Taps& tx, const Taps& ty, const Taps& tz) {
    const auto in34 = [](int n) { return n == 3 || n == 4; };
    if (!in34(tx.count) || !in34(ty.count) || !in34(tz.count)) return tapSumOf<0, 0, 0>(b, tx, ty, tz);
    switch ((tx.count - 3) << 2 | (ty.count - 3) << 1 | (tz.count - 3)) {
        case 0: return tapSumOf<3, 3, 3>(b, tx, ty, tz);
        case 1: return tapSumOf<3, 3, 4>(b, tx, ty, tz);
        case 2: return tapSumOf<3, 4, 3>(b, tx, ty, tz);
        case 3: return tapSumOf<3, 4, 4>(b, tx, ty, tz);
        case 4: return tapSumOf<4, 3, 3>(b, tx, ty, tz);
        case 5: return tapSumOf<4, 3, 4>(b, tx, ty, tz);
        case 6: return tapSumOf<4, 4, 3>(b, tx, ty, tz);
        default: return tapSumOf<4, 4, 4>(b, tx, ty, tz);
    }
}

bool oneBrick(const Taps& t) { return (t.first >> 3) == ((t.first + t.count - 1) >> 3); }

}  // namespace

double EntryGrid::smoothed(const glm::dvec3& p, double h) const {
    const Taps tx = boxTentTaps(p.x, h), ty = boxTentTaps(p.y, h), tz = boxTentTaps(p.z, h);
    Block b;
    gather(tx.first, ty.first, tz.first, tx.count, ty.count, tz.count, b);
    // Inside one empty brick or full tile the value is exact, not a sum of rounded weights.
    if (b.uniform >= 0) return double(b.uniform);
    return tapSum(b, tx, ty, tz);
}

glm::dvec3 EntryGrid::filteredGradient(const glm::dvec3& p) const {
    const double h = kGradientHalfWidth;
    // Taps of each axis at p - 1, p and p + 1 (index 0, 1, 2); every evaluation point moves
    // along one axis only. Their union spans at most 6 voxels per axis.
    Taps t[3][3];
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        t[a][0] = boxTentTaps(p[a] - 1.0, h);
        t[a][1] = boxTentTaps(p[a], h);
        t[a][2] = boxTentTaps(p[a] + 1.0, h);
        lo[a] = t[a][0].first;
        hi[a] = t[a][2].first + t[a][2].count - 1;
    }
    Block b;
    gather(lo[0], lo[1], lo[2], int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1),
           int(hi[2] - lo[2] + 1), b);
    // smoothed() at the point whose axis a is at offset s (0: -1, 2: +1), bit for bit.
    const auto at = [&](int a, int s) {
        const Taps& tx = t[0][a == 0 ? s : 1];
        const Taps& ty = t[1][a == 1 ? s : 1];
        const Taps& tz = t[2][a == 2 ? s : 1];
        if (oneBrick(tx) && oneBrick(ty) && oneBrick(tz)) {
            int uniform = -1;
            brickWords(tx.first >> 3, ty.first >> 3, tz.first >> 3, uniform);
            if (uniform >= 0) return double(uniform);
        }
        return tapSum(b, tx, ty, tz);
    };
    return 0.5 * glm::dvec3(at(0, 2) - at(0, 0), at(1, 2) - at(1, 0), at(2, 2) - at(2, 0));
}

uint8_t EntryGrid::dualOctants(int64_t bx, int64_t by, int64_t bz) const {
    const int64_t x = bx - mBrickLo[0] + 1, y = by - mBrickLo[1] + 1, z = bz - mBrickLo[2] + 1;
    const int64_t dx = mBrickDims[0] + 1, dy = mBrickDims[1] + 1, dz = mBrickDims[2] + 1;
    if (mEmpty || x < 0 || y < 0 || z < 0 || x >= dx || y >= dy || z >= dz) return 0;
    return mDual[size_t(x + dx * (y + dy * z))];
}

EntryGrid::Cell EntryGrid::interpolatedCell(const glm::dvec3& p) const {
    Cell cell;
    for (int a = 0; a < 3; ++a) cell.i0[a] = floorInt(p[a]);
    Block b;
    gather(cell.i0[0], cell.i0[1], cell.i0[2], 2, 2, 2, b);
    for (int i = 0; i < 8; ++i) cell.g[i] = double((b.rows[i >> 2][(i >> 1) & 1] >> (i & 1)) & 1u);
    return cell;
}

EntryGrid::Cell EntryGrid::filteredCell(const glm::dvec3& p) const {
    Cell cell;
    cell.offset = 0.5;
    for (int a = 0; a < 3; ++a) cell.i0[a] = floorInt(p[a] - 0.5);
    Block b;
    gather(cell.i0[0], cell.i0[1], cell.i0[2], 3, 3, 3, b);
    // Set voxels in each 2x2x2 corner block: pairs along z, then y, then x (exact integers).
    int pz[3][3][2], py[3][2][2];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int c = 0; c < 2; ++c) pz[i][j][c] = int((b.rows[i][j] >> c) & 1u) + int((b.rows[i][j] >> (c + 1)) & 1u);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 2; ++j)
            for (int c = 0; c < 2; ++c) py[i][j][c] = pz[i][j][c] + pz[i][j + 1][c];
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) cell.g[x << 2 | y << 1 | z] = double(py[x][y][z] + py[x + 1][y][z]) * 0.125;
    return cell;
}

EntryGrid::DualView EntryGrid::dualView(int64_t bx, int64_t by, int64_t bz) const {
    DualView v;
    v.x0 = bx * 8;
    v.y0 = by * 8;
    v.z0 = bz * 8;
    int uniform = -1;
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
            for (int c = 0; c < 2; ++c) v.words[a][b][c] = brickWords(bx + a, by + b, bz + c, uniform);
    return v;
}

bool EntryGrid::brickOccupied(int64_t bx, int64_t by, int64_t bz) const {
    const int64_t x = bx - mBrickLo[0], y = by - mBrickLo[1], z = bz - mBrickLo[2];
    if (mEmpty || x < 0 || y < 0 || z < 0 || x >= mBrickDims[0] || y >= mBrickDims[1] ||
        z >= mBrickDims[2])
        return false;
    return mBricks[size_t(x + mBrickDims[0] * (y + mBrickDims[1] * z))] != kEmpty;
}

int64_t EntryGrid::memoryBytes() const {
    return int64_t(mBricks.size() * sizeof(int32_t) + mLeaves.size() * sizeof(mLeaves[0]) +
                   mDual.size());
}

}  // namespace cryoatlas::render
