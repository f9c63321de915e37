// The ITK side of the segment benchmarks (bench_segment_peers, bench_components): a dense Mask as
// ITK's native input, an itk::Image<uint8_t, 3> of 0/1, and ConnectedComponentImageFilter run
// with a given thread count, plus the partition check of two dense labellings. Built only where
// ITK is found (the cryoatlas::itk_peer target).
#pragma once

#include <cstdint>
#include <unordered_map>

#include <itkConnectedComponentImageFilter.h>
#include <itkImage.h>
#include <itkMultiThreaderBase.h>

#include "atlas/core/mask.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::bench {

using ItkMask = itk::Image<uint8_t, 3>;
using ItkLabels = itk::Image<uint32_t, 3>;
using ItkComponents = itk::ConnectedComponentImageFilter<ItkMask, ItkLabels>;

/// The mask as 0/1 bytes in an ITK image of the same dims (rows converted in parallel).
inline ItkMask::Pointer toItk(const Mask& m) {
    auto image = ItkMask::New();
    ItkMask::SizeType size;
    for (unsigned a = 0; a < 3; ++a) size[a] = itk::SizeValueType(m.dim(int(a)));
    image->SetRegions(ItkMask::RegionType(size));
    image->Allocate();
    uint8_t* p = image->GetBufferPointer();
    const int64_t nx = m.dim(0), ny = m.dim(1);
    parallelFor(0, m.dim(2), 1, [&](int64_t z) {
        for (int64_t y = 0; y < ny; ++y) {
            const uint64_t* row = m.row(y, z);
            uint8_t* dst = p + nx * (y + ny * z);
            for (int64_t x = 0; x < nx; ++x) dst[x] = uint8_t((row[x >> 6] >> (x & 63)) & 1u);
        }
    });
    return image;
}

/// ITK's connected components of `image` (FullyConnected: 26-connectivity, else 6) on `threads`
/// work units; the filter, updated, holds the labels and GetObjectCount().
inline ItkComponents::Pointer itkComponents(const ItkMask::Pointer& image, bool fullyConnected,
                                            int threads) {
    auto f = ItkComponents::New();
    f->SetNumberOfWorkUnits(threads);
    f->SetFullyConnected(fullyConnected);
    f->SetInput(image);
    f->Update();
    return f;
}

/// True when two dense labellings of n voxels (0 = background) are the same partition.
inline bool samePartition(const uint32_t* a, const uint32_t* b, int64_t n) {
    std::unordered_map<uint32_t, uint32_t> ab, ba;
    for (int64_t i = 0; i < n; ++i) {
        const uint32_t x = a[i], y = b[i];
        if ((x == 0) != (y == 0)) return false;
        if (x == 0) continue;
        if (ab.emplace(x, y).first->second != y || ba.emplace(y, x).first->second != x)
            return false;
    }
    return true;
}

}  // namespace cryoatlas::bench
