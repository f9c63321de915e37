// The versioned atlas as a reviewer probes it (DESIGN.md section 4 and the bad-input rule of
// section 5): commits killed with SIGKILL at random instants lose nothing that was acknowledged
// and leave nothing verify objects to; concurrent writers either land or get a clear conflict;
// damaged atlases and bad input give one clear error line and change nothing; replay does not
// depend on the thread count.
//
// Every test works on its own copy of one atlas holding the default 192x192x128 phantom (so the
// recipes of examples/phantom apply). Recipe variants add a small square on slice 1, far from
// every organ, so that each variant has a mask, and so a blob, of its own.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::runCli;
using Clock = std::chrono::steady_clock;

/// Shell-quotes a path (test paths never hold a single quote).
std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The phantom's example recipes as they were written in format 1 (examples/phantom holds them
/// converted to format 2): commits of format-1 recipes are still accepted, and this suite keeps
/// that path covered, with its schema's messages.
const fs::path& recipeDir() {
    static const fs::path d = fs::path(CRYOATLAS_SOURCE_DIR) / "tests" / "data" / "recipe-format1";
    return d;
}

json readJson(const fs::path& p) { return json::parse(test::readFile(p)); }

/// The example recipe `organ`, with variant v > 0 adding a 3x3 square on slice 1 at a position
/// of its own (outside every organ), so that no two variants give the same mask.
json recipeVariant(const std::string& organ, int v) {
    json r = readJson(recipeDir() / (organ + ".recipe.json"));
    if (v > 0) {
        const double x = 2 + 4 * (v % 40), y = 2 + 4 * (v / 40);
        r["edits"] = json::array(
            {{{"z", 1}, {"mode", "add"}, {"polygon", {{x, y}, {x + 3, y}, {x + 3, y + 3}, {x, y + 3}}}}});
    }
    return r;
}

fs::path writeJson(const fs::path& p, const json& j) {
    test::writeFile(p, j.dump(2));
    return p;
}

