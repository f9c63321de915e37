// `cryoatlas export` and `cryoatlas import` on the demo's atlas: every label format round-trips
// (export, import on the source's grid, the imported version's mask hash equal to the exported
// entry's), meshes come out closed with their volume close to the mask's, the imported recipe
// pins its file (a changed file is refused by commit and by replay), and bad input gives one
// error line, exit 1, and changes nothing. Measures the export figures of the demo's atlas
// (times, sizes, triangles, volume errors) and writes them to $CRYOATLAS_FIGURES_DIR/interop.json.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "support/demo_atlas.h"
#include "support/figures.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

class InteropCli : public DemoAtlasSuite {
protected:
    static std::string q(const fs::path& p) { return "'" + p.string() + "'"; }
    // A copy of the demo's atlas for a test that adds versions, so the others see the demo's.
    static std::string copyOf(const std::string& name) {
        const fs::path to = dir->path() / ("atlas-" + name);
        fs::copy(atlasDir(), to, fs::copy_options::recursive);
        return q(to);
    }
    static std::string maskHash(const std::string& a, const std::string& ref) {
        return json("show " + a + " " + ref)["maskHash"].get<std::string>();
    }
    static size_t eventCount(const std::string& a) { return json("log " + a).size(); }
    // The command fails with exit 1, one line "cryoatlas: error: ..." that contains `needle`, and
    // the atlas's event log is unchanged.
    static void expectBadInput(const std::string& a, const std::string& args,
                               const std::string& needle) {
        const size_t before = eventCount(a);
        const RunResult r = cli(args);
        EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
        EXPECT_EQ(r.err.rfind("cryoatlas: error: ", 0), 0u) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
        EXPECT_EQ(eventCount(a), before) << args;
    }
    static inline nlohmann::json figures = nlohmann::json::object();
    static void TearDownTestSuite() {
        reportFigures("interop", figures);
        DemoAtlasSuite::TearDownTestSuite();
    }
};

TEST_F(InteropCli, LabelFormatsRoundTripBitForBit) {
    // kidney_left_medulla lies inside kidney_left: seg.nrrd needs a second layer.
    const std::string a = copyOf("round-trip");
    const std::vector<std::string> entries = {"liver", "kidney_left", "kidney_left_medulla",
                                              "aorta"};
    std::string names;
    for (const auto& e : entries) names += " " + e;
    for (const std::string format : {"seg.nrrd", "nrrd", "nii"}) {
        const bool seg = format == "seg.nrrd";
        const std::vector<std::string> chosen =
            seg ? entries : std::vector<std::string>{"liver", "kidney_left", "aorta"};
        std::string args;
        for (const auto& e : chosen) args += " " + e;
        const fs::path out = dir->path() / ("rt." + format);
        const nlohmann::json doc =
            json("export " + a + args + " --format " + format + " --out " + q(out));
        ASSERT_EQ(doc["files"].size(), 1u);
        EXPECT_EQ(doc["files"][0]["layers"].get<int>(), seg ? 2 : 1);
        // Import as new entries (seg.nrrd under its segment names would add versions instead).
        std::string as;
        for (const auto& e : chosen) as += " --name " + e + "_" + (seg ? "seg" : format);
        const nlohmann::json imp =
            json("import " + a + " " + q(out) + " --source rgb" + as + " -m 'round trip'");
        ASSERT_EQ(imp["entries"].size(), chosen.size());
        for (size_t i = 0; i < chosen.size(); ++i)
            EXPECT_EQ(maskHash(a, chosen[i] + "_" + (seg ? "seg" : format)), maskHash(a, chosen[i]))
                << format << " " << chosen[i];
    }
    // The CT entry's label volume is on the registered CT grid (world = registration * scanner).
    const fs::path ct = dir->path() / "rt-ct.nii";
    json("export " + a + " vertebra_ct --format nii --out " + q(ct));
    json("import " + a + " " + q(ct) + " --source ct --name vertebra_ct_nii");
    EXPECT_EQ(maskHash(a, "vertebra_ct_nii"), maskHash(a, "vertebra_ct"));
    // A seg.nrrd imported without names takes its segment names: new versions, same masks.
    const nlohmann::json again = json("import " + a + " " + q(dir->path() / "rt.seg.nrrd") +
                                      " --source rgb -m 'same masks again'");
    ASSERT_EQ(again["entries"].size(), entries.size());
    for (const auto& e : entries) {
        EXPECT_EQ(maskHash(a, e + "@2"), maskHash(a, e + "@1")) << e;
    }
    // The recipe records the file and its hash; replay re-reads it and reproduces the masks.
    const nlohmann::json recipe = json("show " + a + " liver_nii")["recipe"];
    const nlohmann::json& imported = recipe["steps"][0]["imported"];
    EXPECT_EQ(imported["label"], 1);
    EXPECT_EQ(imported["hash"].get<std::string>().size(), 64u);
    const RunResult r = cli("replay " + a + " liver_nii kidney_left_medulla_seg liver@2");
    EXPECT_EQ(r.status, 0) << r.err << r.out;
}

