// Realistic test masks for the segment benchmarks: a thresholded two-octave smooth value-noise
// field (organ-like blobs), and the conversion of a dense Mask to OpenVDB's MaskGrid, the peers'
// native format, by whole 8^3 leaves.
#pragma once

#include <bit>
#include <cstdint>
#include <random>
#include <vector>

#include <openvdb/openvdb.h>

#include "atlas/core/mask.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::bench {

using MaskLeaf = openvdb::MaskTree::LeafNodeType;

// Smooth value noise: random lattice values, smoothstep-trilinear between them, two octaves;
// evaluated separably (z, then y, then x) so a 512^3 field takes well under a second.
class NoiseField {
public:
    NoiseField(int64_t n, uint64_t seed) : mN(n) {
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<float> u(0, 1);
        for (auto [cell, weight] : {std::pair{int64_t(40), 1.0f}, std::pair{int64_t(13), 0.4f}}) {
            Octave o;
            o.cell = cell;
            o.weight = weight;
            o.l = n / cell + 2;
            o.lattice.resize(size_t(o.l * o.l * o.l));
            for (float& v : o.lattice) v = u(rng);
            for (int64_t x = 0; x < n; ++x) {
                o.ix.push_back(int32_t(x / cell));
                o.tx.push_back(smooth(float(x % cell) / float(cell)));
            }
            mOctaves.push_back(std::move(o));
        }
    }

    // Field values of slice z, row by row: fn(y, const float* values).
    template <typename Fn>
    void slice(int64_t z, Fn&& fn) const {
        std::vector<std::vector<float>> planes, lines;
        for (const Octave& o : mOctaves) {
            const int64_t iz = z / o.cell;
            const float tz = smooth(float(z % o.cell) / float(o.cell));
            std::vector<float> p(size_t(o.l * o.l));
            for (int64_t i = 0; i < o.l * o.l; ++i)
                p[size_t(i)] = lerp(o.lattice[size_t(i + o.l * o.l * iz)],
                                    o.lattice[size_t(i + o.l * o.l * (iz + 1))], tz);
            planes.push_back(std::move(p));
            lines.emplace_back(size_t(o.l));
        }
        std::vector<float> values(static_cast<size_t>(mN));
        for (int64_t y = 0; y < mN; ++y) {
            std::fill(values.begin(), values.end(), 0.0f);
            for (size_t k = 0; k < mOctaves.size(); ++k) {
                const Octave& o = mOctaves[k];
                const int64_t iy = y / o.cell;
                const float ty = smooth(float(y % o.cell) / float(o.cell));
                for (int64_t ix = 0; ix < o.l; ++ix)
                    lines[k][size_t(ix)] = lerp(planes[k][size_t(ix + o.l * iy)],
                                                planes[k][size_t(ix + o.l * (iy + 1))], ty);
                for (int64_t x = 0; x < mN; ++x) {
                    const int32_t i = o.ix[size_t(x)];
                    values[size_t(x)] += o.weight * lerp(lines[k][size_t(i)],
                                                         lines[k][size_t(i + 1)], o.tx[size_t(x)]);
                }
            }
            fn(y, values.data());
        }
    }

private:
    struct Octave {
        int64_t cell = 1, l = 0;
        float weight = 1;
        std::vector<float> lattice;
        std::vector<int32_t> ix;
        std::vector<float> tx;
    };
    static float smooth(float t) { return t * t * (3 - 2 * t); }
    static float lerp(float a, float b, float t) { return a + (b - a) * t; }

    int64_t mN;
    std::vector<Octave> mOctaves;
};

// The field thresholded at its `fraction` upper quantile (from a 4096-bin histogram), zero
// within `margin` voxels of the border.
inline Mask blobMask(int64_t n, double fraction, int64_t margin, uint64_t seed) {
    const NoiseField field(n, seed);
    constexpr int kBins = 4096;
    constexpr float kMax = 1.4f;  // weights 1 + 0.4
    using Histogram = std::vector<int64_t>;
    const Histogram hist = parallelReduce(
        int64_t(0), n, 4, Histogram(kBins, 0),
        [&](int64_t z0, int64_t z1) {
            Histogram h(kBins, 0);
            for (int64_t z = z0; z < z1; ++z)
                field.slice(z, [&](int64_t, const float* v) {
                    for (int64_t x = 0; x < n; ++x)
                        ++h[size_t(std::clamp(int(v[x] / kMax * kBins), 0, kBins - 1))];
                });
            return h;
        },
        [](Histogram a, const Histogram& b) {
            for (size_t i = 0; i < a.size(); ++i) a[i] += b[i];
            return a;
        });
    int64_t above = 0;
    int bin = kBins;
    while (bin > 0 && double(above + hist[size_t(bin - 1)]) <= fraction * double(n * n * n))
        above += hist[size_t(--bin)];
    const float threshold = float(bin) / kBins * kMax;
    Mask m({n, n, n});
    parallelFor(margin, n - margin, 1, [&](int64_t z) {
        field.slice(z, [&](int64_t y, const float* v) {
            if (y < margin || y >= n - margin) return;
            uint64_t* row = m.row(y, z);
            for (int64_t x = margin; x < n - margin; ++x)
                if (v[x] >= threshold) row[x >> 6] |= uint64_t(1) << (x & 63);
        });
    });
    return m;
}

// Dense mask to MaskGrid: leaves built in parallel (a leaf's word x holds bit 8 y + z), then
// added to the tree in order.
inline openvdb::MaskGrid::Ptr toGrid(const Mask& m) {
    const int64_t bx = (m.dim(0) + 7) / 8, by = (m.dim(1) + 7) / 8, bz = (m.dim(2) + 7) / 8;
    std::vector<MaskLeaf*> leaves(size_t(bx * by * bz), nullptr);
    parallelFor(0, bz, 1, [&](int64_t kz) {
        for (int64_t ky = 0; ky < by; ++ky)
            for (int64_t kx = 0; kx < bx; ++kx) {
                uint64_t words[8] = {};
                bool any = false;
                const int64_t x0 = 8 * kx, y0 = 8 * ky, z0 = 8 * kz;
                for (int64_t z = z0; z < std::min(z0 + 8, m.dim(2)); ++z)
                    for (int64_t y = y0; y < std::min(y0 + 8, m.dim(1)); ++y) {
                        const uint64_t byte = (m.row(y, z)[x0 >> 6] >> (x0 & 63)) & 0xffu;
                        for (uint64_t b = byte; b; b &= b - 1)
                            words[std::countr_zero(b)] |= uint64_t(1) << (8 * (y - y0) + (z - z0));
                        any = any || byte;
                    }
                if (!any) continue;
                auto* leaf = new MaskLeaf(openvdb::Coord(int(x0), int(y0), int(z0)), false);
                for (int i = 0; i < 8; ++i) leaf->getValueMask().getWord<uint64_t>(i) = words[i];
                leaves[size_t(kx + bx * (ky + by * kz))] = leaf;
            }
    });
    auto grid = openvdb::MaskGrid::create();
    for (MaskLeaf* leaf : leaves)
        if (leaf) grid->tree().addLeaf(leaf);
    return grid;
}

}  // namespace cryoatlas::bench
