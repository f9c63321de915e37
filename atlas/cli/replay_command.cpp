// cryoatlas replay ATLAS [NAME[@V]...] [--threads N] [--slabs N]
// Recomputes entry versions (all of them by default) from the raw sources, whose voxels are
// hashed again, and their recorded recipes, including the entries they use at their pinned
// versions, and compares each mask's hash with the recorded one. Every mismatch is reported with
// its voxel difference; any mismatch makes the exit status 3.
#include <cstdio>

#include "atlas/app/replay.h"
#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace {

std::string outcomeLine(const store::ReplayOutcome& r) {
    char line[512];
    if (r.matched)
        std::snprintf(line, sizeof line, "  ok        %-28s %8.0f ms", r.version.ref().c_str(),
                      r.seconds * 1e3);
    else if (!r.error.empty())
        std::snprintf(line, sizeof line, "  FAILED    %-28s %s", r.version.ref().c_str(),
                      r.error.c_str());
    else
        std::snprintf(line, sizeof line,
                      "  MISMATCH  %-28s +%lld -%lld voxels (recomputed %s..., recorded %s...)",
                      r.version.ref().c_str(), static_cast<long long>(r.added),
                      static_cast<long long>(r.removed), r.recomputedHash.substr(0, 12).c_str(),
                      r.version.maskHash.substr(0, 12).c_str());
    return line;
}

}  // namespace

void addReplayCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas;
        std::vector<std::string> refs;
        int64_t slabs = 0;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand(
        "replay", "recompute entry versions from the raw data and check them bit for bit");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entries", o->refs, "NAME (all its versions) or NAME@V; default: everything");
    cmd->add_option("--slabs", o->slabs,
                    "recompute by z-slabs of N slices (sources larger than memory): the versions "
                    "no other one depends on are never held whole")
        ->check(CLI::Range(int64_t(1), int64_t(1) << 20));
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        std::vector<store::VersionRef> targets;
        for (const auto& r : o->refs) targets.push_back(store::parseVersionRef(r));
        const app::ReplaySummary s =
            app::replayAtlas(atlas, targets, ctx.execution(), [&](const store::ReplayOutcome& r) {
                if (!ctx.json) ctx.info(outcomeLine(r));
            }, o->slabs);
        nlohmann::json doc = app::toJson(s);
        doc["atlas"] = o->atlas;
        ctx.result(doc, "replayed " + std::to_string(s.total) + " version(s): " +
                            std::to_string(s.matched) + " bit-identical, " +
                            std::to_string(s.total - s.matched) + " differ");
        if (!s.allMatched())
            throw VerificationError("replay: " + std::to_string(s.total - s.matched) + " of " +
                                    std::to_string(s.total) + " version(s) did not reproduce");
    });
}

}  // namespace cryoatlas::cli
