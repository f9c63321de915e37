// Sources stream into the atlas: ingest reads slabs of 1, 2 or 7 slices (thinner than a
// down-sampling block, and not dividing the volume) and stores exactly what reading the whole
// stack and down-sampling it in memory stores (the same content hash, the same blob bytes, the
// same geometry); Visible Human slices record their missing ones; and a slice that fails half way
// through, or a cancel, leaves the atlas as it was: no row, no blob, no temp file.
#include <gtest/gtest.h>

#include <filesystem>

#include <openvdb/openvdb.h>

#include "atlas/app/ingest.h"
#include "atlas/app/phantom.h"
#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/nrrd.h"
#include "ingest/phantom.h"
#include "ingest/slice_stack.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

Volume<Rgb8> colourPattern(const Dims& d) {
    Volume<Rgb8> v(d);
    for (int64_t i = 0; i < v.size(); ++i) {
        const auto k = uint32_t(i) * 2654435761u;
        v.data()[i] = Rgb8{uint8_t(k >> 8), uint8_t(k >> 16), uint8_t(k >> 24)};
    }
    return v;
}

size_t filesUnder(const fs::path& dir) {
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
    return n;
}

class SourceStream : public ::testing::Test {
protected:
    void SetUp() override {
        ingest::writeSliceStack(AnyVolume(colourPattern({16, 12, 23})), dir / "rgb");
        atlas.emplace(store::Atlas::create(dir / "atlas"));
    }
    app::IngestRequest request(const std::string& name) const {
        app::IngestRequest r;
        r.name = name;
        r.modality = "rgb";
        r.inputs = {(dir / "rgb").string()};
        r.spacing = glm::dvec3{0.33, 0.33, 1.0};
        r.origin = glm::dvec3{-5, 2, 40};
        return r;
    }
    TempDir dir;
    std::optional<store::Atlas> atlas;
};

TEST_F(SourceStream, SlabsOfAnyThicknessStoreWhatTheWholeVolumeStores) {
    const size_t sliceBytes = 16 * 12 * 3;
    for (const ingest::BlockSize block : {ingest::BlockSize{1, 1, 1}, ingest::BlockSize{2, 2, 3}}) {
        // The whole stack read into memory, given its geometry and down-sampled there.
        AnyVolume whole = ingest::readSliceStack(ingest::listSliceFiles({(dir / "rgb").string()}));
        geometryOf(whole).spacing = {0.33, 0.33, 1.0};
        geometryOf(whole).origin = {-5, 2, 40};
        if (block != ingest::BlockSize{1, 1, 1}) whole = ingest::downsample(whole, block);
        const Geometry geometry = geometryOf(whole);
        geometryOf(whole) = Geometry{};
        ingest::writeNrrd(whole, dir / "expected.nrrd", ingest::NrrdEncoding::Raw);

        for (size_t slices : {size_t(1), size_t(2), size_t(7), size_t(0)}) {
            SCOPED_TRACE("block z " + std::to_string(block[2]) + ", slab budget of " +
                         std::to_string(slices) + " slices");
            app::IngestRequest r = request("rgb_" + std::to_string(block[2]) + "_" +
                                           std::to_string(slices));
            r.downsample = block;
            r.slabBytes = slices * sliceBytes;
            app::Execution exec;
            const store::SourceRecord s = app::ingestSource(*atlas, r, exec);
            EXPECT_EQ(s.contentHash, hashVolume(whole));
            EXPECT_EQ(s.dims, dimsOf(whole));
            EXPECT_TRUE(s.geometry == geometry);
            EXPECT_EQ(readFile(atlas->blobs().pathOf(s.blob)), readFile(dir / "expected.nrrd"));
            EXPECT_EQ(hashFile(atlas->blobs().pathOf(s.blob)), s.blob);
        }
    }
    EXPECT_EQ(atlas->sources().size(), 8u);
    EXPECT_EQ(atlas->blobs().list().size(), 2u);  // one blob per distinct volume
}

