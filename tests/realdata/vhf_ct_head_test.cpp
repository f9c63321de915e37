// The Visible Human Female CT head walkthrough (vhf-ct-head/texture-N.png, 234 slices of 512x512
// 8-bit CT), run through the CLI as a curator would, in a temporary atlas: ingest the stack as a
// CT source, commit the two threshold recipes of examples/vhf-ct-head/ (skull: bone; skin: the
// body's outer surface), replay both from the raw slices, and render the cut scene with the id
// AOV. It checks that the recipes still pin this data, that the masks are the size a head and
// neck should have, that the bone lies inside the body, that replay reproduces both bit for bit,
// and that the image shows both entries; it reports the time of each step.
//
// The in-plane spacing is 0.98 mm, not the 0.49 mm the data's README assumes: at 0.49 mm the
// skull's largest breadth (141 voxels) and length (181 voxels) would be 69 and 89 mm, half of an
// adult skull's (about 135 and 178 mm for women), and a head rendered at 0.49 mm is twice as
// tall as it is wide; at 0.98 mm they are 138 and 177 mm. The slices are 1 mm apart as stated.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "atlas/core/image_file.h"
#include "support/figures.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

const fs::path kExample = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "vhf-ct-head";
constexpr const char* kSpacing = "0.98,0.98,1";

// Plausible sizes, in mm^3. Bone of the head and neck (skull, mandible, teeth, cervical spine):
// an adult skull's bone is about 0.5 to 0.7 L, so 0.3 to 0.9 L. The body above the shoulders
// and the top of the shoulders: a head is about 4 L, so 3.5 to 8 L.
constexpr double kBoneMinMm3 = 0.3e6, kBoneMaxMm3 = 0.9e6;
constexpr double kBodyMinMm3 = 3.5e6, kBodyMaxMm3 = 8.0e6;
// Bone voxels outside the body mask: the skin recipe's opening removes the thinnest bony septa
// between air cells (9 voxels of 568,058), so at most 1e-4 of the bone.
constexpr double kBoneOutsideBodyMaxFraction = 1e-4;

struct Timed {
    RunResult result;
    double seconds = 0.0;
};

