// Equality with the OpenVDB reference tools on random masks: dilateActiveValues and
// erodeActiveValues with NN_FACE / NN_FACE_EDGE / NN_FACE_EDGE_VERTEX and `iterations` against
// the 6 / 18 / 26 elements of that radius, and segmentActiveVoxels against our 6-connected
// labelling as partitions (OpenVDB's segmentation floods face neighbours only: nodeMaskSegmentation
// and ConnectNodeMaskSegments in tools/LevelSetUtil.h visit the six face neighbours).
//
// Border: an OpenVDB grid is unbounded, while a dense mask has a hard border (our erosion ignores
// offsets that leave the volume, and dilation cannot grow past it). So the random foreground
// stays more than `iterations` voxels away from the border, where both agree by definition.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <random>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/Morphology.h>

#include "segment/mask_test_support.h"
#include "segment/components.h"
#include "segment/morphology.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using MaskLeaf = openvdb::MaskTree::LeafNodeType;

// Dense mask to MaskGrid, leaf by leaf: a leaf's value mask holds word x (local) with bit
// 8 * y + z (local), so each 8-voxel byte of a mask row scatters into 8 words.
openvdb::MaskGrid::Ptr toGrid(const Mask& m) {
    auto grid = openvdb::MaskGrid::create();
    for (int64_t z0 = 0; z0 < m.dim(2); z0 += 8)
        for (int64_t y0 = 0; y0 < m.dim(1); y0 += 8)
            for (int64_t x0 = 0; x0 < m.dim(0); x0 += 8) {
                uint64_t words[8] = {};
                bool any = false;
                for (int64_t z = z0; z < std::min(z0 + 8, m.dim(2)); ++z)
                    for (int64_t y = y0; y < std::min(y0 + 8, m.dim(1)); ++y) {
                        const uint64_t byte = (m.row(y, z)[x0 >> 6] >> (x0 & 63)) & 0xffu;
                        for (uint64_t b = byte; b; b &= b - 1) {
                            words[std::countr_zero(b)] |= uint64_t(1) << (8 * (y - y0) + (z - z0));
                            any = true;
                        }
                    }
                if (!any) continue;
                auto* leaf = new MaskLeaf(openvdb::Coord(int(x0), int(y0), int(z0)), false);
                for (int i = 0; i < 8; ++i) leaf->getValueMask().getWord<uint64_t>(i) = words[i];
                grid->tree().addLeaf(leaf);
            }
    return grid;
}

// Active voxels (and tiles) of a grid into a dense mask; false if any lies outside the dims.
template <typename GridT>
bool fromGrid(const GridT& grid, Mask& out) {
    bool inside = true;
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        openvdb::CoordBBox box;
        it.getBoundingBox(box);
        for (auto c = box.begin(); c; ++c) {
            const openvdb::Coord p = *c;
            if (!out.contains(p.x(), p.y(), p.z())) {
                inside = false;
                continue;
            }
            out.set(p.x(), p.y(), p.z(), true);
        }
    }
    return inside;
}

// Random noise and blobs, zero within `margin` of the border.
Mask randomInterior(const Dims& dims, int64_t margin, double density, uint64_t seed) {
    Mask m(dims);
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution on(density);
    std::uniform_real_distribution<double> u(0, 1);
    for (int64_t z = margin; z < dims[2] - margin; ++z)
        for (int64_t y = margin; y < dims[1] - margin; ++y)
            for (int64_t x = margin; x < dims[0] - margin; ++x)
                if (on(rng)) m.set(x, y, z, true);
    for (int b = 0; b < 6; ++b) {
        const double room =
            (double(std::min({dims[0], dims[1], dims[2]})) - 2 * double(margin) - 1) / 2;
        const double r = std::min(2 + 5 * u(rng), room);
        if (r < 1) continue;
        const double cx = margin + r + u(rng) * (double(dims[0]) - 2 * (margin + r) - 1);
        const double cy = margin + r + u(rng) * (double(dims[1]) - 2 * (margin + r) - 1);
        const double cz = margin + r + u(rng) * (double(dims[2]) - 2 * (margin + r) - 1);
        paintSphere(m, {cx, cy, cz}, r);
    }
    return m;
}

struct Pairing {
    openvdb::tools::NearestNeighbors nn;
    ElementShape shape;
};
const Pairing kPairings[] = {{openvdb::tools::NN_FACE, ElementShape::Face6},
                             {openvdb::tools::NN_FACE_EDGE, ElementShape::FaceEdge18},
                             {openvdb::tools::NN_FACE_EDGE_VERTEX, ElementShape::Full26}};

