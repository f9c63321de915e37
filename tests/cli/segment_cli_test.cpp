// sample -> fit -> segment as a curator runs them, and the recipe errors they must meet.
#include <gtest/gtest.h>

#include <vector>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;
using test::runCli;

class SegmentCli : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir = new test::TempDir;
        const auto r = runCli("demo '" + (dir->path() / "d").string() + "' --size 64,64,48 --quiet",
                              dir->path());
        ASSERT_EQ(r.status, 0) << r.err;
        const auto info = nlohmann::json::parse(
            runCli("info " + atlas() + " --json", dir->path()).out);
        rgbHash = info["sources"][0]["contentHash"];
        // The colour class every recipe here uses: two outlines in the phantom's fat.
        for (const char* z : {"24", "20"})
            ASSERT_EQ(runCli("sample " + atlas() + " --source rgb --z " + z +
                                 " --polygon \"14,28 20,28 20,34 14,34\" --add-to " + file("s.json"),
                             dir->path()).status, 0);
        ASSERT_EQ(runCli("fit " + file("s.json") + " --f 3 --out " + file("class.json"), dir->path())
                      .status, 0);
    }
    static void TearDownTestSuite() { delete dir; }
    static std::string atlas() { return "'" + (dir->path() / "d" / "atlas").string() + "'"; }
    static std::string file(const std::string& name) { return "'" + (dir->path() / name).string() + "'"; }

    /// The steps of the suite's recipe: classify with the fitted class, open, keep the largest.
    static nlohmann::json steps() {
        nlohmann::json cls = nlohmann::json::parse(test::readFile(dir->path() / "class.json"));
        return {{{"op", "classify"}, {"ellipsoids", {{"classes", {cls}}}}},
                {{"op", "open"}, {"radius", 1}},
                {{"op", "components"}, {"connectivity", 6}, {"select", "largest"}}};
    }
    /// A recipe of `steps` around the fitted class, with `patch` merged in.
    static std::string writeRecipe(const std::string& name, const nlohmann::json& patch,
                                   const nlohmann::json& stepList = steps()) {
        nlohmann::json r = {{"format", "cryoatlas-recipe-2"},
                            {"object", "fat"},
                            {"source", {{"name", "rgb"}, {"hash", rgbHash}}},
                            {"steps", stepList}};
        r.merge_patch(patch);
        test::writeFile(dir->path() / name, r.dump(2));
        return file(name);
    }

    static test::TempDir* dir;
    static std::string rgbHash;
};

test::TempDir* SegmentCli::dir = nullptr;
std::string SegmentCli::rgbHash;

using test::expectOneErrorLine;

