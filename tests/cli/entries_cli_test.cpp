// The history commands as a curator and a teacher use them, on the demo's atlas (which commits
// the example recipes): ls queries, show, diff between two versions, log, rm, and their JSON.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/demo_atlas.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

class EntriesCli : public DemoAtlasSuite {
protected:
    static std::vector<std::string> names(const nlohmann::json& ls) {
        std::vector<std::string> n;
        for (const auto& e : ls["entries"]) n.push_back(e["entry"].get<std::string>());
        return n;
    }
};

TEST_F(EntriesCli, LsPicksSubsetsByGlobTagSubtreeOntologyAndBox) {
    EXPECT_EQ(names(json("ls " + atlas() + " 'kidney_*'")),
              (std::vector<std::string>{"kidney_left", "kidney_left_medulla", "kidney_right"}));
    EXPECT_EQ(names(json("ls " + atlas() + " --tag organ --tag paired")),
              (std::vector<std::string>{"kidney_left", "kidney_right"}));
    EXPECT_EQ(names(json("ls " + atlas() + " --under urinary-system")),
              (std::vector<std::string>{"kidney_left", "kidney_left_medulla", "kidney_right",
                                        "urinary-system"}));
    EXPECT_EQ(names(json("ls " + atlas() + " --ontology FMA:7197")),
              (std::vector<std::string>{"liver"}));
    // The CT's bone entry sits beside the RGB's vertebra under the same group.
    EXPECT_EQ(names(json("ls " + atlas() + " --tag bone --under musculoskeletal-system")),
              (std::vector<std::string>{"vertebra", "vertebra_ct", "vertebra_marrow"}));
    EXPECT_EQ(names(json("ls " + atlas() + " --tag ct")), (std::vector<std::string>{"vertebra_ct"}));
    const nlohmann::json ct = json("show " + atlas() + " vertebra_ct");
    EXPECT_EQ(ct["source"], "ct");
    EXPECT_EQ(ct["ontology"], "FMA:9914");
    EXPECT_TRUE(ct["recipe"]["steps"][0]["threshold"].is_object());
    // A box around the liver's recorded bounds finds the liver and what surrounds it, not the
    // kidneys on the other side.
    const nlohmann::json liver = json("show " + atlas() + " liver");
    const auto& b = liver["statistics"]["bounds"];
    char box[256];
    std::snprintf(box, sizeof box, "%g,%g,%g,%g,%g,%g", b["minMm"][0].get<double>() + 5,
                  b["minMm"][1].get<double>() + 5, b["minMm"][2].get<double>() + 5,
                  b["maxMm"][0].get<double>() - 5, b["maxMm"][1].get<double>() - 5,
                  b["maxMm"][2].get<double>() - 5);
    const auto near = names(json("ls " + atlas() + " --overlaps " + box));
    EXPECT_NE(std::find(near.begin(), near.end(), "liver"), near.end());
    EXPECT_EQ(std::find(near.begin(), near.end(), "kidney_right"), near.end());
    const RunResult all = cli("ls " + atlas());
    EXPECT_NE(all.out.find("20 entries"), std::string::npos) << all.out;  // 16 masks, 4 groups
}

TEST_F(EntriesCli, ShowDiffLogAndRmTellTheHistory) {
    const nlohmann::json v1 = json("show " + atlas() + " heart@1");
    EXPECT_EQ(v1["kind"], "mask");
    EXPECT_EQ(v1["partOf"], "cardiovascular-system");
    EXPECT_EQ(v1["source"], "rgb");
    EXPECT_EQ(v1["recipe"]["steps"][0]["ellipsoids"]["classes"][0]["ellipsoid"].is_object(), true);

    // A tighter f, committed as version 2 on top of version 1.
    nlohmann::json recipe = json("show " + atlas() + " heart --recipe");
    recipe["steps"][0]["ellipsoids"]["classes"][0].erase("ellipsoid");
    recipe["steps"][0]["ellipsoids"]["classes"][0]["f"] = 2.0;
    writeFile(dir->path() / "heart2.json", recipe.dump());
    const RunResult c = cli("commit " + atlas() + " --recipe '" +
                            (dir->path() / "heart2.json").string() +
                            "' --name heart -m 'tighter f' --expect-version 1");
    ASSERT_EQ(c.status, 0) << c.err;
    EXPECT_NE(c.out.find("committed heart@2"), std::string::npos) << c.out;

    const nlohmann::json d = json("diff " + atlas() + " heart@1 heart@2");
    EXPECT_GT(d["voxels"]["removed"].get<int64_t>(), 0);  // a tighter class loses boundary voxels
    const RunResult dt = cli("diff " + atlas() + " heart@1 heart@2");
    EXPECT_NE(dt.out.find("replace /steps/0/ellipsoids/classes/0/f: 3.0 -> 2.0"), std::string::npos)
        << dt.out;
    EXPECT_NE(dt.out.find("refit /steps/0/ellipsoids/classes/0/ellipsoid"), std::string::npos) << dt.out;
    const nlohmann::json h2 = json("show " + atlas() + " heart");
    EXPECT_EQ(h2["version"], 2);
    EXPECT_EQ(h2["parentVersion"], 1);
    EXPECT_EQ(h2["statistics"]["voxels"].get<int64_t>(),
              v1["statistics"]["voxels"].get<int64_t>() + d["voxels"]["added"].get<int64_t>() -
                  d["voxels"]["removed"].get<int64_t>());

    const nlohmann::json log = json("log " + atlas() + " heart");
    ASSERT_EQ(log.size(), 2u);
    EXPECT_EQ(log[0]["message"], "tighter f");  // newest first

    // Deleting leaves the history; ls no longer lists it, unless asked, or as of before.
    const int64_t before = json("log " + atlas()).back()["event"].get<int64_t>();
    ASSERT_EQ(cli("rm " + atlas() + " heart_ventricle -m 'merged into heart'").status, 0);
    const auto now = names(json("ls " + atlas() + " 'heart*'"));
    EXPECT_EQ(now, (std::vector<std::string>{"heart"}));
    EXPECT_EQ(names(json("ls " + atlas() + " 'heart*' --deleted")).size(), 2u);
    EXPECT_EQ(names(json("ls " + atlas() + " 'heart*' --as-of " + std::to_string(before))).size(),
              2u);
    EXPECT_EQ(json("show " + atlas() + " heart_ventricle@1")["kind"], "mask");
    const RunResult again = cli("rm " + atlas() + " heart_ventricle");
    EXPECT_EQ(again.status, 1);
    EXPECT_NE(again.err.find("already deleted"), std::string::npos) << again.err;

    // Replay covers the new version and everything before it.
    const nlohmann::json rp = json("replay " + atlas() + " heart");
    EXPECT_EQ(rp["matched"], 2);
    EXPECT_EQ(rp["mismatched"], 0);
}

TEST_F(EntriesCli, BadReferencesAndOptionsGiveOneClearError) {
    for (const std::string& args :
         {"show " + atlas() + " liver@99", "show " + atlas() + " nowhere", "show " + atlas() + " liver@x",
          "ls " + atlas() + " --as-of yesterday", "ls " + atlas() + " --overlaps 1,2,3",
          "ls " + atlas() + " --under nowhere", "diff " + atlas() + " liver@1 nowhere@1",
          "group " + atlas() + " 'bad name'", "group " + atlas() + " x --parent nowhere"}) {
        const RunResult r = cli(args);
        EXPECT_NE(r.status, 0) << args;
        EXPECT_EQ(r.err.rfind("cryoatlas: error: ", 0), 0u) << args << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    }
}

}  // namespace
}  // namespace cryoatlas::test