/// Parses the stdout of a --json command; a failed parse is a test failure naming the command.
json parseOut(const test::RunResult& r, const std::string& what) {
    json j = json::parse(r.out, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << what << " printed no JSON: " << r.out << r.err;
    return j;
}

size_t lineCount(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

/// A refusal: a non-zero status that is no crash, and one error line that mentions `mentions`.
void expectRefused(const test::RunResult& r, const std::string& mentions) {
    EXPECT_NE(r.status, 0) << r.err;
    EXPECT_LT(r.status, 128) << "crashed: " << r.err;
    test::expectOneErrorLine(r, mentions);
}

/// Every file under objects/ (temp files included) with its size, and its bytes' checksum so
/// that a rewrite in place shows.
std::set<std::string> objectFiles(const fs::path& atlas) {
    std::set<std::string> out;
    for (const auto& f : fs::recursive_directory_iterator(atlas / "objects")) {
        if (!f.is_regular_file()) continue;
        const std::string bytes = test::readFile(f.path());
        out.insert(fs::relative(f.path(), atlas).string() + " " + std::to_string(bytes.size()) +
                   " " + std::to_string(std::hash<std::string>{}(bytes)));
    }
    return out;
}

/// What must not change when a command fails: the event log, every entry (deleted ones too)
/// and the files under objects/.
struct Snapshot {
    std::string log, ls;
    std::set<std::string> objects;
    bool operator==(const Snapshot&) const = default;
};

Snapshot snapshot(const fs::path& atlas, const fs::path& scratch) {
    Snapshot s;
    const auto log = runCli("log " + q(atlas) + " --json", scratch);
    EXPECT_EQ(log.status, 0) << log.err;
    const auto ls = runCli("ls " + q(atlas) + " --deleted --json", scratch);
    EXPECT_EQ(ls.status, 0) << ls.err;
    s.log = log.out;
    s.ls = ls.out;
    s.objects = objectFiles(atlas);
    return s;
}

/// `entry`'s versions, oldest first, from `log ATLAS NAME --json`.
std::vector<json> history(const fs::path& atlas, const std::string& entry, const fs::path& scratch) {
    const auto r = runCli("log " + q(atlas) + " " + entry + " --json", scratch);
    EXPECT_EQ(r.status, 0) << r.err;
    std::vector<json> out;
    for (const auto& v : parseOut(r, "log " + entry)) out.push_back(v);
    std::reverse(out.begin(), out.end());
    return out;
}

/// Starts /bin/sh -c `script` as the leader of a process group of its own.
pid_t spawnGroup(const std::string& script) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::setpgid(0, 0);
        ::execl("/bin/sh", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    if (pid > 0) ::setpgid(pid, pid);  // on both sides, so the group exists before any kill
    return pid;
}

int waitExit(pid_t pid) {
    int st = 0;
    while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// SIGKILLs every process of the group and reaps them all. The test process is a child
/// subreaper, so commits orphaned by their shell's death are its children and reaped here too:
/// when this returns, no writer of the group is alive.
void killGroup(pid_t pgid) {
    for (int attempt = 0; attempt < 100; ++attempt) {
        ::kill(-pgid, SIGKILL);
        int st = 0;
        while (::waitpid(-pgid, &st, 0) > 0 || errno == EINTR) {
        }
        if (::kill(-pgid, 0) != 0 && errno == ESRCH) return;
    }
    ADD_FAILURE() << "process group " << pgid << " survived SIGKILL";
}

class AtlasReliability : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // The default phantom's RGB and CT stacks as its sources, ingested as a curator would:
        // the example recipes pin their content hashes. (Not `demo`: that commits entries of its
        // own.)
        dir = new test::TempDir;
        const fs::path ph = dir->path() / "phantom", a = dir->path() / "atlas";
        auto r = runCli("phantom " + q(ph) + " --quiet", dir->path());
        ASSERT_EQ(r.status, 0) << r.err;
        const json description = readJson(ph / "phantom.json");
        auto vec = [](const json& v) {
            return v[0].dump() + "," + v[1].dump() + "," + v[2].dump();
        };
        r = runCli("init " + q(a) + " --quiet", dir->path());
        ASSERT_EQ(r.status, 0) << r.err;
        for (const char* source : {"rgb", "ct"}) {
            const json& grid = description.at(source);
            r = runCli("ingest " + q(a) + " " + q(ph / source) + " --name " + source +
                           " --modality " + source + " --spacing " + vec(grid.at("spacing")) +
                           " --origin " + vec(grid.at("origin")) + " --quiet",
                       dir->path());
            ASSERT_EQ(r.status, 0) << source << ": " << r.err;
        }
    }
    static void TearDownTestSuite() {
        delete dir;
        dir = nullptr;
    }

    void SetUp() override {
        ASSERT_TRUE(fs::exists(dir->path() / "atlas" / "atlas.db")) << "no phantom atlas";
    }

    /// A private copy, at `where`, of the phantom atlas: sources rgb and ct, no entries.
    static fs::path phantomAtlas(const fs::path& where) {
        fs::copy(dir->path() / "atlas", where, fs::copy_options::recursive);
        return where;
    }

    /// A private copy of an atlas with entries: liver@1, liver@2 (another mask), kidney_left@1,
    /// kidney_right@1 and its tombstone @2, and kidney_core@1, made inside kidney_left@1.
    fs::path populatedAtlas(const fs::path& where) {
        const fs::path t = dir->path() / "populated";
        if (!fs::exists(t / "atlas.db")) populate(dir->path() / "populated.tmp", t);
        EXPECT_TRUE(fs::exists(t / "atlas.db")) << "could not build the populated atlas";
        fs::copy(t, where, fs::copy_options::recursive);
        return where;
    }

    static void populate(const fs::path& tmp, const fs::path& to) {
        fs::remove_all(tmp);
        phantomAtlas(tmp);
        const std::string a = q(tmp);
        auto commit = [&](const std::string& name, const json& recipe) {
            const fs::path r = writeJson(dir->path() / (name + ".populate.json"), recipe);
            const auto c = runCli("commit " + a + " --recipe " + q(r) + " --name " + name +
                                      " -m 'populate " + name + "' --quiet",
                                  dir->path());
            ASSERT_EQ(c.status, 0) << c.err;
        };
        commit("liver", recipeVariant("liver", 0));
        commit("liver", recipeVariant("liver", 1));
        commit("kidney_left", recipeVariant("kidney_left", 0));
        commit("kidney_right", recipeVariant("kidney_right", 0));
        json core = recipeVariant("kidney_left", 2);
        core["region"] = {{"inside", {{"name", "kidney_left"}, {"version", 1}}}};
        commit("kidney_core", core);
        const auto rm = runCli("rm " + a + " kidney_right -m 'populate rm' --quiet", dir->path());
        ASSERT_EQ(rm.status, 0) << rm.err;
        fs::rename(tmp, to);
    }

    static test::TempDir* dir;
};

test::TempDir* AtlasReliability::dir = nullptr;

// ---------------------------------------------------------------------------------------------
// 1. Kill test.

TEST_F(AtlasReliability, CommitsKilledAtRandomInstantsLoseNothingAcknowledged) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = phantomAtlas(t / "atlas");
    unsigned seed = std::random_device{}();
    if (const char* s = std::getenv("CRYOATLAS_KILL_SEED"); s && *s) seed = unsigned(std::stoul(s));
    SCOPED_TRACE("kill test seed " + std::to_string(seed) + " (rerun with CRYOATLAS_KILL_SEED=" +
                 std::to_string(seed) + ")");
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> delayUs(0, 400000);
    constexpr int kKills = 60;

    // The pool of commits: four entries, each variant a mask (and blob) of its own.
    const std::vector<std::string> organs = {"liver", "kidney_left", "aorta", "heart"};
    std::vector<std::string> pool;  // "entry:recipe-path"
    for (int v = 0; v < 240; ++v) {
        const std::string& organ = organs[size_t(v) % organs.size()];
        const fs::path p = writeJson(t / ("v" + std::to_string(v) + ".json"),
                                     recipeVariant(organ, v / int(organs.size())));
        pool.push_back(organ + ":" + p.string());
    }

    ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0), 0) << std::strerror(errno);
    struct SubreaperOff {
        ~SubreaperOff() { ::prctl(PR_SET_CHILD_SUBREAPER, 0, 0, 0, 0); }
    } subreaperOff;
    std::map<std::string, std::string> acked;  // "entry@version" -> maskHash
    size_t cursor = 0;
    int64_t maxUnreferenced = 0, maxAbandoned = 0, roundsWithLeftovers = 0;
    for (int round = 0; round < kKills; ++round) {
        SCOPED_TRACE("round " + std::to_string(round));
        const fs::path acks = t / ("acks-" + std::to_string(round));
        const fs::path errs = t / ("errs-" + std::to_string(round));
        std::string plan;
        for (size_t i = 0; i < 40; ++i) plan += " " + pool[(cursor + i) % pool.size()];
        const std::string script =
            "while :; do for item in" + plan + "; do\n"
            "  e=${item%%:*}; r=${item#*:}\n"
            "  out=$(" + q(CRYOATLAS_BINARY) + " commit " + q(atlas) +
            " --recipe \"$r\" --name \"$e\" -m 'kill round " + std::to_string(round) +
            "' --json --quiet 2>>" + q(errs) + ") &&\n"
            "    printf '%s\\n' \"$(printf '%s' \"$out\" | tr -d '\\n')\" >>" + q(acks) + "\n"
            "done; done\n";
        const pid_t pid = spawnGroup(script);
        ASSERT_GT(pid, 0);
        std::this_thread::sleep_for(std::chrono::microseconds(delayUs(rng)));
        killGroup(pid);

        // Only complete lines were acknowledged (a line cut by the kill has no newline).
        const std::string ackText = test::readFile(acks);
        std::istringstream lines(ackText.substr(0, ackText.rfind('\n') == std::string::npos
                                                       ? 0
                                                       : ackText.rfind('\n') + 1));
        int roundAcks = 0;
        for (std::string line; std::getline(lines, line);) {
            const json a = json::parse(line, nullptr, false);
            ASSERT_FALSE(a.is_discarded()) << "a complete ack line is not JSON: " << line;
            const std::string key =
                a.at("entry").get<std::string>() + "@" + std::to_string(a.at("version").get<int64_t>());
            const auto [it, fresh] = acked.emplace(key, a.at("maskHash").get<std::string>());
            EXPECT_TRUE(fresh) << key << " was acknowledged twice";
            const auto show = runCli("show " + q(atlas) + " " + key + " --json", t.path());
            ASSERT_EQ(show.status, 0) << "acknowledged " << key << " is gone: " << show.err;
            EXPECT_EQ(parseOut(show, "show " + key)["maskHash"], it->second) << key;
            ++roundAcks;
        }
        cursor += size_t(roundAcks) + 1;
        EXPECT_EQ(test::readFile(errs), "") << "a commit failed without being killed";

        const auto v = runCli("verify " + q(atlas) + " --json", t.path());
        ASSERT_EQ(v.status, 0) << v.out << v.err;
        const json report = parseOut(v, "verify");
        ASSERT_TRUE(report["ok"].get<bool>()) << report.dump(2);
        const int64_t unref = int64_t(report["unreferencedBlobs"].size());
        const int64_t abandoned = report["abandonedTemps"].get<int64_t>();
        maxUnreferenced = std::max(maxUnreferenced, unref);
        maxAbandoned = std::max(maxAbandoned, abandoned);
        roundsWithLeftovers += (unref + abandoned) > 0;
    }

    // Every acknowledged commit is still there, with its hash; count what landed.
    int64_t landed = 0;
    for (const std::string& organ : organs) {
        const auto r = runCli("log " + q(atlas) + " " + organ + " --json", t.path());
        if (r.status != 0) continue;  // never landed (possible only with very few commits)
        const std::vector<json> versions = history(atlas, organ, t.path());
        for (size_t i = 0; i < versions.size(); ++i) {
            EXPECT_EQ(versions[i]["version"].get<int64_t>(), int64_t(i + 1)) << organ;
            const std::string key = organ + "@" + std::to_string(i + 1);
            if (const auto it = acked.find(key); it != acked.end()) {
                EXPECT_EQ(versions[i]["maskHash"], it->second) << key;
            }
        }
        landed += int64_t(versions.size());
    }
    for (const auto& [key, hash] : acked) {
        const auto show = runCli("show " + q(atlas) + " " + key + " --json", t.path());
        EXPECT_EQ(show.status, 0) << "acknowledged " << key << " is gone: " << show.err;
    }
    EXPECT_GE(landed, int64_t(acked.size()));

    // gc removes exactly the leftovers; the atlas is then spotless, and every version replays.
    const auto gc = runCli("gc " + q(atlas) + " --json", t.path());
    ASSERT_EQ(gc.status, 0) << gc.err;
    const json gcReport = parseOut(gc, "gc");
    const auto v = runCli("verify " + q(atlas) + " --json", t.path());
    ASSERT_EQ(v.status, 0) << v.out << v.err;
    const json report = parseOut(v, "verify");
    EXPECT_TRUE(report["ok"].get<bool>()) << report.dump(2);
    EXPECT_EQ(report["unreferencedBlobs"].size(), 0u) << report.dump(2);
    EXPECT_EQ(report["abandonedTemps"], 0) << report.dump(2);
    EXPECT_EQ(report["versions"], landed);
    const auto replay = runCli("replay " + q(atlas) + " --json --quiet", t.path());
    EXPECT_EQ(replay.status, 0) << replay.out << replay.err;
    if (landed > 0) {
        EXPECT_EQ(parseOut(replay, "replay")["matched"], landed);
    }

    std::printf("[kill test] seed %u: %d kills, %zu acknowledged commits, %lld landed (%lld "
                "without their ack); %lld rounds left leftovers (at most %lld unreferenced "
                "blobs, %lld abandoned temps); gc removed %lld blobs and %lld temps; %.1f s\n",
                seed, kKills, acked.size(), static_cast<long long>(landed),
                static_cast<long long>(landed - int64_t(acked.size())),
                static_cast<long long>(roundsWithLeftovers), static_cast<long long>(maxUnreferenced),
                static_cast<long long>(maxAbandoned),
                static_cast<long long>(gcReport["blobsRemoved"].get<int64_t>()),
                static_cast<long long>(gcReport["tempsRemoved"].get<int64_t>()), secondsSince(t0));
    EXPECT_GT(acked.size(), 0u) << "no commit was ever acknowledged: the kills came too early";
}

