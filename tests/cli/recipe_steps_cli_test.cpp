// Recipe format 2 at the command line, on the demo's atlas: a step list a curator writes (threshold
// a bone, fill its holes, keep the largest island, paint a correction) committed and replayed;
// `segment --until`; versions committed in format 1 replaying bit for bit and shown in format 2;
// bad step lists refused with one line naming the step and field, leaving the atlas as it was;
// and `ingest --skip` before the inputs.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <nlohmann/json.hpp>

#include "atlas/core/hash.h"
#include "atlas/core/volume.h"
#include "ingest/slice_stack.h"
#include "support/demo_atlas.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// Bad input (status 1): one error line that mentions every one of `mentions`.
void expectInputError(const RunResult& r, const std::vector<std::string>& mentions) {
    EXPECT_EQ(r.status, 1) << r.err;
    for (const std::string& m : mentions) test::expectOneErrorLine(r, m);
}

class RecipeStepsCli : public DemoAtlasSuite {
protected:
    static fs::path example(const std::string& name) {
        return fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / (name + ".recipe.json");
    }
    static nlohmann::json readJson(const fs::path& p) { return nlohmann::json::parse(readFile(p)); }
    static fs::path write(const std::string& name, const nlohmann::json& j) {
        const fs::path p = dir->path() / name;
        writeFile(p, j.dump(2));
        return p;
    }
    /// The CT bone recipe's source, and steps after it.
    static nlohmann::json ctRecipe(const nlohmann::json& steps) {
        nlohmann::json r = readJson(example("vertebra_ct"));
        r["object"] = "vertebra_ct_steps";
        r["steps"] = steps;
        return r;
    }
};

TEST_F(RecipeStepsCli, ThresholdFillKeepPaintCommitsAndReplays) {
    // The vertebra from the CT: a threshold above the marrow (950 HU; stored as HU + 1024) gives
    // the cortical shell around it; 3-D fill-holes gives the whole bone, then the largest island,
    // then a painted correction.
    const nlohmann::json steps = nlohmann::json::parse(R"([
      {"op": "classify", "threshold": {"lo": 1974, "hi": 4095}},
      {"op": "fill-holes"},
      {"op": "components", "select": "largest", "connectivity": 6},
      {"op": "edit", "mode": "add", "brush": {"radius": 2, "points": [[10, 10, 10], [14, 10, 10]]}},
      {"op": "close", "radius": 1}])");
    const fs::path recipe = write("bone.recipe.json", ctRecipe(steps));
    const nlohmann::json dry = json("segment " + atlas() + " --recipe " + q(recipe));
    ASSERT_EQ(dry["steps"].size(), 5u);
    for (size_t i = 0; i < 5; ++i) EXPECT_EQ(dry["steps"][i]["index"], i);
    EXPECT_EQ(dry["steps"][1]["op"], "fill-holes");
    EXPECT_GT(dry["steps"][1]["voxels"].get<int64_t>(), dry["steps"][0]["voxels"].get<int64_t>());
    EXPECT_GT(dry["steps"][3]["volumeMm3"].get<double>(), 0.0);

    // --until K reports the mask after steps[K]; the text names every step with its index.
    const nlohmann::json two = json("segment " + atlas() + " --recipe " + q(recipe) + " --until 1");
    EXPECT_EQ(two["stepsRun"], 2);
    EXPECT_EQ(two["stepCount"], 5);
    EXPECT_EQ(two["statistics"]["voxels"], dry["steps"][1]["voxels"]);
    const RunResult text = cli("segment " + atlas() + " --recipe " + q(recipe) + " --until 1");
    EXPECT_EQ(text.status, 0) << text.err;
    EXPECT_NE(text.out.find("[1] fill-holes 3-D"), std::string::npos) << text.out;
    EXPECT_NE(text.out.find("stopped after steps[1] of 5"), std::string::npos) << text.out;
    expectInputError(cli("segment " + atlas() + " --recipe " + q(recipe) + " --until 5"),
                       {"cannot run until steps[5]"});

    const nlohmann::json c = json("commit " + atlas() + " --recipe " + q(recipe) +
                                  " --name vertebra_ct_steps --parent musculoskeletal-system");
    EXPECT_EQ(c["maskHash"], dry["hash"]);
    const nlohmann::json shown = json("show " + atlas() + " vertebra_ct_steps --recipe");
    EXPECT_EQ(shown["format"], "cryoatlas-recipe-2");
    EXPECT_EQ(shown["steps"].size(), 5u);
    const RunResult block = cli("show " + atlas() + " vertebra_ct_steps");
    EXPECT_NE(block.out.find("[3] edit add brush r=2 mm"), std::string::npos) << block.out;
    const RunResult replay = cli("replay " + atlas() + " vertebra_ct_steps --json");
    ASSERT_EQ(replay.status, 0) << replay.err;
    EXPECT_EQ(nlohmann::json::parse(replay.out)["matched"], 1);
}

