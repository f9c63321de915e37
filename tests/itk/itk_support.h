// Shared helpers of the differential tests against ITK: a Mask as an itk::Image<uint8_t, 3> (0/1,
// with the mask's spacing) and back, the comparison of two labellings as partitions, and blob
// masks (unions of random balls, optionally hollowed into shells so that they hold cavities).
#pragma once

#include <cstdint>
#include <random>
#include <unordered_map>

#include <itkImage.h>

#include "atlas/core/mask.h"
#include "support/mask_support.h"

namespace cryoatlas::test {

using ItkMaskImage = itk::Image<uint8_t, 3>;

/// The mask as a 0/1 ITK image with the mask's spacing (origin 0, identity direction).
inline ItkMaskImage::Pointer toItk(const Mask& m) {
    auto image = ItkMaskImage::New();
    ItkMaskImage::SizeType size;
    for (unsigned a = 0; a < 3; ++a) size[a] = itk::SizeValueType(m.dim(int(a)));
    image->SetRegions(ItkMaskImage::RegionType(size));
    ItkMaskImage::SpacingType spacing;
    for (unsigned a = 0; a < 3; ++a) spacing[a] = m.geometry().spacing[int(a)];
    image->SetSpacing(spacing);
    image->Allocate();
    uint8_t* p = image->GetBufferPointer();
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) *p++ = m.get(x, y, z) ? 1 : 0;
    return image;
}

/// Voxels of `image` equal to `foreground` as a mask with `like`'s dims and geometry.
template <typename Image>
Mask fromItk(const Image* image, const Mask& like, typename Image::PixelType foreground = 1) {
    Mask m(like.dims(), like.geometry());
    const auto* p = image->GetBufferPointer();
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) m.set(x, y, z, *p++ == foreground);
    return m;
}

/// True when two label volumes of n voxels (0 = background) are the same partition: the same
/// background and a one-to-one map between their labels.
template <typename A, typename B>
bool samePartition(const A* a, const B* b, int64_t n) {
    std::unordered_map<uint64_t, uint64_t> ab, ba;
    for (int64_t i = 0; i < n; ++i) {
        const uint64_t x = uint64_t(a[i]), y = uint64_t(b[i]);
        if ((x == 0) != (y == 0)) return false;
        if (x == 0) continue;
        if (ab.emplace(x, y).first->second != y || ba.emplace(y, x).first->second != x)
            return false;
    }
    return true;
}

/// A union of `blobs` random balls of radius 1 .. maxRadius voxels (fixed seed) with `geometry`;
/// with `shells`, every other ball of radius above 3 is hollowed (its inner ball cleared before
/// the next ball is painted), which leaves cavities for hole filling.
inline Mask blobMask(const Dims& dims, int blobs, double maxRadius, uint64_t seed,
                     bool shells = false, const Geometry& geometry = {}) {
    Mask m(dims, geometry);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int b = 0; b < blobs; ++b) {
        const glm::dvec3 c(u(rng) * double(dims[0]), u(rng) * double(dims[1]),
                           u(rng) * double(dims[2]));
        const double r = 1 + u(rng) * (maxRadius - 1);
        paintSphere(m, c, r);
        if (shells && b % 2 == 0 && r > 3) {
            Mask inner(dims);
            paintSphere(inner, c, r - 2);
            for (int64_t i = 0; i < m.wordCount(); ++i) m.words()[i] &= ~inner.words()[i];
        }
    }
    return m;
}

}  // namespace cryoatlas::test