// ---------------------------------------------------------------------------------------------
// 2. Concurrency.

TEST_F(AtlasReliability, ConcurrentWritersEitherLandOrGetAClearConflict) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = phantomAtlas(t / "atlas");
    constexpr int kWorkers = 4, kCommits = 25;
    const std::vector<std::string> organs = {"liver", "kidney_left", "aorta", "heart"};

    // Each worker is a fork of this process that runs the CLI as a curator would and writes one
    // JSON line per attempt; it never touches gtest, and leaves by _exit.
    std::vector<pid_t> workers;
    for (int k = 0; k < kWorkers; ++k) {
        const fs::path scratch = t / ("w" + std::to_string(k));
        fs::create_directories(scratch);
        std::vector<fs::path> privateRecipes, sharedRecipes;
        for (int i = 0; i < kCommits; ++i) {
            privateRecipes.push_back(writeJson(scratch / ("p" + std::to_string(i) + ".json"),
                                               recipeVariant(organs[size_t(k)], i + 1)));
            sharedRecipes.push_back(writeJson(scratch / ("s" + std::to_string(i) + ".json"),
                                              recipeVariant("kidney_right", 1 + k * kCommits + i)));
        }
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            std::ofstream results(scratch / "results.jsonl");
            auto record = [&](json rec, const test::RunResult& r) {
                rec["status"] = r.status;
                rec["err"] = r.err;
                rec["ack"] = json::parse(r.out, nullptr, false).is_discarded() ? json(nullptr)
                                                                              : json::parse(r.out);
                results << rec.dump() << '\n' << std::flush;
            };
            for (int i = 0; i < kCommits; ++i) {
                const std::string msg = "private w" + std::to_string(k) + " c" + std::to_string(i);
                record({{"kind", "private"}, {"message", msg}},
                       runCli("commit " + q(atlas) + " --recipe " + q(privateRecipes[size_t(i)]) +
                                  " --name private" + std::to_string(k) + " -m '" + msg + "' --json --quiet",
                              scratch));
                if ((i + k) % 2) continue;
                // Read the shared entry's newest version, then commit on top of it.
                const auto show = runCli("show " + q(atlas) + " shared --json", scratch);
                int64_t expect = 0;
                if (show.status == 0)
                    expect = json::parse(show.out)["version"].get<int64_t>();
                else if (show.err.find("no entry 'shared'") == std::string::npos)
                    expect = -1;  // recorded below as a failure
                const std::string smsg = "shared w" + std::to_string(k) + " c" + std::to_string(i);
                record({{"kind", "shared"}, {"message", smsg}, {"expect", expect}, {"showErr", show.err}},
                       runCli("commit " + q(atlas) + " --recipe " + q(sharedRecipes[size_t(i)]) +
                                  " --name shared -m '" + smsg + "' --expect-version " +
                                  std::to_string(std::max<int64_t>(expect, 0)) + " --json --quiet",
                              scratch));
            }
            results.close();
            ::_exit(0);
        }
        workers.push_back(pid);
    }
    for (const pid_t pid : workers) EXPECT_EQ(waitExit(pid), 0);

    int landedShared = 0, conflicts = 0;
    std::map<int64_t, json> sharedAcks;  // version -> ack
    for (int k = 0; k < kWorkers; ++k) {
        std::ifstream in(t / ("w" + std::to_string(k)) / "results.jsonl");
        std::vector<json> privateAcks;
        for (std::string line; std::getline(in, line);) {
            const json rec = json::parse(line);
            SCOPED_TRACE(rec["message"].get<std::string>());
            const int status = rec["status"].get<int>();
            const std::string err = rec["err"];
            if (rec["kind"] == "private") {
                ASSERT_EQ(status, 0) << err;
                ASSERT_TRUE(rec["ack"].is_object()) << err;
                EXPECT_EQ(err, "");
                privateAcks.push_back(rec["ack"]);
                continue;
            }
            ASSERT_GE(rec["expect"].get<int64_t>(), 0) << "show failed: " << rec["showErr"];
            if (status == 0) {
                ASSERT_TRUE(rec["ack"].is_object()) << err;
                EXPECT_EQ(err, "");
                const json& a = rec["ack"];
                EXPECT_EQ(a["version"].get<int64_t>(), rec["expect"].get<int64_t>() + 1);
                EXPECT_EQ(a["message"], rec["message"]);
                EXPECT_TRUE(sharedAcks.emplace(a["version"].get<int64_t>(), a).second)
                    << "two commits acknowledged as shared@" << a["version"];
                ++landedShared;
            } else {
                // The only other outcome allowed: a clear conflict.
                ASSERT_EQ(status, 4) << err;
                EXPECT_EQ(lineCount(err), 1u) << err;
                const std::string head = "cryoatlas: error: entry 'shared' is at version ";
                ASSERT_EQ(err.rfind(head, 0), 0u) << err;
                const int64_t at = std::stoll(err.substr(head.size()));
                EXPECT_GT(at, rec["expect"].get<int64_t>()) << err;
                EXPECT_NE(err.find("not the expected " + std::to_string(rec["expect"].get<int64_t>())),
                          std::string::npos) << err;
                EXPECT_TRUE(rec["ack"].is_null());
                ++conflicts;
            }
        }
        // A private entry: exactly its worker's 25 commits, in order, with their hashes.
        ASSERT_EQ(privateAcks.size(), size_t(kCommits));
        const std::string name = "private" + std::to_string(k);
        const std::vector<json> versions = history(atlas, name, t.path());
        ASSERT_EQ(versions.size(), size_t(kCommits)) << name;
        for (int i = 0; i < kCommits; ++i) {
            EXPECT_EQ(versions[size_t(i)]["version"], i + 1) << name;
            EXPECT_EQ(privateAcks[size_t(i)]["version"], i + 1) << name;
            EXPECT_EQ(versions[size_t(i)]["maskHash"], privateAcks[size_t(i)]["maskHash"]) << name;
            EXPECT_EQ(versions[size_t(i)]["message"],
                      "private w" + std::to_string(k) + " c" + std::to_string(i)) << name;
        }
    }
    // The shared entry: exactly the acknowledged commits, numbered 1..n.
    const std::vector<json> shared = history(atlas, "shared", t.path());
    ASSERT_EQ(shared.size(), size_t(landedShared));
    for (size_t i = 0; i < shared.size(); ++i) {
        const int64_t version = int64_t(i + 1);
        EXPECT_EQ(shared[i]["version"], version);
        ASSERT_TRUE(sharedAcks.count(version)) << "shared@" << version << " was never acknowledged";
        EXPECT_EQ(shared[i]["maskHash"], sharedAcks[version]["maskHash"]) << version;
        EXPECT_EQ(shared[i]["message"], sharedAcks[version]["message"]) << version;
    }
    const auto v = runCli("verify " + q(atlas), t.path());
    EXPECT_EQ(v.status, 0) << v.out << v.err;
    std::printf("[concurrency] %d workers x %d private commits: all %d landed; shared entry with "
                "--expect-version: %d landed, %d conflicted (%d attempts); %.1f s\n",
                kWorkers, kCommits, kWorkers * kCommits, landedShared, conflicts,
                landedShared + conflicts, secondsSince(t0));
    EXPECT_GT(landedShared, 0);
}