TEST_F(RecipeStepsCli, EntriesOfAnotherSourceAreResampledAndShowSaysSo) {
    // The CT bone entry subtracted from the RGB vertebra: the CT's grid is not the RGB's.
    nlohmann::json r = readJson(example("vertebra"));
    r["object"] = "vertebra_minus_ct";
    r["steps"].push_back({{"op", "logical"},
                          {"operation", "subtract"},
                          {"entry", {{"name", "vertebra_ct"}, {"version", 1}}}});
    const fs::path recipe = write("minus_ct.recipe.json", r);
    const nlohmann::json dry = json("segment " + atlas() + " --recipe " + q(recipe));
    const auto& last = dry["steps"].back();
    EXPECT_NE(last["note"].get<std::string>().find("resampled"), std::string::npos) << last;
    EXPECT_LT(last["voxels"].get<int64_t>(), dry["steps"][dry["steps"].size() - 2]["voxels"].get<int64_t>());
    json("commit " + atlas() + " --recipe " + q(recipe) + " --name vertebra_minus_ct");
    const RunResult shown = cli("show " + atlas() + " vertebra_minus_ct");
    EXPECT_NE(shown.out.find("vertebra_ct@1 lies on source 'ct': resampled onto 'rgb'"),
              std::string::npos)
        << shown.out;
}

TEST_F(RecipeStepsCli, FormatOneVersionsReplayBitIdenticallyAndShowAsFormatTwo) {
    // Put the demo's liver version back as an atlas made before format 2 holds it: the stored
    // recipe in format 1, as tests/data/recipe-format1 keeps it.
    const fs::path f1 = fs::path(CRYOATLAS_SOURCE_DIR) / "tests" / "data" / "recipe-format1" /
                        "liver.recipe.json";
    const std::string text = readFile(f1);
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((atlasDir() / "atlas.db").string().c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db,
                                 "UPDATE versions SET recipe = ?1 WHERE entry_id = (SELECT id FROM "
                                 "entries WHERE name = 'liver') AND version = 1",
                                 -1, &st, nullptr),
              SQLITE_OK)
        << sqlite3_errmsg(db);
    sqlite3_bind_text(st, 1, nlohmann::json::parse(text).dump().c_str(), -1, SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE) << sqlite3_errmsg(db);
    EXPECT_EQ(sqlite3_changes(db), 1);
    sqlite3_finalize(st);
    sqlite3_close(db);

    const nlohmann::json replay = json("replay " + atlas() + " liver@1");
    EXPECT_EQ(replay["matched"], 1) << replay.dump();
    const nlohmann::json shown = json("show " + atlas() + " liver@1 --recipe");
    EXPECT_EQ(shown["format"], "cryoatlas-recipe-2");
    const nlohmann::json liver = readJson(example("liver"));
    EXPECT_EQ(shown["steps"].size(), liver["steps"].size());
    EXPECT_EQ(shown["steps"][1], (nlohmann::json{{"op", "region"},
                                                 {"box", liver["steps"][1]["box"]}}));
    const RunResult block = cli("show " + atlas() + " liver@1");
    EXPECT_NE(block.out.find("recipe    format 1 (shown as format 2)"), std::string::npos) << block.out;
    // The shown recipe commits again to the same mask.
    const fs::path again = write("liver_again.json", shown);
    const nlohmann::json c = json("commit " + atlas() + " --recipe " + q(again) + " --name liver_again");
    EXPECT_EQ(c["maskHash"], json("show " + atlas() + " liver@1")["maskHash"]);
}

