// The command line as a user meets it: exit statuses, one-line errors, --json on stdout alone,
// and bad input that leaves the atlas exactly as it was.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "atlas/core/hash.h"
#include "ingest/slice_stack.h"
#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;
using test::runCli;
using test::snapshot;

/// The catalog content as `info --json` reports it.
std::string infoJson(const fs::path& atlas, const fs::path& scratch) {
    return runCli("info '" + atlas.string() + "' --json", scratch).out;
}

void expectOneErrorLine(const test::RunResult& r) {
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("cryoatlas: error: ", 0), 0u) << r.err;
}

/// Each command is refused with one error line, and none of them changes the atlas.
void expectRefusedLeavingTheAtlas(const fs::path& atlas, const std::vector<std::string>& commands,
                                  const fs::path& scratch) {
    const auto before = snapshot(atlas);
    for (const std::string& bad : commands) {
        SCOPED_TRACE(bad);
        auto r = runCli(bad, scratch);
        EXPECT_NE(r.status, 0);
        expectOneErrorLine(r);
    }
    EXPECT_EQ(snapshot(atlas), before);
}

class CliTest : public ::testing::Test {
protected:
    void SetUp() override {
        atlas = dir / "atlas";
        ASSERT_EQ(runCli("init '" + atlas.string() + "'", dir.path()).status, 0);
        Volume<Rgb8> rgb({24, 16, 10});
        for (int64_t i = 0; i < rgb.size(); ++i)
            rgb.data()[i] = Rgb8{uint8_t(i), uint8_t(2 * i), uint8_t(3 * i)};
        ingest::writeSliceStack(AnyVolume(rgb), dir / "rgb");
        Volume<uint16_t> ct({20, 20, 8});
        for (int64_t i = 0; i < ct.size(); ++i) ct.data()[i] = uint16_t(1000 + i);
        ingest::writeSliceStack(AnyVolume(ct), dir / "ct");
    }
    std::string a() const { return "'" + atlas.string() + "' "; }

    test::TempDir dir;
    fs::path atlas;
};

TEST_F(CliTest, CatalogCommandsRunWithoutOpenVdbAndTheOthersInTheFullProgram) {
    // What the dynamic loader loads (LD_DEBUG=libs, on stderr): the catalog commands load no
    // OpenVDB, which would cost 60 ms of start-up; a grid command runs cryoatlas-full, which does.
    const auto loads = [&](const std::string& args) {
        const fs::path err = dir / ".ld-stderr";
        const std::string cmd = std::string("LD_DEBUG=libs '") + CRYOATLAS_BINARY + "' " + args +
                                " >/dev/null 2>'" + err.string() + "' </dev/null";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << args;
        return test::readFile(err);
    };
    for (const std::string& args : {std::string("--version"), "ls " + a(), "log " + a() + "--json", "info " + a()}) {
        const std::string libs = loads(args);
        EXPECT_NE(libs.find("libsqlite3"), std::string::npos) << args << ": " << libs.substr(0, 400);
        EXPECT_EQ(libs.find("libopenvdb"), std::string::npos) << args;
    }
    EXPECT_NE(loads("render --help").find("libopenvdb"), std::string::npos);

    // Without cryoatlas-full beside it, a grid command fails with one line; the catalog ones run.
    const fs::path alone = dir / "alone";
    fs::create_directories(alone);
    fs::copy_file(CRYOATLAS_BINARY, alone / "cryoatlas");
    const auto run = [&](const std::string& args) {
        const std::string cmd = "'" + (alone / "cryoatlas").string() + "' " + args + " >'" +
                                (dir / ".alone-out").string() + "' 2>'" + (dir / ".alone-err").string() +
                                "' </dev/null";
        const int raw = std::system(cmd.c_str());
        return test::RunResult{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, test::readFile(dir / ".alone-out"),
                               test::readFile(dir / ".alone-err")};
    };
    const auto grid = run("render --help");
    EXPECT_EQ(grid.status, 1);
    test::expectOneErrorLine(grid, "cryoatlas-full");
    const auto ls = run("ls " + a() + "--json");
    EXPECT_EQ(ls.status, 0) << ls.err;
    EXPECT_EQ(ls.out, runCli("ls " + a() + "--json", dir.path()).out);
}

