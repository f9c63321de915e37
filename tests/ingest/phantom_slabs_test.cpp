// The phantom by slabs: PhantomColourReader gives, for slabs of 1, 2 and 7 slices (thinner than
// the rasteriser's 8^3 blocks, and not dividing the volume), exactly makePhantom's colour volume
// and labels, with slab artefacts on; and the sparse ground truth built from those slabs reads
// back as the dense labels (one mask grid per object), with their hash and voxel counts.
#include <gtest/gtest.h>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/label_grid.h"
#include "ingest/phantom.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

TEST(PhantomSlabs, SlabsOfAnyThicknessAreTheWholePhantomAndItsGroundTruth) {
    PhantomOptions o;
    o.size = {40, 36, 29};
    o.slabArtefacts = true;
    const Phantom whole = makePhantom(o);
    for (int64_t slab : {1, 2, 7}) {
        SCOPED_TRACE("slab of " + std::to_string(slab));
        std::optional<LabelGridBuilder> truth;
        PhantomColourReader reader(o, [&](int64_t z0, const Volume<uint8_t>& l) { truth->add(z0, l); });
        truth.emplace(reader.dims(), reader.geometry());
        EXPECT_EQ(reader.dims(), o.size);
        EXPECT_TRUE(reader.geometry() == whole.rgb.geometry());
        Volume<Rgb8> rgb(o.size);
        for (int64_t z = 0; z < o.size[2]; z += slab) {
            AnyVolume part = makeVolume(VoxelType::Rgb8, {o.size[0], o.size[1],
                                                          std::min(slab, o.size[2] - z)});
            reader.read(z, part, Progress::none(), true);
            const auto& p = std::get<Volume<Rgb8>>(part);
            std::copy(p.data(), p.data() + p.size(), rgb.slice(z));
        }
        EXPECT_TRUE(std::equal(rgb.data(), rgb.data() + rgb.size(), whole.rgb.data()));
        const LabelGridBuilder::Result r = truth->finish();
        EXPECT_EQ(r.contentHash, hashVolume(AnyVolume(whole.labels)));
        const Volume<uint8_t> back = labelsFromGrids(r.grids, o.size);
        EXPECT_TRUE(std::equal(back.data(), back.data() + back.size(), whole.labels.data()));
        int64_t total = 0;
        for (size_t l = 0; l < r.voxelsByLabel.size(); ++l) {
            EXPECT_EQ(r.voxelsByLabel[l],
                      std::count(whole.labels.data(), whole.labels.data() + whole.labels.size(),
                                 uint8_t(l)));
            total += r.voxelsByLabel[l];
        }
        EXPECT_EQ(total, whole.labels.size());
        // One grid per label; sparse: a label's uniform blocks are tiles, so each grid has fewer
        // leaves than the volume has blocks, and the gel has none.
        ASSERT_EQ(r.grids.size(), r.voxelsByLabel.size() - 1);
        for (size_t l = 0; l < r.grids.size(); ++l) {
            EXPECT_EQ(int64_t(r.grids[l]->activeVoxelCount()), r.voxelsByLabel[l + 1]) << l + 1;
            EXPECT_LT(r.grids[l]->tree().leafCount(), size_t(5 * 5 * 4));
        }
    }
}

TEST(PhantomSlabs, TheGroundTruthWantsItsSlicesInOrder) {
    LabelGridBuilder b({8, 8, 4}, Geometry{});
    b.add(0, Volume<uint8_t>({8, 8, 2}, 3));
    EXPECT_THROW(b.add(3, Volume<uint8_t>({8, 8, 1})), UsageError);  // a gap
    EXPECT_THROW(b.add(2, Volume<uint8_t>({7, 8, 1})), UsageError);  // another width
    EXPECT_THROW(b.finish(), UsageError);                             // slices missing
    PhantomOptions o;
    o.size = {16, 16, 9000};
    EXPECT_THROW(PhantomColourReader{o}, UsageError);  // beyond 8192 slices
}

}  // namespace
}  // namespace cryoatlas::ingest
