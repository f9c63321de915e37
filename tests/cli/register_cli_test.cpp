// `register --segments`: the per-zoom-segment 2-D registration of a label stack whose camera
// zoom changed between runs of slices (the LBL frog's masks against its photos), as a curator
// runs it: one similarity per segment, printed with its residuals, and the stack resampled onto
// the fixed grid as a new source.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "atlas/core/volume.h"
#include "ingest/nrrd.h"
#include "ingest/slice_stack.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

nlohmann::json cliJson(const std::string& args, const fs::path& scratch) {
    const RunResult r = runCli(args + " --json", scratch);
    EXPECT_EQ(r.status, 0) << args << ": " << r.err;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
}

TEST(RegisterCli, SegmentsResampleALabelStackPerZoomSegment) {
    // A label stack drawn with the camera shifted by (+3, -2) px on slices 0-19 and scaled 0.5
    // about the origin on the rest: the segments file pairs points of each run.
    TempDir dir;
    auto cli = [&](const std::string& args) { return runCli(args, dir.path()); };
    auto json = [&](const std::string& args) { return cliJson(args, dir.path()); };
    auto write = [&](const std::string& name, const nlohmann::json& j) {
        const fs::path p = dir.path() / name;
        writeFile(p, j.dump(2));
        return p;
    };
    const Dims d{40, 30, 32};
    Volume<uint8_t> fixed(d, 0), moving(d, 0);
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 8; y < 20; ++y)
            for (int64_t x = 10; x < 26; ++x) fixed(x, y, z) = 1 + uint8_t(z % 3);
    auto toMoving = [](int64_t z, double x, double y) {
        return z < 20 ? glm::dvec2(x - 3, y + 2) : glm::dvec2(x * 0.5, y * 0.5);
    };
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
                const glm::dvec2 m = toMoving(z, double(x), double(y));
                if (m.x == std::floor(m.x) && m.y == std::floor(m.y) && m.x >= 0 && m.y >= 0 &&
                    m.x < double(d[0]) && m.y < double(d[1]))
                    moving(int64_t(m.x), int64_t(m.y), z) = fixed(x, y, z);
            }
    const fs::path fixedDir = dir.path() / "seg_fixed", movingFile = dir.path() / "seg_moving.nrrd";
    ingest::writeSliceStack(AnyVolume(fixed), fixedDir);
    ingest::writeNrrd(AnyVolume(moving), movingFile, ingest::NrrdEncoding::Raw);
    const std::string a = q(dir.path() / "seg_atlas");
    ASSERT_EQ(cli("init " + a).status, 0);
    json("ingest " + a + " --name fixed --modality mri " + q(fixedDir));
    json("ingest " + a + " --name moving --modality mri " + q(movingFile));
    nlohmann::json segments = {{"units", "pixel"}, {"segments", nlohmann::json::array()}};
    for (auto [name, first, last] : {std::tuple{"near", 0, 19}, std::tuple{"far", 20, 31}}) {
        nlohmann::json pairs = nlohmann::json::array();
        int i = 0;
        for (auto [x, y] : {std::pair{4.0, 6.0}, std::pair{30.0, 8.0}, std::pair{12.0, 26.0}, std::pair{34.0, 22.0}}) {
            const glm::dvec2 m = toMoving(first, x, y);
            pairs.push_back({{"name", std::string(name) + std::to_string(i++)},
                             {"slice", first},
                             {"moving", {m.x, m.y}},
                             {"fixed", {x, y}}});
        }
        segments["segments"].push_back({{"name", name}, {"slices", {first, last}}, {"pairs", pairs}});
    }
    const fs::path segFile = write("segments.json", segments);
    const nlohmann::json r = json("register " + a + " --source moving --to fixed --segments " +
                                  q(segFile) + " --name moving_on_fixed");
    ASSERT_EQ(r["segments"].size(), 2u);
    EXPECT_NEAR(r["segments"][0]["scale"].get<double>(), 1.0, 1e-9);
    EXPECT_NEAR(r["segments"][0]["translationPx"][0].get<double>(), 3.0, 1e-9);
    EXPECT_NEAR(r["segments"][1]["scale"].get<double>(), 2.0, 1e-9);
    EXPECT_LT(r["segments"][1]["rmsPx"].get<double>(), 1e-6);
    // On the shifted run every fixed pixel maps to a moving pixel exactly: the new source on the
    // fixed grid holds the fixed labels again.
    const fs::path slice = dir.path() / "moving_on_fixed_z5.png";
    ASSERT_EQ(cli("slice " + a + " --source moving_on_fixed --z 5 --out " + q(slice)).status, 0);
    const AnyVolume back = ingest::readSliceStack({slice});
    const auto& labels = std::get<Volume<uint8_t>>(back);
    for (int64_t y = 0; y < d[1]; ++y)
        for (int64_t x = 0; x < d[0]; ++x) ASSERT_EQ(labels(x, y, 0), fixed(x, y, 5)) << x << "," << y;
    const nlohmann::json info = json("info " + a);
    bool found = false;
    for (const auto& s : info["sources"])
        if (s["name"] == "moving_on_fixed") {
            found = true;
            EXPECT_EQ(s["dims"], (nlohmann::json{40, 30, 32}));
            EXPECT_EQ(s["provenance"]["registeredFrom"], "moving");
        }
    EXPECT_TRUE(found);
    const RunResult noName = cli("register " + a + " --source moving --to fixed --segments " + q(segFile));
    EXPECT_EQ(noName.status, 2) << noName.err;  // a usage error
    EXPECT_NE(noName.err.find("--name"), std::string::npos) << noName.err;
}

}  // namespace
}  // namespace cryoatlas::test
