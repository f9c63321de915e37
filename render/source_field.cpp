#include "render/source_field.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "atlas/core/error.h"

namespace cryoatlas::render {

SourceField::SourceField(std::string name, VoxelType type, const Dims& dims,
                         const Geometry& geometry, const void* voxels,
                         std::shared_ptr<const void> owner)
    : mName(std::move(name)), mType(type), mDims(dims), mGeometry(geometry),
      mWorldFromVoxel(geometry.worldFromVoxel()), mVoxelFromWorld(geometry.voxelFromWorld()),
      mVoxels(voxels), mOwner(std::move(owner)) {
    if (!voxels && voxelCount(dims) > 0)
        throw UsageError("source field '" + mName + "' has no voxels");
    if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1)
        throw UsageError("source field '" + mName + "' is empty (" + formatDims(dims) + ")");
    for (int a = 0; a < 3; ++a) mBricks[a] = (dims[a] + 7) >> 3;
    const int64_t bricks = mBricks[0] * mBricks[1] * mBricks[2];
    mTouchedWords = (bricks + 63) / 64;
    mTouched.reset(new std::atomic<uint64_t>[size_t(mTouchedWords)]);
    for (int64_t i = 0; i < mTouchedWords; ++i) mTouched[i].store(0, std::memory_order_relaxed);
}

std::shared_ptr<SourceField> SourceField::fromVolume(std::string name, AnyVolume volume) {
    auto owned = std::make_shared<AnyVolume>(std::move(volume));
    const void* voxels = bytesOf(*owned);
    return std::make_shared<SourceField>(std::move(name), voxelTypeOf(*owned), dimsOf(*owned),
                                         geometryOf(*owned), voxels, owned);
}

void SourceField::touch(int64_t x, int64_t y, int64_t z) const {
    const int64_t b = (x >> 3) + mBricks[0] * ((y >> 3) + mBricks[1] * (z >> 3));
    const uint64_t bit = uint64_t(1) << (b & 63);
    std::atomic<uint64_t>& w = mTouched[b >> 6];
    if (!(w.load(std::memory_order_relaxed) & bit)) w.fetch_or(bit, std::memory_order_relaxed);
}

void SourceField::touchStencil(int64_t x0, int64_t y0, int64_t z0, int64_t x1, int64_t y1,
                               int64_t z1) const {
    // Every distinct brick of the 2x2x2 stencil (usually one).
    const bool sx = (x0 >> 3) != (x1 >> 3), sy = (y0 >> 3) != (y1 >> 3), sz = (z0 >> 3) != (z1 >> 3);
    for (int k = 0; k <= int(sz); ++k)
        for (int j = 0; j <= int(sy); ++j)
            for (int i = 0; i <= int(sx); ++i) touch(i ? x1 : x0, j ? y1 : y0, k ? z1 : z0);
}

namespace {

/// The trilinear stencil of p clamped to the volume: base voxel, next voxel and weights.
struct Stencil {
    int64_t x0, y0, z0, x1, y1, z1;
    double fx, fy, fz;
};

Stencil stencilAt(const glm::dvec3& p, const Dims& d) {
    Stencil s{};
    const double c[3] = {std::clamp(p.x, 0.0, double(d[0] - 1)), std::clamp(p.y, 0.0, double(d[1] - 1)),
                         std::clamp(p.z, 0.0, double(d[2] - 1))};
    int64_t lo[3], hi[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        // NaN clamps to NaN; treat it as the first voxel rather than indexing with it.
        const double v = std::isnan(c[a]) ? 0.0 : c[a];
        lo[a] = std::min(int64_t(v), d[a] - 1);
        hi[a] = std::min(lo[a] + 1, d[a] - 1);
        f[a] = v - double(lo[a]);
    }
    s.x0 = lo[0]; s.y0 = lo[1]; s.z0 = lo[2];
    s.x1 = hi[0]; s.y1 = hi[1]; s.z1 = hi[2];
    s.fx = f[0]; s.fy = f[1]; s.fz = f[2];
    return s;
}

template <typename Get>
double trilinear(const Stencil& s, Get&& get) {
    const double c00 = get(s.x0, s.y0, s.z0) + s.fx * (get(s.x1, s.y0, s.z0) - get(s.x0, s.y0, s.z0));
    const double c10 = get(s.x0, s.y1, s.z0) + s.fx * (get(s.x1, s.y1, s.z0) - get(s.x0, s.y1, s.z0));
    const double c01 = get(s.x0, s.y0, s.z1) + s.fx * (get(s.x1, s.y0, s.z1) - get(s.x0, s.y0, s.z1));
    const double c11 = get(s.x0, s.y1, s.z1) + s.fx * (get(s.x1, s.y1, s.z1) - get(s.x0, s.y1, s.z1));
    const double c0 = c00 + s.fy * (c10 - c00), c1 = c01 + s.fy * (c11 - c01);
    return c0 + s.fz * (c1 - c0);
}

}  // namespace