TEST_F(CliTest, HelpOnEveryCommand) {
    for (const char* c : {"", "init", "ingest", "register", "info", "slice", "phantom", "demo"}) {
        const auto r = runCli(std::string(c) + " --help", dir.path());
        EXPECT_EQ(r.status, 0) << c;
        EXPECT_NE(r.out.find("Usage"), std::string::npos) << c;
    }
    EXPECT_EQ(runCli("", dir.path()).status, 2);
    EXPECT_EQ(runCli("frobnicate", dir.path()).status, 2);
}

TEST_F(CliTest, IngestInfoAndSlice) {
    auto r = runCli("ingest " + a() + "'" + (dir / "rgb").string() +
                        "' --name rgb --modality rgb --spacing 0.33,0.33,1 --json",
                    dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);  // stdout holds one JSON document only
    EXPECT_EQ(doc["dims"], nlohmann::json({24, 16, 10}));
    EXPECT_EQ(doc["voxelType"], "rgb8");
    EXPECT_DOUBLE_EQ(doc["geometry"]["spacing"][0].get<double>(), 0.33);

    r = runCli("ingest " + a() + "'" + (dir / "ct").string() + "' --name ct --modality ct --quiet",
               dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto info = nlohmann::json::parse(infoJson(atlas, dir.path()));
    ASSERT_EQ(info["sources"].size(), 2u);
    EXPECT_EQ(info["sources"][1]["voxelType"], "uint16");

    r = runCli("slice " + a() + "--source rgb --z 3 --out '" + (dir / "s.png").string() + "'",
               dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto back = ingest::readSliceStack({dir / "s.png"});
    EXPECT_EQ(std::get<Volume<Rgb8>>(back)(5, 2, 0), (Rgb8{uint8_t(5 + 2 * 24 + 3 * 384),
                                                           uint8_t(2 * (5 + 2 * 24 + 3 * 384)),
                                                           uint8_t(3 * (5 + 2 * 24 + 3 * 384))}));
    r = runCli("slice " + a() + "--source rgb --z 10 --out '" + (dir / "t.png").string() + "'",
               dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_FALSE(fs::exists(dir / "t.png"));
}

TEST_F(CliTest, BadInputLeavesTheAtlasUnchanged) {
    ASSERT_EQ(runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name rgb --modality rgb",
                     dir.path()).status, 0);
    const auto before = snapshot(atlas);
    const std::string infoBefore = infoJson(atlas, dir.path());

    // A slice that does not match the first.
    ingest::writeSliceImage(AnyVolume(Volume<Rgb8>({24, 15, 1})), 0, dir / "rgb" / "0010.png");
    auto r = runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name rgb2 --modality rgb",
                    dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);
    EXPECT_NE(r.err.find("0010.png"), std::string::npos) << r.err;
    // A truncated slice.
    test::writeFile(dir / "rgb" / "0010.png", test::readFile(dir / "rgb" / "0009.png").substr(0, 60));
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name rgb2 --modality rgb",
               dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);
    // A duplicate name, a wrong modality, a bad number.
    fs::remove(dir / "rgb" / "0010.png");
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name rgb --modality rgb", dir.path());
    EXPECT_EQ(r.status, 4);  // a conflict with what the atlas holds
    expectOneErrorLine(r);
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name x --modality ct", dir.path());
    EXPECT_EQ(r.status, 2);
    expectOneErrorLine(r);
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() +
                   "' --name x --modality rgb --spacing 1,nan,1", dir.path());
    EXPECT_EQ(r.status, 2);
    expectOneErrorLine(r);
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() +
                   "' --name x --modality rgb --spacing 1,0,1", dir.path());
    EXPECT_EQ(r.status, 2);
    // A corrupt volume file.
    test::writeFile(dir / "bad.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\n"
                                      "encoding: raw\n\nshort");
    r = runCli("ingest " + a() + "'" + (dir / "bad.nrrd").string() + "' --name x --modality ct",
               dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);
    // Not an atlas.
    r = runCli("ingest '" + (dir / "nowhere").string() + "' '" + (dir / "rgb").string() +
                   "' --name x --modality rgb", dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);

    EXPECT_EQ(infoJson(atlas, dir.path()), infoBefore);
    auto after = snapshot(atlas);
    // SQLite may checkpoint the WAL into the main file; compare the blobs, and the catalog via info.
    std::erase_if(after, [](const auto& kv) { return kv.first.rfind("atlas.db", 0) == 0; });
    auto beforeBlobs = before;
    std::erase_if(beforeBlobs, [](const auto& kv) { return kv.first.rfind("atlas.db", 0) == 0; });
    EXPECT_EQ(after, beforeBlobs);
}