TEST_F(AtlasReliability, ConcurrentWritersWithoutExpectVersionBothLand) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = phantomAtlas(t / "atlas");
    constexpr int kRounds = 4, kWriters = 3;
    std::map<std::string, std::string> hashOf;  // message -> acknowledged mask hash
    for (int round = 0; round < kRounds; ++round) {
        std::vector<pid_t> pids;
        std::vector<std::string> messages;
        for (int w = 0; w < kWriters; ++w) {
            const std::string tag = std::to_string(round) + "-" + std::to_string(w);
            const fs::path recipe =
                writeJson(t / ("r" + tag + ".json"), recipeVariant("aorta", 1 + round * kWriters + w));
            messages.push_back("racer " + tag);
            pids.push_back(spawnGroup("exec " + q(CRYOATLAS_BINARY) + " commit " + q(atlas) +
                                      " --recipe " + q(recipe) + " --name both -m '" +
                                      messages.back() + "' --json --quiet >" +
                                      q(t / ("out" + tag)) + " 2>" + q(t / ("err" + tag))));
        }
        for (int w = 0; w < kWriters; ++w) {
            const std::string tag = std::to_string(round) + "-" + std::to_string(w);
            EXPECT_EQ(waitExit(pids[size_t(w)]), 0) << test::readFile(t / ("err" + tag));
            EXPECT_EQ(test::readFile(t / ("err" + tag)), "");
            const json ack = json::parse(test::readFile(t / ("out" + tag)), nullptr, false);
            ASSERT_FALSE(ack.is_discarded()) << tag;
            EXPECT_EQ(ack["message"], messages[size_t(w)]);
            hashOf[messages[size_t(w)]] = ack["maskHash"];
        }
    }
    const std::vector<json> versions = history(atlas, "both", t.path());
    ASSERT_EQ(versions.size(), size_t(kRounds * kWriters));
    std::set<std::string> seen;
    for (size_t i = 0; i < versions.size(); ++i) {
        EXPECT_EQ(versions[i]["version"], int64_t(i + 1));
        const std::string msg = versions[i]["message"];
        ASSERT_TRUE(hashOf.count(msg)) << msg;
        EXPECT_EQ(versions[i]["maskHash"], hashOf[msg]) << msg;
        EXPECT_TRUE(seen.insert(msg).second) << msg;
    }
    const auto v = runCli("verify " + q(atlas), t.path());
    EXPECT_EQ(v.status, 0) << v.out << v.err;
    std::printf("[concurrency] %d rounds of %d writers without --expect-version: %zu of %d "
                "landed; %.1f s\n",
                kRounds, kWriters, versions.size(), kRounds * kWriters, secondsSince(t0));
}