TEST_F(SegmentCli, SampleFitSegmentIsDeterministic) {
    // The suite's two outlines again, into a file of this test's own.
    auto r = runCli("sample " + atlas() + " --source rgb --z 24 --polygon \"14,28 20,28 20,34 14,34\" "
                    "--add-to " + file("s2.json"), dir->path());
    ASSERT_EQ(r.status, 0) << r.err;
    r = runCli("sample " + atlas() + " --source rgb --z 20 --polygon \"14,28 20,28 20,34 14,34\" "
               "--add-to " + file("s2.json") + " --json", dir->path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["outlines"], 2);
    r = runCli("fit " + file("s2.json") + " --f 3 --out " + file("class2.json") + " --plot " +
               file("plot.png") + " --json", dir->path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto fit = nlohmann::json::parse(r.out);
    EXPECT_GT(fit["kept"].get<int>(), 50);
    EXPECT_TRUE(fs::exists(dir->path() / "plot.png"));
    EXPECT_EQ(test::readFile(dir->path() / "class2.json"), test::readFile(dir->path() / "class.json"));

    const std::string recipe = writeRecipe("fat.recipe.json", nlohmann::json::object());
    r = runCli("segment " + atlas() + " --recipe " + recipe + " --json --threads 1", dir->path());
    ASSERT_EQ(r.status, 0) << r.err;
    const auto one = nlohmann::json::parse(r.out);
    EXPECT_GT(one["statistics"]["voxels"].get<int64_t>(), 1000);
    EXPECT_EQ(one["hash"].get<std::string>().size(), 64u);
    r = runCli("segment " + atlas() + " --recipe " + recipe + " --json --threads 2 --preview-z 24 "
               "--out " + file("preview.png"), dir->path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["hash"], one["hash"]);
    EXPECT_TRUE(fs::exists(dir->path() / "preview.png"));
}

TEST_F(SegmentCli, BadRecipesGiveOneClearError) {
    auto r = runCli("segment " + atlas() + " --recipe " +
                        writeRecipe("a.json", {{"colour", "red"}}), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "a.json");
    nlohmann::json s = steps();
    s[1]["radius"] = -1;
    r = runCli("segment " + atlas() + " --recipe " + writeRecipe("b.json", nlohmann::json::object(), s), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "[steps][1][radius]");
    r = runCli("segment " + atlas() + " --recipe " +
                   writeRecipe("c.json", {{"source", {{"hash", std::string(64, 'a')}}}}), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "content hash");
    s = steps();
    s[0] = {{"op", "classify"}, {"threshold", {{"lo", 1}, {"hi", 2}}}};
    r = runCli("segment " + atlas() + " --recipe " + writeRecipe("d.json", nlohmann::json::object(), s), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "colour");
    s = steps();
    auto& ellipsoid = s[0]["ellipsoids"]["classes"][0]["ellipsoid"];
    ellipsoid["scale"] = ellipsoid["scale"].get<double>() * 1.5;
    r = runCli("segment " + atlas() + " --recipe " + writeRecipe("e.json", nlohmann::json::object(), s), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "recorded ellipsoid");
    test::writeFile(dir->path() / "f.json", "{\"format\": \"cryoatlas-recipe-2\", \"source\": ");
    r = runCli("segment " + atlas() + " --recipe " + file("f.json"), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "not valid JSON");
    s = steps();
    s[2] = {{"op", "components"}, {"select", "seeds"}, {"seeds", {{1, 1, 1}}}};
    r = runCli("segment " + atlas() + " --recipe " + writeRecipe("g.json", nlohmann::json::object(), s), dir->path());
    EXPECT_EQ(r.status, 1);
    expectOneErrorLine(r, "seed");
    expectOneErrorLine(r, "steps[2] (components)");
}

TEST_F(SegmentCli, BrokenSamplesFilesGiveOneClearErrorAndStayUntouched) {
    const std::string sample = "sample " + atlas() + " --source rgb --z 20 --polygon \"14,28 20,28 20,34\"";
    const std::vector<std::pair<std::string, std::string>> broken = {
        {R"({"format": 5})", "not a cryoatlas samples file"},
        {R"({"format": "cryoatlas-samples-1", "source": 3, "outlines": [], "samples": []})", "source"},
        {R"({"format": "cryoatlas-samples-1", "source": {"name": "rgb", "hash": 7}, "outlines": [], "samples": []})", "source"},
        {R"({"format": "cryoatlas-samples-1", "source": {"name": "rgb", "hash": "x"}, "outlines": {}, "samples": []})", "outlines"},
        {R"({"format": "cryoatlas-samples-1", "source": {"name": "rgb", "hash": "x"}, "outlines": [], "samples": [[1, 2, 300]]})", "0..255"},
        {R"([1, 2])", "not a cryoatlas samples file"},
    };
    int i = 0;
    for (const auto& [text, mentions] : broken) {
        SCOPED_TRACE(text);
        const std::string name = "broken" + std::to_string(i++) + ".json";
        test::writeFile(dir->path() / name, text);
        auto r = runCli("fit " + file(name) + " --f 3", dir->path());
        EXPECT_EQ(r.status, 1);
        expectOneErrorLine(r, mentions);
        r = runCli(sample + " --add-to " + file(name), dir->path());
        EXPECT_EQ(r.status, 1);
        expectOneErrorLine(r, mentions);
        EXPECT_EQ(test::readFile(dir->path() / name), text);
    }
}

}  // namespace
}  // namespace cryoatlas