TEST_F(CliTest, IngestsVolumeFilesRawSlicesAndDownsamples) {
    // A NRRD file carries its own spacing and origin.
    test::writeFile(dir / "v.nrrd", "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 4 3 2\n"
                                    "space dimension: 3\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,2)\n"
                                    "space origin: (10,20,30)\nendian: little\nencoding: raw\n\n" +
                                    std::string(4 * 3 * 2 * 2, '\x01'));
    auto r = runCli("ingest " + a() + "'" + (dir / "v.nrrd").string() + "' --name vol --modality mri --json",
                    dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    auto doc = nlohmann::json::parse(r.out);
    EXPECT_DOUBLE_EQ(doc["geometry"]["spacing"][2].get<double>(), 2.0);
    EXPECT_DOUBLE_EQ(doc["geometry"]["origin"][1].get<double>(), 20.0);
    EXPECT_EQ(doc["voxelType"], "uint16");

    // Visible Human style planar .raw slices (here 6 x 4 pixels), one of them all zero.
    for (int z = 0; z < 3; ++z) {
        std::string bytes(6 * 4 * 3, char(z == 1 ? 0 : 40 + z));
        test::writeFile(dir / ("a_vm" + std::to_string(1000 + z) + ".raw"), bytes);
    }
    r = runCli("ingest " + a() + "'" + (dir / "a_vm*.raw").string() +
                   "' --raw-size 6x4 --name raw --modality rgb --spacing 0.33,0.33,1 --json",
               dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("missing"), std::string::npos) << r.err;  // the all-zero slice is reported
    doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["dims"], nlohmann::json({6, 4, 3}));
    EXPECT_EQ(doc["provenance"]["missingSlices"], nlohmann::json({1}));

    // Down-sampling 3 x 3 in-plane keeps world positions: spacing x3, origin at the block centre.
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() +
                   "' --name small --modality rgb --spacing 0.33,0.33,1 --downsample 3 --json",
               dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["dims"], nlohmann::json({8, 5, 10}));
    EXPECT_NEAR(doc["geometry"]["spacing"][0].get<double>(), 0.99, 1e-12);
    EXPECT_NEAR(doc["geometry"]["origin"][0].get<double>(), 0.33, 1e-12);
    r = runCli("ingest " + a() + "'" + (dir / "rgb").string() +
                   "' --name tiny --modality rgb --downsample 0", dir.path());
    EXPECT_EQ(r.status, 2);
}

