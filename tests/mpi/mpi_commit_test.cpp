// `mpirun -np N cryoatlas-mpi commit` as a user runs it, for N = 1 .. 4 on this machine's cores
// (oversubscribed): the version equals the one `cryoatlas commit` records (mask hash, blob,
// statistics, the recipe with its fits), for the phantom's example recipes, among them one that
// subtracts another entry and one with components and 3-D holes; and bad input gives one error
// line from rank 0, a non-zero status and an unchanged atlas, with errors found by one process
// alone (a seed on background in another's part) too. Skips, saying why, when the build has no
// MPI or mpirun is not installed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "mpi_fixture.h"
#include "support/test_support.h"

using namespace cryoatlas;
using namespace cryoatlas::test;

namespace {

namespace fs = std::filesystem;

class MpiCommit : public MpiRun {};

}  // namespace

TEST_F(MpiCommit, EveryProcessCountGivesTheOneProcessVersion) {
    ASSERT_EQ(runCli("commit " + a() + recipe("fat") + "--name fat --quiet", dir.path()).status, 0);
    // A recipe with the largest component, 3-D holes and morphology around them.
    nlohmann::json clean;
    std::ifstream(fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / "liver.recipe.json") >> clean;
    clean["steps"] = {clean["steps"][0],
                      {{"op", "open"}, {"radius", 1}},
                      {{"op", "components"}, {"connectivity", 6}, {"select", "largest"}},
                      {{"op", "fill-holes"}},
                      {{"op", "close"}, {"radius", 2}},
                      {{"op", "logical"}, {"operation", "subtract"}, {"entry", {{"name", "fat"}, {"version", 1}}}}};
    const fs::path cleanFile = dir / "clean.recipe.json";
    std::ofstream(cleanFile) << clean.dump();
    const std::vector<std::pair<std::string, std::string>> recipes = {
        {"liver", recipe("liver")}, {"skin", recipe("skin")},
        {"clean", "--recipe '" + cleanFile.string() + "' "}};
    for (const auto& [name, arg] : recipes) {
        SCOPED_TRACE(name);
        auto one = runCli("commit " + a() + arg + "--name " + name + " --quiet", dir.path());
        ASSERT_EQ(one.status, 0) << one.err;
        const nlohmann::json w = show(name);
        EXPECT_GT(w["statistics"]["voxels"].get<int64_t>(), 1000);
        for (int n = 1; n <= 4; ++n) {
            SCOPED_TRACE(std::to_string(n) + " processes");
            const std::string entry = name + "_np" + std::to_string(n);
            // Slabs of 5 slices: parts of 32 to 128 slices cut into several slabs each.
            auto r = mpi(n, "commit " + a() + arg + "--name " + entry + " --slabs 5 --json");
            ASSERT_EQ(r.status, 0) << r.err;
            const nlohmann::json printed = nlohmann::json::parse(r.out);  // rank 0's alone
            EXPECT_EQ(printed["maskHash"], w["maskHash"]);
            const nlohmann::json s = show(entry);
            EXPECT_EQ(s["maskHash"], w["maskHash"]);
            EXPECT_EQ(s["blob"], w["blob"]) << "the same canonical grid";
            EXPECT_EQ(s["statistics"], w["statistics"]);
            EXPECT_EQ(s["recipe"], w["recipe"]) << "the same fits are recorded";
        }
    }
    // Every version replays (in one process) to its hash.
    auto replay = runCli("replay " + a() + "--json", dir.path());
    ASSERT_EQ(replay.status, 0) << replay.err;
    const nlohmann::json rep = nlohmann::json::parse(replay.out);
    EXPECT_EQ(rep["mismatched"], 0);
    EXPECT_GE(rep["matched"].get<int>(), 16);  // fat, three recipes, each in one process and four
}

TEST_F(MpiCommit, BadInputGivesOneErrorLineAndLeavesTheAtlas) {
    nlohmann::json seeded;
    std::ifstream(fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / "liver.recipe.json") >> seeded;
    // A seed on background in the last process's part: found there alone.
    seeded["steps"].push_back({{"op", "components"}, {"select", "seeds"}, {"seeds", {{0, 0, 120}}}});
    const fs::path seededFile = dir / "seeded.recipe.json";
    std::ofstream(seededFile) << seeded.dump();
    const auto before = snapshot(atlas);
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"commit " + a() + "--recipe '" + seededFile.string() + "' --name x --slabs 8", "background"},
        {"commit " + a() + "--recipe /no/such.json --name x", "/no/such.json"},
        {"commit " + a() + recipe("skin") + "--name x", "fat"},  // uses an entry not committed
        {"commit " + a() + recipe("liver") + "--name 'no good'", "name"},
        {"commit " + a() + recipe("liver") + "--name x --slabs 0", "--slabs"}};
    for (int n : {2, 4})
        for (const auto& [args, mentions] : bad) {
            SCOPED_TRACE(std::to_string(n) + " processes: " + args);
            auto r = mpi(n, args);
            EXPECT_NE(r.status, 0);
            expectOneErrorLine(r, mentions);
        }
    EXPECT_EQ(snapshot(atlas), before);
}