TEST_F(InteropCli, AChangedFileIsRefusedOnCommitAndReplay) {
    const std::string a = copyOf("pinned");
    const fs::path file = dir->path() / "stomach.nii";
    json("export " + a + " stomach --format nii --out " + q(file));
    json("import " + a + " " + q(file) + " --source rgb --name stomach_pinned");
    const nlohmann::json recipe = json("show " + a + " stomach_pinned")["recipe"];
    // Another export over the same path: other bytes.
    json("export " + a + " heart --format nii --out " + q(file));
    {
        const fs::path r = dir->path() / "pinned.recipe.json";
        std::ofstream(r) << recipe.dump();
        expectBadInput(a, "commit " + a + " --recipe " + q(r) + " --name stomach_pinned",
                       "changed since it was imported");
    }
    const size_t before = eventCount(a);
    const RunResult r = cli("replay " + a + " stomach_pinned");
    EXPECT_EQ(r.status, 3) << r.err;  // a failed verification, by the exit-status contract
    EXPECT_NE(r.err.find("changed since it was imported"), std::string::npos) << r.err;
    EXPECT_EQ(eventCount(a), before);
}

TEST_F(InteropCli, BadInputGivesOneErrorLineAndChangesNothing) {
    const fs::path out = dir->path() / "bad";
    expectBadInput(atlas(), "export " + atlas() + " liver --format ply --out " + q(out),
                   "valid: seg.nrrd");
    expectBadInput(atlas(), "export " + atlas() + " no_such_entry --format stl --out " + q(out),
                   "no_such_entry");
    expectBadInput(atlas(), "export " + atlas() + " digestive-system --format stl --out " + q(out),
                   "--under digestive-system");
    expectBadInput(atlas(), "export " + atlas() + " liver vertebra_ct --format nii --out " + q(out),
                   "different grids");
    expectBadInput(
        atlas(),
        "export " + atlas() + " kidney_left kidney_left_medulla --format nii --out " + q(out),
        "overlap");
    // The CT entry's label volume is on the CT grid, not the RGB's.
    const fs::path ct = dir->path() / "ct.nii";
    json("export " + atlas() + " vertebra_ct --format nii --out " + q(ct));
    expectBadInput(atlas(), "import " + atlas() + " " + q(ct) + " --source rgb --name v", "'rgb'");
    expectBadInput(atlas(), "import " + atlas() + " " + q(ct) + " --source nope --name v", "nope");
    expectBadInput(atlas(),
                   "import " + atlas() + " " + q(dir->path() / "missing.nii") + " --source ct",
                   "missing.nii");
    // An entry name the atlas refuses, found before anything is committed.
    expectBadInput(atlas(), "import " + atlas() + " " + q(ct) + " --source ct --name '@bad'",
                   "bad");
}