TEST_F(CliTest, RegisterPrintsResidualsAndRefusesDegenerateLandmarks) {
    ASSERT_EQ(runCli("ingest " + a() + "'" + (dir / "rgb").string() + "' --name rgb --modality rgb "
                     "--spacing 0.5,0.5,1", dir.path()).status, 0);
    ASSERT_EQ(runCli("ingest " + a() + "'" + (dir / "ct").string() + "' --name ct --modality ct "
                     "--spacing 1,1,2", dir.path()).status, 0);
    // CT voxel (i, j, k) at (i, j, 2k) mm maps to RGB mm (1.1 i + 2, 1.1 j - 1, 2k + 3), i.e.
    // RGB voxel ((1.1 i + 2) / 0.5, (1.1 j - 1) / 0.5, 2k + 3).
    nlohmann::json pairs = nlohmann::json::array();
    for (auto [i, j, k] : std::vector<std::array<double, 3>>{{1, 2, 1}, {10, 3, 2}, {4, 15, 5}, {12, 12, 7}}) {
        pairs.push_back({{"name", "p"},
                         {"moving", {i, j, k}},
                         {"fixed", {(1.1 * i + 2) / 0.5, (1.1 * j - 1) / 0.5, 2 * k + 3}}});
    }
    test::writeFile(dir / "lm.json", nlohmann::json({{"units", "voxel"}, {"pairs", pairs}}).dump());
    auto r = runCli("register " + a() + "--source ct --to rgb --model translation-scale --landmarks '" +
                        (dir / "lm.json").string() + "' --json", dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_LT(doc["rmsMm"].get<double>(), 1e-9);
    EXPECT_NEAR(doc["fixedFromMoving"][0][0].get<double>(), 1.1, 1e-12);
    EXPECT_NEAR(doc["fixedFromMoving"][2][3].get<double>(), 3.0, 1e-12);
    EXPECT_EQ(doc["landmarks"].size(), 4u);
    r = runCli("register " + a() + "--source ct --to rgb --model translation-scale --landmarks '" +
                   (dir / "lm.json").string() + "'", dir.path());
    EXPECT_NE(r.out.find("RMS"), std::string::npos);

    const std::string infoBefore = infoJson(atlas, dir.path());
    test::writeFile(dir / "one.json", R"({"pairs": [{"moving": [1,1,1], "fixed": [2,2,2]}]})");
    r = runCli("register " + a() + "--source ct --to rgb --model similarity --landmarks '" +
                   (dir / "one.json").string() + "'", dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);
    r = runCli("register " + a() + "--source ct --to rgb --model rigid --landmarks '" +
                   (dir / "lm.json").string() + "'", dir.path());
    EXPECT_EQ(r.status, 2);
    r = runCli("register " + a() + "--source ct --to nope --landmarks '" + (dir / "lm.json").string() + "'",
               dir.path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r);
    EXPECT_EQ(infoJson(atlas, dir.path()), infoBefore);
}

TEST_F(CliTest, PhantomIsDeterministicAndRefusesToOverwrite) {
    auto r1 = runCli("phantom '" + (dir / "p1").string() + "' --seed 3 --size 48,40,32 --json", dir.path());
    ASSERT_EQ(r1.status, 0) << r1.err;
    auto r2 = runCli("phantom '" + (dir / "p2").string() + "' --seed 3 --size 48,40,32 --threads 1 --json",
                     dir.path());
    ASSERT_EQ(r2.status, 0) << r2.err;
    const auto a1 = nlohmann::json::parse(r1.out), a2 = nlohmann::json::parse(r2.out);
    EXPECT_EQ(a1["rgb"]["hash"], a2["rgb"]["hash"]);
    EXPECT_EQ(a1["ct"]["hash"], a2["ct"]["hash"]);
    EXPECT_EQ(a1["labels"]["hash"], a2["labels"]["hash"]);
    EXPECT_TRUE(fs::exists(dir / "p1" / "phantom.json"));
    EXPECT_TRUE(fs::exists(dir / "p1" / "labels.nrrd"));
    EXPECT_TRUE(fs::exists(dir / "p1" / "ct_landmarks.json"));
    auto r3 = runCli("phantom '" + (dir / "p1").string() + "' --seed 3 --size 48,40,32", dir.path());
    EXPECT_EQ(r3.status, 2);
    expectOneErrorLine(r3);
    auto r4 = runCli("phantom '" + (dir / "p4").string() + "' --size 48,40", dir.path());
    EXPECT_EQ(r4.status, 2);
    EXPECT_FALSE(fs::exists(dir / "p4"));
}

TEST_F(CliTest, PhantomIntoAnAtlasIsTheSlicesPhantomAsASource) {
    auto slices = runCli("phantom '" + (dir / "p").string() + "' --seed 3 --size 48,40,32 --json",
                         dir.path());
    ASSERT_EQ(slices.status, 0) << slices.err;
    const auto truth = dir / "truth.vdb";
    auto into = runCli("phantom --into " + a() + "--name body --seed 3 --size 48,40,32 --truth '" +
                           truth.string() + "' --threads 1 --json",
                       dir.path());
    ASSERT_EQ(into.status, 0) << into.err;
    const auto s = nlohmann::json::parse(slices.out), i = nlohmann::json::parse(into.out);
    EXPECT_EQ(i["source"]["contentHash"], s["rgb"]["hash"]);
    EXPECT_EQ(i["labelHash"], s["labels"]["hash"]);
    EXPECT_TRUE(fs::exists(truth));
    // The same voxels as ingesting the phantom's slices.
    auto ingest = runCli("ingest " + a() + "'" + (dir / "p" / "rgb").string() +
                             "' --name fromslices --modality rgb --json",
                         dir.path());
    ASSERT_EQ(ingest.status, 0) << ingest.err;
    EXPECT_EQ(nlohmann::json::parse(ingest.out)["contentHash"], s["rgb"]["hash"]);

    expectRefusedLeavingTheAtlas(
        atlas,
        {"phantom --into " + a() + "--name body --size 48,40,32",           // the name is taken
         "phantom --into " + a() + "--name b2 --size 48,40,32 --truth '" +  // the truth exists
             truth.string() + "'",
         "phantom --name b3 --size 48,40,32",                               // --name needs --into
         "phantom --size 48,40,32"},                                        // OUT or --into
        dir.path());
}

TEST_F(CliTest, CommitAndReplayBySlabsGiveTheWholeRunsVersion) {
    // The example recipes pin the default phantom, which phantom --into writes as source rgb.
    ASSERT_EQ(runCli("phantom --into " + a() + "--quiet", dir.path()).status, 0);
    const fs::path examples = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom";
    auto recipe = [&](const std::string& name) {
        return "--recipe '" + (examples / (name + ".recipe.json")).string() + "' ";
    };
    auto show = [&](const std::string& ref) {
        auto r = runCli("show " + a() + ref + " --json", dir.path());
        EXPECT_EQ(r.status, 0) << r.err;
        return nlohmann::json::parse(r.out);
    };
    ASSERT_EQ(runCli("commit " + a() + recipe("fat") + "--name fat --quiet", dir.path()).status, 0);
    for (const std::string name : {"liver", "skin"}) {
        SCOPED_TRACE(name);
        auto whole = runCli("commit " + a() + recipe(name) + "--name " + name + " --quiet", dir.path());
        ASSERT_EQ(whole.status, 0) << whole.err;
        auto slabs = runCli("commit " + a() + recipe(name) + "--name " + name + "_by_slabs --slabs 5 --json",
                            dir.path());
        ASSERT_EQ(slabs.status, 0) << slabs.err;
        const nlohmann::json w = show(name), s = show(name + "_by_slabs");
        EXPECT_EQ(s["maskHash"], w["maskHash"]);
        EXPECT_EQ(s["blob"], w["blob"]) << "the grid built by slabs is the canonical one";
        EXPECT_EQ(s["statistics"], w["statistics"]);
        EXPECT_GT(s["statistics"]["voxels"].get<int64_t>(), 1000);
        EXPECT_EQ(s["recipe"], w["recipe"]) << "the same fits are recorded";
    }
    // The dry run by slabs: the same report and the same preview image.
    auto bytes = [](const fs::path& p) {
        std::ifstream f(p, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(f), {});
    };
    auto dryWhole = runCli("segment " + a() + recipe("liver") + "--preview-z 40 --out '" +
                               (dir / "whole.png").string() + "' --json", dir.path());
    auto drySlabs = runCli("segment " + a() + recipe("liver") + "--slabs 6 --preview-z 40 --out '" +
                               (dir / "slabs.png").string() + "' --json", dir.path());
    ASSERT_EQ(dryWhole.status, 0) << dryWhole.err;
    ASSERT_EQ(drySlabs.status, 0) << drySlabs.err;
    EXPECT_EQ(nlohmann::json::parse(drySlabs.out)["hash"], nlohmann::json::parse(dryWhole.out)["hash"]);
    EXPECT_EQ(bytes(dir / "slabs.png"), bytes(dir / "whole.png"));

    // An imported label volume runs by slabs too: the liver exported, imported, replayed.
    const fs::path labels = dir / "liver.nrrd";
    ASSERT_EQ(runCli("export " + a() + "liver --format nrrd --out '" + labels.string() + "' --quiet",
                     dir.path()).status, 0);
    auto imported = runCli("import " + a() + "'" + labels.string() + "' --source rgb --name liver_imported --quiet",
                           dir.path());
    ASSERT_EQ(imported.status, 0) << imported.err;
    EXPECT_EQ(show("liver_imported")["maskHash"], show("liver")["maskHash"]);
    auto replay = runCli("replay " + a() + "liver skin_by_slabs liver_imported --slabs 3 --json", dir.path());
    ASSERT_EQ(replay.status, 0) << replay.err;
    const nlohmann::json r = nlohmann::json::parse(replay.out);
    EXPECT_EQ(r["mismatched"], 0);
    EXPECT_GE(r["matched"].get<int>(), 4);  // liver, skin_by_slabs, the fat it uses, the import

    expectRefusedLeavingTheAtlas(
        atlas,
        {"commit " + a() + recipe("liver") + "--name l2 --slabs 0",
         "commit " + a() + recipe("liver") + "--name l2 --slabs x",
         "replay " + a() + "liver --slabs -2"},
        dir.path());
}

TEST_F(CliTest, ADownsampledSourceRecordsItsFullResolutionSourceWhoseSlicesARecipeOutlines) {
    auto ph = runCli("phantom '" + (dir / "p").string() + "' --size 96,96,48 --quiet", dir.path());
    ASSERT_EQ(ph.status, 0) << ph.err;
    const std::string slices = "'" + (dir / "p" / "rgb").string() + "' ";
    auto full = runCli("ingest " + a() + slices + "--name full --modality rgb --spacing 0.5,0.5,1 "
                       "--json", dir.path());
    ASSERT_EQ(full.status, 0) << full.err;
    auto derived = runCli("ingest " + a() + "--from-source full --name rgb --downsample 3,3,1 --json",
                          dir.path());
    ASSERT_EQ(derived.status, 0) << derived.err;
    auto direct = runCli("ingest " + a() + slices + "--name direct --modality rgb --spacing "
                         "0.5,0.5,1 --downsample 3,3,1 --json", dir.path());
    ASSERT_EQ(direct.status, 0) << direct.err;
    const auto f = nlohmann::json::parse(full.out), d = nlohmann::json::parse(derived.out),
               x = nlohmann::json::parse(direct.out);
    // The same voxels and grid as down-sampling the slices on the way in, and the link back.
    EXPECT_EQ(d["contentHash"], x["contentHash"]);
    EXPECT_EQ(d["geometry"], x["geometry"]);
    EXPECT_EQ(d["dims"], nlohmann::json::array({32, 32, 48}));
    EXPECT_EQ(d["modality"], "rgb");
    EXPECT_EQ(d["provenance"]["kind"], "downsampled-source");
    EXPECT_EQ(d["provenance"]["fullResolution"]["source"], "full");
    EXPECT_EQ(d["provenance"]["fullResolution"]["contentHash"], f["contentHash"]);

    // The liver outlined on the full-resolution slices, classified on the down-sampled volume.
    const nlohmann::json recipe = {
        {"format", "cryoatlas-recipe-2"},
        {"object", "liver"},
        {"source", {{"name", "rgb"}, {"hash", d["contentHash"]}}},
        {"sources", {{{"name", "full"}, {"hash", f["contentHash"]}}}},
        {"steps",
         {{{"op", "classify"},
           {"mode", "replace"},
           {"ellipsoids",
            {{"method", "auto"},
             {"classes",
              {{{"label", "liver"},
                {"f", 3.0},
                {"outlines",
                 {{{"axis", "z"},
                   {"slice", 15},
                   {"source", "full"},
                   {"polygon", {{28, 39}, {32, 39}, {32, 43}, {28, 43}}}}}}}}}}}}}}};
    test::writeFile(dir / "liver.json", recipe.dump());
    auto seg = runCli("segment " + a() + "--recipe '" + (dir / "liver.json").string() + "' --json",
                      dir.path());
    ASSERT_EQ(seg.status, 0) << seg.err;
    EXPECT_GT(nlohmann::json::parse(seg.out)["statistics"]["voxels"].get<int64_t>(), 100);

    expectRefusedLeavingTheAtlas(
        atlas,
        {"ingest " + a() + slices + "--from-source full --name b1 --downsample 2",  // both
         "ingest " + a() + "--from-source full --name b2",                          // no block
         "ingest " + a() + "--from-source full --name b3 --downsample 2 --spacing 1,1,1",
         "ingest " + a() + "--from-source full --name b4 --downsample 2 --modality ct",
         "ingest " + a() + "--from-source nosuch --name b5 --downsample 2",
         "ingest " + a() + "--name b6 --modality rgb"},                            // no inputs
        dir.path());
}

TEST_F(CliTest, DemoBuildsTheAtlasAndImages) {
    const fs::path out = dir / "demo";
    auto r = runCli("demo '" + out.string() + "' --size 64,64,48 --json", dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["sources"].size(), 2u);
    EXPECT_LT(doc["registration"]["rmsMm"].get<double>(), 1e-6);
    for (const auto& img : doc["images"]) EXPECT_TRUE(fs::exists(img.get<std::string>())) << img;
    EXPECT_EQ(runCli("demo '" + out.string() + "' --size 64,64,48", dir.path()).status, 2);
    EXPECT_EQ(runCli("demo '" + out.string() + "' --size 64,64,48 --force --quiet", dir.path()).status, 0);
}

}  // namespace
}  // namespace cryoatlas