class OpenVdbReference : public ::testing::Test {
protected:
    static void SetUpTestSuite() { openvdb::initialize(); }
};

}  // namespace

TEST_F(OpenVdbReference, GridConversionRoundTrips) {
    const Mask m = randomInterior({77, 45, 29}, 0, 0.3, 1);
    Mask back(m.dims());
    ASSERT_TRUE(fromGrid(*toGrid(m), back));
    EXPECT_TRUE(back.sameBits(m));
    EXPECT_EQ(int64_t(toGrid(m)->activeVoxelCount()), m.count());
}

TEST_F(OpenVdbReference, DilationMatchesDilateActiveValues) {
    uint64_t seed = 10;
    for (const Dims& dims : {Dims{61, 53, 47}, Dims{130, 21, 19}})
        for (double density : {0.02, 0.2})
            for (int iterations : {1, 2, 3})
                for (const Pairing& p : kPairings) {
                    const Mask m = randomInterior(dims, iterations + 1, density, seed++);
                    auto grid = toGrid(m);
                    openvdb::tools::dilateActiveValues(grid->tree(), iterations, p.nn,
                                                       openvdb::tools::IGNORE_TILES);
                    Mask expected(dims);
                    ASSERT_TRUE(fromGrid(*grid, expected));
                    const Mask ours =
                        dilateMask(m, {p.shape, double(iterations), RadiusUnit::Voxels});
                    EXPECT_TRUE(ours.sameBits(expected))
                        << elementShapeName(p.shape) << " x" << iterations << " "
                        << formatDims(dims) << " " << density;
                }
}

TEST_F(OpenVdbReference, ErosionMatchesErodeActiveValues) {
    uint64_t seed = 100;
    for (const Dims& dims : {Dims{61, 53, 47}, Dims{130, 21, 19}})
        for (double density : {0.6, 0.9})
            for (int iterations : {1, 2})
                for (const Pairing& p : kPairings) {
                    const Mask m = randomInterior(dims, iterations + 1, density, seed++);
                    auto grid = toGrid(m);
                    openvdb::tools::erodeActiveValues(grid->tree(), iterations, p.nn,
                                                      openvdb::tools::IGNORE_TILES);
                    Mask expected(dims);
                    ASSERT_TRUE(fromGrid(*grid, expected));
                    const Mask ours =
                        erodeMask(m, {p.shape, double(iterations), RadiusUnit::Voxels});
                    EXPECT_GT(ours.count(), 0);
                    EXPECT_TRUE(ours.sameBits(expected))
                        << elementShapeName(p.shape) << " x" << iterations << " "
                        << formatDims(dims) << " " << density;
                }
}

TEST_F(OpenVdbReference, FaceComponentsMatchSegmentActiveVoxelsAsPartitions) {
    uint64_t seed = 1000;
    // segmentActiveVoxels makes one grid per component, so it slows down with many of them:
    // sparse noise (many small components) on a small volume, denser noise on a larger one.
    for (const auto& [dims, density] :
         {std::pair{Dims{37, 29, 23}, 0.05}, std::pair{Dims{37, 29, 23}, 0.25},
          std::pair{Dims{130, 21, 19}, 0.4}}) {
        const Mask m = randomInterior(dims, 0, density, seed++);
        std::vector<openvdb::MaskGrid::Ptr> segments;
        openvdb::tools::segmentActiveVoxels(*toGrid(m), segments);
        const ComponentLabels ours = labelComponents(m, Connectivity::Face6);
        ASSERT_EQ(int64_t(segments.size()), ours.count) << formatDims(dims) << " " << density;
        // Each segment maps onto one of our labels, of the same size, and no label twice.
        std::vector<uint8_t> used(size_t(ours.count) + 1, 0);
        for (const auto& segment : segments) {
            uint32_t label = 0;
            int64_t n = 0;
            bool consistent = true;
            for (auto it = segment->cbeginValueOn(); it; ++it) {
                openvdb::CoordBBox box;
                it.getBoundingBox(box);
                for (auto c = box.begin(); c; ++c) {
                    const openvdb::Coord p = *c;
                    const uint32_t l = ours.labels.contains(p.x(), p.y(), p.z())
                                           ? ours.labels(p.x(), p.y(), p.z())
                                           : 0;
                    if (n == 0) label = l;
                    consistent = consistent && l == label && l != 0;
                    ++n;
                }
            }
            ASSERT_TRUE(consistent);
            ASSERT_FALSE(used[label]);
            used[label] = 1;
            EXPECT_EQ(ours.sizes[label - 1], n);
        }
    }
}