Timed timedCli(const std::string& args, const fs::path& scratch) {
    const auto start = std::chrono::steady_clock::now();
    Timed t{runCli(args, scratch), 0.0};
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return t;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

nlohmann::json parseJson(const RunResult& r, const std::string& what) {
    EXPECT_EQ(r.status, 0) << what << ": " << r.err;
    return nlohmann::json::parse(r.out);
}

TEST(VhfCtHead, IngestCommitReplayRenderSkullAndSkin) {
    CRYOATLAS_REQUIRE_REAL_DATA("vhf-ct-head");
    TempDir dir;
    const fs::path atlas = dir / "atlas";
    const std::string a = quoted(atlas);
    ASSERT_EQ(runCli("init " + a, dir.path()).status, 0);

    const Timed ingest = timedCli("ingest " + a + " --name ct --modality ct --spacing " +
                                      std::string(kSpacing) + " --quiet " + quoted(dataDir),
                                  dir.path());
    ASSERT_EQ(ingest.result.status, 0) << ingest.result.err;
    const nlohmann::json info = parseJson(runCli("info " + a + " --json", dir.path()), "info");
    const nlohmann::json& source = info.at("sources").at(0);
    ASSERT_EQ(source.at("dims"), (std::vector<int>{512, 512, 234}));
    ASSERT_EQ(source.at("voxelType"), "uint8");

    // Commit both recipes; each must still pin this data.
    std::map<std::string, nlohmann::json> stats;
    std::map<std::string, double> commitSeconds;
    for (const std::string name : {"skull", "skin"}) {
        const fs::path recipe = kExample / (name + ".recipe.json");
        const nlohmann::json r = nlohmann::json::parse(readFile(recipe));
        ASSERT_EQ(r.at("source").at("hash"), source.at("contentHash"))
            << recipe << " pins another source than " << dataDir;
        const Timed commit = timedCli("commit " + a + " --recipe " + quoted(recipe) + " --name " +
                                          name + " -m 'walkthrough' --json --quiet",
                                      dir.path());
        ASSERT_EQ(commit.result.status, 0) << commit.result.err;
        stats[name] = nlohmann::json::parse(commit.result.out).at("statistics");
        commitSeconds[name] = commit.seconds;
    }
    const double boneMm3 = stats["skull"].at("volumeMm3"), bodyMm3 = stats["skin"].at("volumeMm3");
    const int64_t boneVoxels = stats["skull"].at("voxels"), bodyVoxels = stats["skin"].at("voxels");
    EXPECT_GE(boneMm3, kBoneMinMm3);
    EXPECT_LE(boneMm3, kBoneMaxMm3);
    EXPECT_GE(bodyMm3, kBodyMinMm3);
    EXPECT_LE(bodyMm3, kBodyMaxMm3);

    // The bone inside the body: its bounds inside the body's, and (almost) no bone voxel left
    // when the body is subtracted (the skull recipe with one logical step, as a dry run).
    for (int k = 0; k < 3; ++k) {
        EXPECT_GE(stats["skull"]["bounds"]["minVoxel"][k], stats["skin"]["bounds"]["minVoxel"][k]);
        EXPECT_LE(stats["skull"]["bounds"]["maxVoxel"][k], stats["skin"]["bounds"]["maxVoxel"][k]);
    }
    nlohmann::json outside = nlohmann::json::parse(readFile(kExample / "skull.recipe.json"));
    outside["object"] = "bone outside the body";
    outside["steps"].push_back({{"op", "logical"},
                                {"operation", "subtract"},
                                {"entry", {{"name", "skin"}, {"version", 1}}}});
    writeFile(dir / "outside.recipe.json", outside.dump());
    const nlohmann::json dry = parseJson(
        runCli("segment " + a + " --recipe " + quoted(dir / "outside.recipe.json") + " --json",
               dir.path()),
        "segment");
    const int64_t boneOutside = dry.at("statistics").at("voxels");
    EXPECT_LE(double(boneOutside), kBoneOutsideBodyMaxFraction * double(boneVoxels));

    const Timed replay = timedCli("replay " + a + " --json --quiet", dir.path());
    ASSERT_EQ(replay.result.status, 0) << replay.result.err;
    const nlohmann::json rep = nlohmann::json::parse(replay.result.out);
    EXPECT_EQ(rep.at("matched"), 2);
    EXPECT_EQ(rep.at("mismatched"), 0);

    const fs::path image = dir / "head_cut.png";
    const Timed render =
        timedCli("render " + a + " --scene " + quoted(kExample / "head_cut.scene.json") +
                     " --out " + quoted(image) + " --aov id --json --quiet",
                 dir.path());
    ASSERT_EQ(render.result.status, 0) << render.result.err;
    const nlohmann::json frame = nlohmann::json::parse(render.result.out);
    std::map<std::string, int> ids;
    for (const auto& e : frame.at("entries")) ids[e.at("name")] = e.at("id");
    ASSERT_EQ(ids.size(), 2u);
    ASSERT_TRUE(fs::exists(image));
    ImageFileReader reader(dir / "head_cut.id.png");
    const int w = reader.spec().width, h = reader.spec().height;
    std::vector<uint16_t> idPixels(size_t(w) * size_t(h));
    reader.read(1, 16, idPixels.data());
    std::map<int, int64_t> pixelsPerId;
    for (uint16_t id : idPixels) ++pixelsPerId[id];
    // Both entries visible, each the first hit on at least 1% of the frame (measured: skin
    // 29.7%, bone 3.1%: the skull's cut faces; elsewhere it lies behind the semi-transparent
    // skin, which the id AOV reports).
    for (const auto& [name, id] : ids)
        EXPECT_GE(double(pixelsPerId[id]), 0.01 * w * h) << name << " (id " << id << ")";
    EXPECT_EQ(int64_t(pixelsPerId.size()), 3);  // background, skull, skin: nothing else

    std::printf(
        "bone %lld voxels, %.0f cm^3; body %lld voxels, %.2f L; bone outside body %lld; "
        "frame %dx%d: bone %.1f%%, skin %.1f%%\n",
        (long long)boneVoxels, boneMm3 / 1e3, (long long)bodyVoxels, bodyMm3 / 1e6,
        (long long)boneOutside, w, h, 100.0 * pixelsPerId[ids["skull"]] / (w * h),
        100.0 * pixelsPerId[ids["skin"]] / (w * h));
    reportFigures("vhf_ct_head", {{"ingest_seconds", ingest.seconds},
                                  {"commit_skull_seconds", commitSeconds["skull"]},
                                  {"commit_skin_seconds", commitSeconds["skin"]},
                                  {"replay_seconds", replay.seconds},
                                  {"render_seconds", render.seconds},
                                  {"skull_voxels", boneVoxels},
                                  {"skin_voxels", bodyVoxels},
                                  {"skull_volume_mm3", boneMm3},
                                  {"skin_volume_mm3", bodyMm3},
                                  {"skull_voxels_outside_skin", boneOutside}});
}

}  // namespace
}  // namespace cryoatlas::test