glm::dvec3 SourceField::colour(const glm::dvec3& p) const {
    if (mType != VoxelType::Rgb8) throw UsageError("source '" + mName + "' is not a colour volume");
    const Stencil s = stencilAt(p, mDims);
    touchStencil(s.x0, s.y0, s.z0, s.x1, s.y1, s.z1);
    const auto* v = static_cast<const Rgb8*>(mVoxels);
    const int64_t sy = mDims[0], sz = mDims[0] * mDims[1];
    glm::dvec3 out;
    out.r = trilinear(s, [&](int64_t x, int64_t y, int64_t z) { return double(v[x + sy * y + sz * z].r); });
    out.g = trilinear(s, [&](int64_t x, int64_t y, int64_t z) { return double(v[x + sy * y + sz * z].g); });
    out.b = trilinear(s, [&](int64_t x, int64_t y, int64_t z) { return double(v[x + sy * y + sz * z].b); });
    return out;
}

template <typename T>
double SourceField::scalarAt(const glm::dvec3& p) const {
    const Stencil s = stencilAt(p, mDims);
    touchStencil(s.x0, s.y0, s.z0, s.x1, s.y1, s.z1);
    const auto* v = static_cast<const T*>(mVoxels);
    const int64_t sy = mDims[0], sz = mDims[0] * mDims[1];
    return trilinear(s, [&](int64_t x, int64_t y, int64_t z) { return double(v[x + sy * y + sz * z]); });
}

double SourceField::scalar(const glm::dvec3& p) const {
    switch (mType) {
        case VoxelType::UInt8: return scalarAt<uint8_t>(p);
        case VoxelType::UInt16: return scalarAt<uint16_t>(p);
        case VoxelType::Float32: return scalarAt<float>(p);
        case VoxelType::Rgb8: {
            const glm::dvec3 c = colour(p);
            return (c.r + c.g + c.b) / 3.0;
        }
    }
    return 0.0;
}

namespace {

/// The mean of sample() at the 8 points p + (+-h, +-h, +-h).
template <typename Sample>
auto boxMean(const glm::dvec3& p, double h, Sample&& sample) {
    auto sum = sample(p + glm::dvec3(-h, -h, -h));
    for (int i = 1; i < 8; ++i) sum += sample(p + glm::dvec3(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h));
    return sum / 8.0;
}

}  // namespace

glm::dmat3 SourceField::colourGradient(const glm::dvec3& p) const {
    const auto smooth = [&](const glm::dvec3& q) {
        return boxMean(q, kGradientHalfWidth, [&](const glm::dvec3& r) { return colour(r); });
    };
    glm::dmat3 g(0.0);
    for (int a = 0; a < 3; ++a) {
        glm::dvec3 e(0.0);
        e[a] = 1.0;
        const glm::dvec3 d = 0.5 * (smooth(p + e) - smooth(p - e));
        for (int c = 0; c < 3; ++c) g[c][a] = d[c];
    }
    return g;
}

glm::dvec3 SourceField::scalarGradient(const glm::dvec3& p) const {
    const auto smooth = [&](const glm::dvec3& q) {
        return boxMean(q, kGradientHalfWidth, [&](const glm::dvec3& r) { return scalar(r); });
    };
    glm::dvec3 g(0.0);
    for (int a = 0; a < 3; ++a) {
        glm::dvec3 e(0.0);
        e[a] = 1.0;
        g[a] = 0.5 * (smooth(p + e) - smooth(p - e));
    }
    return g;
}

int64_t SourceField::bricksTouched() const {
    int64_t n = 0;
    for (int64_t i = 0; i < mTouchedWords; ++i)
        n += std::popcount(mTouched[i].load(std::memory_order_relaxed));
    return n;
}

std::vector<Dims> SourceField::touchedBricks() const {
    std::vector<Dims> out;
    for (int64_t i = 0; i < mTouchedWords; ++i)
        for (uint64_t w = mTouched[i].load(std::memory_order_relaxed); w; w &= w - 1) {
            const int64_t b = 64 * i + std::countr_zero(w);
            out.push_back({b % mBricks[0], (b / mBricks[0]) % mBricks[1], b / (mBricks[0] * mBricks[1])});
        }
    return out;
}

int64_t SourceField::bytesTouched() const {
    return bricksTouched() * 512 * int64_t(voxelBytes(mType));
}

int64_t SourceField::bytes() const { return voxelCount(mDims) * int64_t(voxelBytes(mType)); }

}  // namespace cryoatlas::render