TEST_F(InteropCli, MeshesAreClosedWithTheMaskVolumeAndFiguresOfTheWholeAtlas) {
    // All 16 mask entries: every mesh format; the 15 RGB entries as one seg.nrrd.
    for (const std::string format : {"stl", "obj", "gltf"}) {
        const fs::path out = dir->path() / ("meshes-" + format);
        const auto t0 = std::chrono::steady_clock::now();
        const nlohmann::json doc =
            json("export " + atlas() + " --glob '*' --format " + format + " --out " + q(out));
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ASSERT_EQ(doc["files"].size(), 16u) << format;
        int64_t bytes = 0, triangles = 0;
        double worst = 0.0, worstOrgan = 0.0;
        for (const auto& f : doc["files"]) {
            EXPECT_TRUE(f["closed"].get<bool>()) << f["path"];
            EXPECT_TRUE(fs::exists(f["path"].get<std::string>()));
            bytes += f["bytes"].get<int64_t>();
            triangles += f["triangles"].get<int64_t>();
            const double e = std::abs(f["volumeError"].get<double>());
            worst = std::max(worst, e);
            const std::string entry = f["entry"].get<std::string>();
            if (entry.rfind("skin", 0) != 0 && entry.rfind("fat", 0) != 0)
                worstOrgan = std::max(worstOrgan, e);
            if (format == "stl") {
                EXPECT_EQ(f["bytes"].get<int64_t>(), 84 + 50 * f["triangles"].get<int64_t>());
            }
        }
        // Organs (solid, >= 1,300 voxels) within 5% of the mask's mm^3; the thin shells of skin
        // and fat lose more to the half-voxel surface and the smoothing.
        EXPECT_LT(worstOrgan, 0.05) << format;
        figures["export_" + format + "_16_entries_seconds"] = wall;
        figures["export_" + format + "_16_entries_bytes"] = bytes;
        if (format == "stl") {
            figures["mesh_16_entries_triangles"] = triangles;
            figures["mesh_worst_volume_error_organs_percent"] = 100.0 * worstOrgan;
            figures["mesh_worst_volume_error_all_percent"] = 100.0 * worst;
            for (const auto& f : doc["files"]) {
                const std::string e = f["entry"].get<std::string>();
                if (e == "liver@1" || e == "skin@1" || e == "kidney_left_medulla@1")
                    figures["mesh_" + e.substr(0, e.size() - 2) + "_volume_error_percent"] =
                        100.0 * f["volumeError"].get<double>();
                if (e == "liver@1") figures["mesh_liver_triangles"] = f["triangles"].get<int64_t>();
            }
        }
    }
    std::string all;
    const nlohmann::json listed = json("ls " + atlas());
    for (const auto& v : listed["entries"])
        if (v["kind"] == "mask" && v["source"] == "rgb") all += " " + v["entry"].get<std::string>();
    // The 15 RGB entries as one seg.nrrd; the entries of its first layer (disjoint by
    // construction) as one NIfTI and one NRRD label volume.
    std::string disjoint;
    size_t disjointCount = 0;
    {
        const fs::path out = dir->path() / "all.seg.nrrd";
        const auto t0 = std::chrono::steady_clock::now();
        const nlohmann::json doc =
            json("export " + atlas() + all + " --format seg.nrrd --out " + q(out));
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ASSERT_EQ(doc["files"].size(), 1u);
        const nlohmann::json& file = doc["files"][0];
        EXPECT_EQ(file["segments"].size(), 15u);
        for (const auto& seg : file["segments"])
            if (seg["layer"] == 0) {
                disjoint += " " + seg["name"].get<std::string>();
                ++disjointCount;
            }
        figures["export_seg_nrrd_15_entries_seconds"] = wall;
        figures["export_seg_nrrd_15_entries_bytes"] = file["bytes"];
        figures["export_seg_nrrd_15_entries_layers"] = file["layers"];
    }
    ASSERT_GE(disjointCount, 5u);
    for (const std::string format : {"nii", "nrrd"}) {
        const fs::path out = dir->path() / ("disjoint." + format);
        const auto t0 = std::chrono::steady_clock::now();
        const nlohmann::json doc =
            json("export " + atlas() + disjoint + " --format " + format + " --out " + q(out));
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ASSERT_EQ(doc["files"].size(), 1u);
        figures["export_" + format + "_" + std::to_string(disjointCount) + "_entries_seconds"] =
            wall;
        figures["export_" + format + "_" + std::to_string(disjointCount) + "_entries_bytes"] =
            doc["files"][0]["bytes"];
    }
    // A query chooses a subtree, as `ls --under` does.
    const nlohmann::json urinary = json("export " + atlas() +
                                        " --under urinary-system --format "
                                        "seg.nrrd --out " +
                                        q(dir->path() / "urinary.seg.nrrd"));
    EXPECT_EQ(urinary["entries"].get<int>(), 3);  // both kidneys and the left medulla
}

}  // namespace
}  // namespace cryoatlas::test