TEST_F(SourceStream, AFailureOrACancelHalfWayLeavesTheAtlasAsItWas) {
    const size_t before = filesUnder(dir / "atlas" / "objects");
    const int64_t events = atlas->lastEventId();
    // Slice 15 is cut short: the first slabs are read and written before it is met.
    const fs::path bad = dir / "rgb" / "0015.png";
    std::string bytes = readFile(bad);
    writeFile(bad, bytes.substr(0, bytes.size() / 2));
    app::IngestRequest r = request("broken");
    r.slabBytes = 2 * 16 * 12 * 3;
    app::Execution exec;
    try {
        app::ingestSource(*atlas, r, exec);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("0015.png"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(atlas->hasSource("broken"));
    EXPECT_EQ(atlas->lastEventId(), events);
    EXPECT_EQ(filesUnder(dir / "atlas" / "objects"), before);
    writeFile(bad, bytes);

    // A cancel between slabs.
    struct CancelAfter : Progress {
        void onAdvance(int64_t done) override {
            if (done >= 5) cancel();
        }
    } progress;
    app::Execution cancelling(0, &progress);
    EXPECT_THROW(app::ingestSource(*atlas, r, cancelling), CancelledError);
    EXPECT_FALSE(atlas->hasSource("broken"));
    EXPECT_EQ(filesUnder(dir / "atlas" / "objects"), before);
    EXPECT_NO_THROW(app::ingestSource(*atlas, r, exec));
}

TEST_F(SourceStream, VisibleHumanSlicesRecordTheirMissingSlices) {
    const Dims d{6, 4, 5};
    std::vector<std::string> inputs;
    for (int z = 0; z < d[2]; ++z) {
        std::string planar(size_t(3 * d[0] * d[1]), char(z == 3 ? 0 : 10 + z));
        inputs.push_back((dir / ("vh" + std::to_string(z) + ".raw")).string());
        writeFile(inputs.back(), planar);
    }
    app::IngestRequest r;
    r.name = "vh";
    r.modality = "rgb";
    r.inputs = inputs;
    r.rawWidth = d[0];
    r.rawHeight = d[1];
    r.slabBytes = 1;  // one slice at a time
    app::Execution exec;
    const store::SourceRecord s = app::ingestSource(*atlas, r, exec);
    EXPECT_EQ(s.provenance.at("kind"), "vh-raw");
    EXPECT_EQ(s.provenance.at("missingSlices"), nlohmann::json::array({3}));
    EXPECT_EQ(s.dims, d);
}

TEST_F(SourceStream, APhantomGoesStraightIntoTheAtlasWithItsGroundTruth) {
    app::PhantomIntoRequest r;
    r.atlas = (dir / "atlas").string();
    r.name = "phantom";
    r.truth = (dir / "truth.vdb").string();
    r.phantom.size = {32, 28, 21};
    r.slabBytes = 3 * 32 * 28 * 3;  // three slices at a time
    app::Execution exec;
    const app::PhantomIntoResult got = app::makePhantomInto(r, exec);
    const ingest::Phantom whole = ingest::makePhantom(r.phantom);
    EXPECT_EQ(got.source.contentHash, hashVolume(AnyVolume(whole.rgb)));
    EXPECT_TRUE(got.source.geometry == whole.rgb.geometry());
    EXPECT_EQ(got.labelHash, hashVolume(AnyVolume(whole.labels)));
    EXPECT_EQ(got.source.provenance.at("labelHash"), got.labelHash);
    EXPECT_EQ(got.objects, whole.description.at("objects").size());
    ASSERT_TRUE(fs::exists(dir / "truth.vdb"));
    // The truth file holds one mask grid per object, named after it.
    openvdb::io::File truth((dir / "truth.vdb").string());
    truth.open();
    const auto liver = truth.readGrid("liver");
    truth.close();
    ASSERT_TRUE(liver);
    int64_t liverVoxels = 0;
    for (int64_t i = 0; i < whole.labels.size(); ++i)
        liverVoxels += whole.labels.data()[i] != 0 &&
                       whole.description["objects"][whole.labels.data()[i] - 1]["name"] == "liver";
    EXPECT_EQ(int64_t(liver->activeVoxelCount()), liverVoxels);
    EXPECT_GT(liverVoxels, 0);
    const AnyVolume stored = app::loadSource(*atlas, atlas->source("phantom"));
    EXPECT_EQ(hashVolume(stored), got.source.contentHash);

    // The truth file is refused when it exists, the name when it is taken; neither changes
    // anything.
    const int64_t events = atlas->lastEventId();
    EXPECT_THROW(app::makePhantomInto(r, exec), UsageError);
    r.truth = (dir / "truth2.vdb").string();
    EXPECT_THROW(app::makePhantomInto(r, exec), ConflictError);
    EXPECT_FALSE(fs::exists(dir / "truth2.vdb"));
    EXPECT_EQ(atlas->lastEventId(), events);
}

}  // namespace
}  // namespace cryoatlas::test