TEST_F(RecipeStepsCli, BadStepListsAreRefusedWithOneLineAndChangeNothing) {
    const nlohmann::json base = readJson(example("liver"));
    auto withStep = [&](const nlohmann::json& step) {
        nlohmann::json r = base;
        r["steps"].push_back(step);
        return r;
    };
    nlohmann::json offSlice = base;
    offSlice["steps"][0]["ellipsoids"]["classes"][0]["outlines"][0]["polygon"] =
        nlohmann::json::parse("[[900, 900], [950, 900], [950, 950]]");
    nlohmann::json mixed = base;
    mixed["morphology"] = nlohmann::json::array();
    struct Case {
        std::string label;
        nlohmann::json recipe;
        std::vector<std::string> mentions;
    };
    const std::vector<Case> cases = {
        {"unknown op", withStep({{"op", "inflate"}, {"radius", 2}}), {"[steps][5]", "op"}},
        {"negative radius", withStep({{"op", "dilate"}, {"radius", -1}}), {"[steps][5][radius]"}},
        {"an entry that does not exist",
         withStep({{"op", "logical"}, {"operation", "subtract"}, {"entry", {{"name", "ghost"}, {"version", 1}}}}),
         {"steps[5] (logical)", "ghost"}},
        {"an outline off the slice", offSlice, {"steps[0] (classify)", "outlines[0]", "off the slice"}},
        {"format-1 fields in format 2", mixed, {"'morphology' is a format-1 field"}},
        {"a polygon edit off the volume",
         withStep({{"op", "edit"}, {"mode", "add"}, {"polygon", {{"axis", "x"}, {"slice", 999}, {"points", {{1, 1}, {5, 1}, {5, 5}}}}}}),
         {"steps[5] (edit)", "slice 999"}},
    };
    const auto before = snapshot(atlasDir());
    for (const Case& c : cases) {
        SCOPED_TRACE(c.label);
        const fs::path p = write("bad.recipe.json", c.recipe);
        const RunResult r = cli("commit " + atlas() + " --recipe " + q(p) + " --name liver -m 'must not land'");
        expectInputError(r, c.mentions);
        EXPECT_NE(r.err.find("steps"), std::string::npos) << r.err;
        EXPECT_TRUE(snapshot(atlasDir()) == before) << "a refused commit changed the atlas";
    }
}

TEST_F(RecipeStepsCli, IngestSkipTakesOneValuePerUseBeforeTheInputs) {
    // The README's order: --skip before the directory.
    const fs::path rgb = dir->path() / "d" / "phantom" / "rgb";
    ASSERT_TRUE(fs::is_directory(rgb));
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(rgb)) files.push_back(e.path().filename().string());
    std::sort(files.begin(), files.end());
    const nlohmann::json all = json("info " + atlas());
    int64_t slices = 0;
    for (const auto& s : all["sources"])
        if (s["name"] == "rgb") slices = s["dims"][2];
    const nlohmann::json one = json("ingest " + atlas() + " --name rgb_skip1 --modality rgb --skip " +
                                    files[0] + " " + q(rgb));
    EXPECT_EQ(one["dims"][2], slices - 1) << one.dump();
    const nlohmann::json two = json("ingest " + atlas() + " --name rgb_skip2 --modality rgb --skip " +
                                    files[0] + "," + files[1] + " --skip " + files[2] + " " + q(rgb));
    EXPECT_EQ(two["dims"][2], slices - 3) << two.dump();
}

}  // namespace
}  // namespace cryoatlas::test
