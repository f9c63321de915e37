// cryoatlas replay ATLAS [NAME[@V]...] [--threads N]
// Recomputes entry versions (all of them by default) from the raw sources, whose voxels are
// hashed again, and their recorded recipes, including the entries they use at their pinned
// versions, and compares each mask's hash with the recorded one. Every mismatch is reported with
// its voxel difference; any mismatch makes the exit status 3.
#include "atlas/cli/context.h"
#include "atlas/cli/replay_run.h"
#include "atlas/core/error.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addReplayCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas;
        std::vector<std::string> refs;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand(
        "replay", "recompute entry versions from the raw data and check them bit for bit");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entries", o->refs, "NAME (all its versions) or NAME@V; default: everything");
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        ctx.applyThreads();
        const store::Atlas atlas = store::Atlas::open(o->atlas);
        std::vector<store::VersionRef> targets;
        for (const auto& r : o->refs) targets.push_back(store::parseVersionRef(r));
        ReplaySummary s = replayAtlas(atlas, targets, [&](const std::string& line) {
            if (!ctx.json) ctx.info(line);
        });
        s.doc["atlas"] = o->atlas;
        ctx.result(s.doc, s.text);
        if (s.matched != s.total)
            throw VerificationError("replay: " + std::to_string(s.total - s.matched) + " of " +
                                    std::to_string(s.total) + " version(s) did not reproduce");
    });
}

}  // namespace cryoatlas::cli