// ---------------------------------------------------------------------------------------------
// 3. Damage and bad input.

/// Flips `n` bytes in the middle of a file.
void flipBytes(const fs::path& p, size_t n) {
    std::string bytes = test::readFile(p);
    ASSERT_GT(bytes.size(), n);
    fs::permissions(p, fs::perms::owner_write, fs::perm_options::add);
    for (size_t i = 0; i < n; ++i) bytes[bytes.size() / 2 + i] = char(~bytes[bytes.size() / 2 + i]);
    test::writeFile(p, bytes);
}

std::vector<std::string> damagedLines(const std::string& out) {
    std::vector<std::string> lines;
    std::istringstream in(out);
    for (std::string l; std::getline(in, l);)
        if (l.find("damaged: ") != std::string::npos) lines.push_back(l);
    return lines;
}

TEST_F(AtlasReliability, CorruptMaskBlobIsNamedByVerifyAndReplay) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const json liver1 = parseOut(runCli("show " + q(atlas) + " liver@1 --json", t.path()), "show");
    const std::string blob = liver1["blob"];
    ASSERT_EQ(blob.size(), 64u);
    flipBytes(atlas / "objects" / blob.substr(0, 2) / blob, 16);
    const Snapshot before = snapshot(atlas, t.path());

    auto r = runCli("verify " + q(atlas), t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    expectRefused(r, "problem");
    const auto lines = damagedLines(r.out);
    ASSERT_FALSE(lines.empty()) << r.out;
    for (const auto& l : lines) EXPECT_NE(l.find("liver@1"), std::string::npos) << l;
    EXPECT_NE(r.out.find("entry version liver@1: blob " + blob.substr(0, 12)), std::string::npos)
        << r.out;
    r = runCli("verify " + q(atlas) + " --json", t.path());
    EXPECT_EQ(r.status, 3);
    const json report = parseOut(r, "verify --json");
    EXPECT_FALSE(report["ok"].get<bool>());
    ASSERT_FALSE(report["problems"].empty());
    for (const auto& p : report["problems"])
        EXPECT_NE(p.get<std::string>().find("liver@1"), std::string::npos) << p;

    // The catalog still describes the version.
    r = runCli("show " + q(atlas) + " liver@1 --json", t.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(parseOut(r, "show")["maskHash"], liver1["maskHash"]);

    // Replay of the damaged version: exit 3, and the damage named.
    r = runCli("replay " + q(atlas) + " liver@1 --json --quiet", t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    expectRefused(r, "did not reproduce");
    const json rep = parseOut(r, "replay --json");
    ASSERT_EQ(rep["versions"].size(), 1u) << rep.dump(2);
    EXPECT_FALSE(rep["versions"][0]["matched"].get<bool>()) << rep.dump(2);
    EXPECT_NE(rep["versions"][0].value("error", "").find("damaged"), std::string::npos)
        << rep.dump(2);
    // The other versions are sound and still replay.
    r = runCli("replay " + q(atlas) + " liver@2 kidney_left kidney_core --quiet", t.path());
    EXPECT_EQ(r.status, 0) << r.out << r.err;

    EXPECT_TRUE(snapshot(atlas, t.path()) == before) << "verify/show/replay changed the atlas";
    std::printf("[bad input] corrupt mask blob: %.1f s\n", secondsSince(t0));
}

TEST_F(AtlasReliability, MissingBlobsAreNamedByVerify) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const std::string kidney =
        parseOut(runCli("show " + q(atlas) + " kidney_left@1 --json", t.path()), "show")["blob"];
    fs::remove(atlas / "objects" / kidney.substr(0, 2) / kidney);
    Snapshot before = snapshot(atlas, t.path());

    auto r = runCli("verify " + q(atlas), t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    expectRefused(r, "problem");
    auto lines = damagedLines(r.out);
    ASSERT_EQ(lines.size(), 1u) << r.out;
    EXPECT_NE(lines[0].find("kidney_left@1"), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find(kidney), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find("missing"), std::string::npos) << lines[0];
    r = runCli("show " + q(atlas) + " kidney_left@1", t.path());
    EXPECT_EQ(r.status, 0) << r.err;
    // Its recipe still reproduces the recorded hash, but the version as stored is gone.
    r = runCli("replay " + q(atlas) + " kidney_left@1 --json --quiet", t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    expectRefused(r, "did not reproduce");
    const json rep = parseOut(r, "replay --json");
    ASSERT_EQ(rep["versions"].size(), 1u) << rep.dump(2);
    EXPECT_NE(rep["versions"][0].value("error", "").find("is missing"), std::string::npos)
        << rep.dump(2);
    EXPECT_TRUE(snapshot(atlas, t.path()) == before);

    // A source blob: verify names the source; commands that need its voxels fail cleanly.
    const json info = parseOut(runCli("info " + q(atlas) + " --json", t.path()), "info");
    std::string rgbBlob;
    for (const auto& s : info["sources"])
        if (s["name"] == "rgb") rgbBlob = s.value("blob", "");
    ASSERT_EQ(rgbBlob.size(), 64u) << info.dump(2);
    fs::remove(atlas / "objects" / rgbBlob.substr(0, 2) / rgbBlob);
    before = snapshot(atlas, t.path());
    r = runCli("verify " + q(atlas), t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    lines = damagedLines(r.out);
    ASSERT_EQ(lines.size(), 2u) << r.out;
    EXPECT_NE(r.out.find("source 'rgb': blob " + rgbBlob + " is missing"), std::string::npos)
        << r.out;
    const fs::path recipe = writeJson(t / "liver.json", recipeVariant("liver", 7));
    r = runCli("commit " + q(atlas) + " --recipe " + q(recipe) + " --name liver --quiet", t.path());
    expectRefused(r, rgbBlob.substr(0, 12));
    r = runCli("replay " + q(atlas) + " liver@2 --quiet", t.path());
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    expectRefused(r, "did not reproduce");
    EXPECT_TRUE(snapshot(atlas, t.path()) == before) << "a failed command changed the atlas";
    std::printf("[bad input] missing blobs: %.1f s\n", secondsSince(t0));
}

TEST_F(AtlasReliability, TruncatedCatalogGivesOneClearError) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const fs::path db = atlas / "atlas.db";
    ASSERT_FALSE(fs::exists(atlas / "atlas.db-wal") && fs::file_size(atlas / "atlas.db-wal") > 0)
        << "the catalog was left with a WAL; truncating atlas.db alone would not damage it";
    const fs::path recipe = writeJson(t / "liver.json", recipeVariant("liver", 7));
    const std::vector<std::string> commands = {
        "verify " + q(atlas),
        "ls " + q(atlas),
        "log " + q(atlas),
        "log " + q(atlas) + " liver",
        "show " + q(atlas) + " liver",
        "info " + q(atlas),
        "commit " + q(atlas) + " --recipe " + q(recipe) + " --name liver --quiet",
        "rm " + q(atlas) + " liver",
        "replay " + q(atlas) + " --quiet",
        "gc " + q(atlas),
    };
    // Half of it, then only part of its header, then nothing at all.
    const auto full = fs::file_size(db);
    for (const uintmax_t size : {full / 2, uintmax_t(100), uintmax_t(0)}) {
        fs::resize_file(db, size);
        const std::string bytes = test::readFile(db);
        const auto objects = objectFiles(atlas);
        for (const std::string& c : commands) {
            SCOPED_TRACE("atlas.db cut to " + std::to_string(bytes.size()) + " bytes: " + c);
            const auto r = runCli(c, t.path());
            expectRefused(r, "atlas");
            EXPECT_EQ(test::readFile(db), bytes) << "the damaged catalog was written to";
            EXPECT_EQ(objectFiles(atlas), objects);
        }
    }
    std::printf("[bad input] truncated catalog, %zu commands x 3 cuts: %.1f s\n", commands.size(),
                secondsSince(t0));
}

TEST_F(AtlasReliability, RecipesThatCannotRunChangeNothing) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const Snapshot before = snapshot(atlas, t.path());
    const json base = recipeVariant("liver", 9);
    struct Case {
        std::string label;
        json patch;  // merged into the base recipe
        int status;
        std::string mentions;
    };
    const auto entry = [](const char* name, int v) { return json{{"name", name}, {"version", v}}; };
    const std::vector<Case> cases = {
        {"unknown source", {{"source", {{"name", "nope"}}}}, 1, "no source 'nope'"},
        {"wrong source hash", {{"source", {{"hash", std::string(64, 'a')}}}}, 1, "content hash"},
        {"logical op on an unknown entry",
         {{"logical", {{{"op", "subtract"}, {"entry", entry("ghost", 1)}}}}}, 1, "no entry 'ghost'"},
        {"logical op on an unknown version",
         {{"logical", {{{"op", "union"}, {"entry", entry("kidney_left", 7)}}}}}, 1,
         "entry 'kidney_left' has no version 7"},
        {"region inside an unknown entry", {{"region", {{"inside", entry("ghost", 1)}}}}, 1,
         "no entry 'ghost'"},
        {"region inside an unknown version", {{"region", {{"inside", entry("liver", 3)}}}}, 1,
         "entry 'liver' has no version 3"},
        {"region inside a tombstone", {{"region", {{"inside", entry("kidney_right", 2)}}}}, 1,
         "kidney_right@2"},
        {"unknown field (schema)", {{"colour", "red"}}, 1, "colour"},
        {"wrong type (schema)", {{"morphology", {{{"op", "open"}, {"radius", "one"}}}}}, 1, "radius"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.label);
        json recipe = base;
        if (c.patch.contains("region")) recipe.erase("region");  // box or inside, not both
        recipe.merge_patch(c.patch);
        const fs::path p = writeJson(t / "bad.recipe.json", recipe);
        const auto r = runCli("commit " + q(atlas) + " --recipe " + q(p) +
                                  " --name liver -m 'must not land' --quiet",
                              t.path());
        EXPECT_EQ(r.status, c.status) << r.err;
        expectRefused(r, c.mentions);
        if (c.label.find("schema") != std::string::npos) {
            // The schema's own message, at the path of the offending value.
            EXPECT_NE(r.err.find("bad.recipe.json"), std::string::npos) << r.err;
            EXPECT_NE(r.err.find(c.label.find("unknown") != std::string::npos
                                     ? "could not be validated"
                                     : "type"),
                      std::string::npos)
                << r.err;
        }
        EXPECT_TRUE(snapshot(atlas, t.path()) == before) << "a refused commit changed the atlas";
    }
    // Not JSON at all, and no file.
    test::writeFile(t / "cut.json", base.dump().substr(0, 40));
    auto r = runCli("commit " + q(atlas) + " --recipe " + q(t / "cut.json") + " --name liver", t.path());
    EXPECT_EQ(r.status, 1);
    expectRefused(r, "not valid JSON");
    r = runCli("commit " + q(atlas) + " --recipe " + q(t / "none.json") + " --name liver", t.path());
    expectRefused(r, "none.json");
    EXPECT_TRUE(snapshot(atlas, t.path()) == before);
    std::printf("[bad input] %zu bad recipes: %.1f s\n", cases.size() + 2, secondsSince(t0));
}

TEST_F(AtlasReliability, InvalidNamesAndOntologyIdsAreRefusedBeforeAnyWork) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const Snapshot before = snapshot(atlas, t.path());
    const fs::path good = writeJson(t / "good.json", recipeVariant("liver", 9));
    // A recipe that would fail once run: a refusal that names the metadata instead shows that
    // the metadata was checked before any segmentation work.
    json unrunnable = recipeVariant("liver", 9);
    unrunnable["source"]["name"] = "nope";
    const fs::path bad = writeJson(t / "unrunnable.json", unrunnable);
    const std::string a = q(atlas);
    struct Case {
        std::string args, mentions;
    };
    const std::vector<Case> cases = {
        {"commit " + a + " --recipe " + q(good) + " --name 'bad name!'", "bad name!"},
        {"commit " + a + " --recipe " + q(bad) + " --name 'bad name!'", "bad name!"},
        {"commit " + a + " --recipe " + q(good) + " --name liver@2", "liver@2"},
        {"commit " + a + " --recipe " + q(good) + " --name liver --ontology 'not an id'", "[ontology]"},
        {"commit " + a + " --recipe " + q(bad) + " --name liver --ontology 'FMA 7203'", "PREFIX:ID"},
        {"commit " + a + " --recipe " + q(bad) + " --name liver --tag 'bad tag'", "[tags]"},
        {"group " + a + " 'bad group!'", "bad group!"},
        {"group " + a + " organs --ontology ':7203'", "[ontology]"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.args);
        const auto r = runCli(c.args + " --quiet", t.path());
        EXPECT_TRUE(r.status == 1 || r.status == 2) << r.status << " " << r.err;
        expectRefused(r, c.mentions);
        EXPECT_EQ(r.err.find("no source"), std::string::npos) << "the recipe ran first: " << r.err;
        EXPECT_TRUE(snapshot(atlas, t.path()) == before) << "a refused commit changed the atlas";
    }
    std::printf("[bad input] %zu invalid names/ontology ids: %.1f s\n", cases.size(),
                secondsSince(t0));
}

TEST_F(AtlasReliability, ExpectVersionOnDeletedEntryAndRemovingUnknownEntries) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = populatedAtlas(t / "atlas");
    const Snapshot before = snapshot(atlas, t.path());
    const fs::path recipe = writeJson(t / "kidney.json", recipeVariant("kidney_right", 3));
    const std::string commit = "commit " + q(atlas) + " --recipe " + q(recipe) + " --name kidney_right";
    struct Case {
        std::string args;
        int status;
        std::string mentions;
    };
    const std::vector<Case> cases = {
        // kidney_right: version 1, deleted by the tombstone version 2.
        {commit + " --expect-version 0", 4, "entry 'kidney_right' is at version 2, not the expected 0"},
        {commit + " --expect-version 1", 4, "entry 'kidney_right' is at version 2, not the expected 1"},
        {commit + " --expect-version 5", 4, "entry 'kidney_right' is at version 2, not the expected 5"},
        {"rm " + q(atlas) + " kidney_right", 1, "already deleted"},
        {"rm " + q(atlas) + " kidney_right --expect-version 2", 1, "already deleted"},
        {"rm " + q(atlas) + " kidney_right --expect-version 1", 4, "not the expected 1"},
        {"rm " + q(atlas) + " ghost", 1, "'ghost' does not exist"},
        {"rm " + q(atlas) + " ghost --expect-version 0", 1, "'ghost' does not exist"},
        {"rm " + q(atlas) + " liver --expect-version 1", 4, "entry 'liver' is at version 2, not the expected 1"},
        {"show " + q(atlas) + " ghost", 1, "no entry 'ghost'"},
        {"show " + q(atlas) + " liver@3", 1, "has no version 3"},
        {"log " + q(atlas) + " ghost", 1, "no entry 'ghost'"},
        {commit + " --expect-version -1", 2, "expect-version"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.args);
        const auto r = runCli(c.args + " --quiet", t.path());
        EXPECT_EQ(r.status, c.status) << r.err;
        expectRefused(r, c.mentions);
        EXPECT_TRUE(snapshot(atlas, t.path()) == before) << "a refused command changed the atlas";
    }
    // The conflicts were about the version, not the entry being deleted: on top of the tombstone
    // the entry is recorded again.
    const auto r = runCli(commit + " --expect-version 2 --json --quiet", t.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(parseOut(r, "commit")["version"], 3);
    std::printf("[bad input] %zu refused version/entry commands: %.1f s\n", cases.size(),
                secondsSince(t0));
}

// ---------------------------------------------------------------------------------------------
// 4. Replay determinism.

TEST_F(AtlasReliability, ReplayIsTheSameForOneAndTwoThreads) {
    const auto t0 = Clock::now();
    test::TempDir t;
    const fs::path atlas = phantomAtlas(t / "atlas");
    std::map<std::string, std::string> committed;  // entry -> mask hash
    for (const auto& f : fs::directory_iterator(recipeDir())) {
        const std::string file = f.path().filename().string();
        const auto dot = file.find(".recipe.json");
        if (dot == std::string::npos) continue;
        const std::string name = file.substr(0, dot);
        const auto r = runCli("commit " + q(atlas) + " --recipe " + q(f.path()) + " --name " + name +
                                  " --json --quiet",
                              t.path());
        ASSERT_EQ(r.status, 0) << name << ": " << r.err;
        committed[name] = parseOut(r, "commit")["maskHash"];
    }
    ASSERT_EQ(committed.size(), 16u);  // 15 on the RGB, vertebra_ct on the CT
    std::map<std::string, std::string> recomputed[2];
    for (int threads : {1, 2}) {
        const auto tr = Clock::now();
        const auto r = runCli("replay " + q(atlas) + " --threads " + std::to_string(threads) +
                                  " --json --quiet",
                              t.path());
        ASSERT_EQ(r.status, 0) << r.out << r.err;
        const json doc = parseOut(r, "replay");
        EXPECT_EQ(doc["matched"], 16);
        EXPECT_EQ(doc["mismatched"], 0);
        ASSERT_EQ(doc["versions"].size(), 16u);
        for (const auto& v : doc["versions"]) {
            const std::string name = v["entry"];
            EXPECT_TRUE(v["matched"].get<bool>()) << name;
            EXPECT_EQ(v["recordedHash"], committed[name]) << name;
            EXPECT_EQ(v["recomputedHash"], committed[name]) << name;
            recomputed[threads - 1][name] = v["recomputedHash"];
        }
        std::printf("[replay] 16 versions with --threads %d: %.1f s\n", threads, secondsSince(tr));
    }
    EXPECT_EQ(recomputed[0], recomputed[1]);
    std::printf("[replay] commit 16 + replay twice: %.1f s\n", secondsSince(t0));
}

}  // namespace
}  // namespace cryoatlas
