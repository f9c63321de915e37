// The Visible Human Female CT head walkthrough (vhf-ct-head/texture-N.png, 234 slices of 512x512
// 8-bit CT), run through the CLI as a curator would, in a temporary atlas: ingest the stack as a
// CT source, commit the recipes of examples/vhf-ct-head/ (skull: bone; skin: the body's outer
// surface; intracranial: the cranial cavity, from the committed skull by outlines filled between
// slices, a per-slice fill of the vault, a subtraction of the skull and the largest island),
// replay all three from the raw slices, and render the cut scene with the id AOV. It checks that
// the recipes still pin this data, that the masks are the size a head and neck should have (the
// intracranial volume that of an adult woman), that the bone and the cranial cavity lie inside
// the body, that no axial slice of the cavity lost its fill (a leak through the skull base would
// empty it), that replay reproduces every entry bit for bit, and that the image shows both
// rendered entries; it reports the time of each step, and measures the two fills that the README
// rejects for the skull itself (per axial slice: the cranial cavity becomes bone; in 3-D: almost
// nothing to fill).
//
// The in-plane spacing is 0.98 mm, not the 0.49 mm the data's README assumes: at 0.49 mm the
// skull's largest breadth (141 voxels) and length (181 voxels) would be 69 and 89 mm, half of an
// adult skull's (about 135 and 178 mm for women), and a head rendered at 0.49 mm is twice as
// tall as it is wide; at 0.98 mm they are 138 and 177 mm. The slices are 1 mm apart as stated.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/core/image_file.h"
#include "ingest/volume_file.h"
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
// The intracranial volume (brain, CSF and meninges, foramen magnum to vertex) of adult women is
// about 1.1 to 1.5 L (men about 1.3 to 1.7 L); the recipe gives 1.365 L. At the 0.49 mm the
// data's README assumes it would be a quarter of that, 0.34 L, which no adult has.
constexpr double kIntracranialMinMm3 = 1.1e6, kIntracranialMaxMm3 = 1.5e6;
// A slice of the cavity whose fill leaked out through an opening of the skull base holds a few
// hundred voxels where its neighbours hold thousands; an intact one holds at least this fraction
// of the larger of its two neighbours, so a run of leaky slices fails at both its ends (the
// per-slice fill of the skull alone fails it on 13 slices; the sharpest real step is the one
// below the vertex, 515 of 1103 voxels, 0.47).
constexpr double kLeakFraction = 0.25;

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

