#include "ingest/downsample.h"

#include <string>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::ingest {

namespace {

template <typename T>
Volume<T> blockAverage(const Volume<T>& in, const BlockSize& b, bool threaded) {
    const DownsampledGrid grid = downsampledGrid(in.dims(), in.geometry(), b);
    const Dims& od = grid.dims;
    Volume<T> out = Volume<T>::uninitialised(od, grid.geometry);

    constexpr int channels = std::is_same_v<T, Rgb8> ? 3 : 1;
    using Acc = std::conditional_t<std::is_same_v<T, float>, double, uint64_t>;
    const uint64_t n = uint64_t(b[0] * b[1] * b[2]);
    parallelFor(0, od[2], 1, [&](int64_t z) {
        std::vector<Acc> acc(static_cast<size_t>(od[0]) * channels);
        for (int64_t y = 0; y < od[1]; ++y) {
            std::fill(acc.begin(), acc.end(), Acc(0));
            for (int64_t dz = 0; dz < b[2]; ++dz)
                for (int64_t dy = 0; dy < b[1]; ++dy) {
                    const T* row = &in(0, y * b[1] + dy, z * b[2] + dz);
                    for (int64_t x = 0; x < od[0]; ++x)
                        for (int64_t dx = 0; dx < b[0]; ++dx) {
                            const T& v = row[x * b[0] + dx];
                            if constexpr (channels == 3) {
                                acc[size_t(3 * x)] += v.r;
                                acc[size_t(3 * x + 1)] += v.g;
                                acc[size_t(3 * x + 2)] += v.b;
                            } else {
                                acc[size_t(x)] += Acc(v);
                            }
                        }
                }
            T* dst = &out(0, y, z);
            for (int64_t x = 0; x < od[0]; ++x) {
                if constexpr (channels == 3) {
                    dst[x] = Rgb8{uint8_t((acc[size_t(3 * x)] * 2 + n) / (2 * n)),
                                  uint8_t((acc[size_t(3 * x + 1)] * 2 + n) / (2 * n)),
                                  uint8_t((acc[size_t(3 * x + 2)] * 2 + n) / (2 * n))};
                } else if constexpr (std::is_same_v<T, float>) {
                    dst[x] = float(acc[size_t(x)] / double(n));
                } else {
                    dst[x] = T((acc[size_t(x)] * 2 + n) / (2 * n));  // round half up
                }
            }
        }
    }, threaded);
    return out;
}

}  // namespace

DownsampledGrid downsampledGrid(const Dims& d, const Geometry& geometry, const BlockSize& block) {
    for (int a = 0; a < 3; ++a) {
        if (block[a] < 1)
            throw UsageError(std::string("down-sampling block size along ") + "xyz"[a] +
                             " must be >= 1, got " + std::to_string(block[a]));
        if (block[a] > d[a])
            throw UsageError(std::string("down-sampling block size along ") + "xyz"[a] + " (" +
                             std::to_string(block[a]) + ") exceeds the volume's " +
                             std::to_string(d[a]) + " voxels");
    }
    DownsampledGrid out{{d[0] / block[0], d[1] / block[1], d[2] / block[2]}, geometry};
    // The first output voxel's centre is the centre of the first block: (b - 1) / 2 input voxels
    // along each index axis from the input's first centre.
    Geometry& g = out.geometry;
    glm::dvec3 shift{0.0};
    for (int a = 0; a < 3; ++a) shift[a] = g.spacing[a] * double(block[a] - 1) / 2.0;
    g.origin += g.direction * shift;
    for (int a = 0; a < 3; ++a) g.spacing[a] *= double(block[a]);
    return out;
}

AnyVolume downsample(const AnyVolume& volume, const BlockSize& block, bool threaded) {
    return std::visit([&](const auto& v) -> AnyVolume { return blockAverage(v, block, threaded); },
                      volume);
}

}  // namespace cryoatlas::ingest