TEST(VhfCtHead, IngestCommitReplayRenderSkullSkinAndIntracranialSpace) {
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

    // Commit the recipes, in this order (intracranial uses skull@1); each must still pin this data.
    std::map<std::string, nlohmann::json> stats;
    std::map<std::string, double> commitSeconds;
    for (const std::string name : {"skull", "skin", "intracranial"}) {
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
    // A recipe as a dry run: its voxel count.
    const auto dryVoxels = [&](const nlohmann::json& recipe, const std::string& file) -> int64_t {
        writeFile(dir / file, recipe.dump());
        const nlohmann::json dry = parseJson(
            runCli("segment " + a + " --recipe " + quoted(dir / file) + " --json", dir.path()),
            "segment " + file);
        return dry.at("statistics").at("voxels");
    };
    const int64_t boneOutside = dryVoxels(outside, "outside.recipe.json");
    EXPECT_LE(double(boneOutside), kBoneOutsideBodyMaxFraction * double(boneVoxels));

    // The intracranial space: an adult woman's volume, inside the body, and every axial slice
    // from the foramen magnum to the vertex filled (no slice whose fill leaked away).
    const double icvMm3 = stats["intracranial"].at("volumeMm3");
    const int64_t icvVoxels = stats["intracranial"].at("voxels");
    EXPECT_GE(icvMm3, kIntracranialMinMm3);
    EXPECT_LE(icvMm3, kIntracranialMaxMm3);
    nlohmann::json icvOutside =
        nlohmann::json::parse(readFile(kExample / "intracranial.recipe.json"));
    icvOutside["object"] = "intracranial space outside the body";
    icvOutside["steps"].push_back({{"op", "logical"},
                                   {"operation", "subtract"},
                                   {"entry", {{"name", "skin"}, {"version", 1}}}});
    const int64_t icvOutsideBody = dryVoxels(icvOutside, "icv_outside.recipe.json");
    EXPECT_EQ(icvOutsideBody, 0);
    const fs::path icvFile = dir / "intracranial.nrrd";
    const RunResult exported =
        runCli("export " + a + " intracranial --format nrrd --out " + quoted(icvFile) + " --quiet",
               dir.path());
    ASSERT_EQ(exported.status, 0) << exported.err;
    const AnyVolume icvLabels = ingest::readVolumeFile(icvFile);
    const auto& icv = std::get<Volume<uint8_t>>(icvLabels);
    ASSERT_EQ(icv.dims(), (Dims{512, 512, 234}));
    std::vector<int64_t> area(size_t(icv.dim(2)), 0);
    for (int64_t z = 0; z < icv.dim(2); ++z)
        for (int64_t i = 0; i < icv.strideZ(); ++i) area[size_t(z)] += icv.slice(z)[i] != 0;
    const int64_t zLow = stats["intracranial"]["bounds"]["minVoxel"][2];
    const int64_t zHigh = stats["intracranial"]["bounds"]["maxVoxel"][2];
    int64_t leakySlices = 0, peakArea = 0;
    double minNeighbourRatio = 1e9;
    for (int64_t z = zLow; z <= zHigh; ++z) {
        peakArea = std::max(peakArea, area[size_t(z)]);
        if (z == zLow || z == zHigh) continue;
        const double ratio =
            double(area[size_t(z)]) / double(std::max(area[size_t(z - 1)], area[size_t(z + 1)]));
        minNeighbourRatio = std::min(minNeighbourRatio, ratio);
        if (ratio < kLeakFraction) {
            ++leakySlices;
            ADD_FAILURE() << "intracranial slice " << z << " holds " << area[size_t(z)]
                          << " voxels, its neighbours " << area[size_t(z - 1)] << " and "
                          << area[size_t(z + 1)];
        }
    }
    // The cavity spans the foramen magnum (axial slices 84-85 here) to the vertex, about 14 cm.
    EXPECT_LE(zLow, 86);
    EXPECT_GE(zHigh, 220);

    // The fills the README rejects for the skull entry itself: per axial slice, the skull's rings
    // enclose the cranial cavity (and the sinuses, and the vertebral canal), so the "bone"
    // triples; in 3-D, the marrow at lo 85 is mostly bone already and the cortex is porous, so it
    // adds under 1%.
    nlohmann::json skullFilled = nlohmann::json::parse(readFile(kExample / "skull.recipe.json"));
    skullFilled["steps"].push_back({{"op", "fill-holes"}, {"axis", "z"}});
    const int64_t skullFillZVoxels = dryVoxels(skullFilled, "skull_fill_z.recipe.json");
    skullFilled["steps"].back().erase("axis");
    const int64_t skullFill3dVoxels = dryVoxels(skullFilled, "skull_fill_3d.recipe.json");
    EXPECT_GT(skullFillZVoxels, 2 * boneVoxels);
    EXPECT_LT(skullFill3dVoxels - boneVoxels, boneVoxels / 100);

    const Timed replay = timedCli("replay " + a + " --json --quiet", dir.path());
    ASSERT_EQ(replay.result.status, 0) << replay.result.err;
    const nlohmann::json rep = nlohmann::json::parse(replay.result.out);
    EXPECT_EQ(rep.at("matched"), 3);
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
    std::printf(
        "intracranial %lld voxels, %.3f L, axial slices %lld-%lld, largest slice %lld voxels, "
        "leaky slices %lld (smallest ratio to the larger neighbour %.2f), outside the body %lld; "
        "skull filled per axial slice %lld voxels (%.2fx), in 3-D %lld (+%lld)\n",
        (long long)icvVoxels, icvMm3 / 1e6, (long long)zLow, (long long)zHigh, (long long)peakArea,
        (long long)leakySlices, minNeighbourRatio, (long long)icvOutsideBody,
        (long long)skullFillZVoxels, double(skullFillZVoxels) / double(boneVoxels),
        (long long)skullFill3dVoxels, (long long)(skullFill3dVoxels - boneVoxels));
    reportFigures("vhf_ct_head", {{"ingest_seconds", ingest.seconds},
                                  {"commit_skull_seconds", commitSeconds["skull"]},
                                  {"commit_skin_seconds", commitSeconds["skin"]},
                                  {"commit_intracranial_seconds", commitSeconds["intracranial"]},
                                  {"replay_seconds", replay.seconds},
                                  {"render_seconds", render.seconds},
                                  {"skull_voxels", boneVoxels},
                                  {"skin_voxels", bodyVoxels},
                                  {"skull_volume_mm3", boneMm3},
                                  {"skin_volume_mm3", bodyMm3},
                                  {"skull_voxels_outside_skin", boneOutside},
                                  {"intracranial_voxels", icvVoxels},
                                  {"intracranial_volume_mm3", icvMm3},
                                  {"intracranial_axial_slices", zHigh - zLow + 1},
                                  {"intracranial_leaky_slices", leakySlices},
                                  {"intracranial_voxels_outside_skin", icvOutsideBody},
                                  {"skull_fill_holes_z_voxels", skullFillZVoxels},
                                  {"skull_fill_holes_3d_voxels", skullFill3dVoxels}});
}

}  // namespace
}  // namespace cryoatlas::test
