// cryoatlas verify ATLAS: integrity of the catalog and of every blob it references (exit 3 on
// any damage, each named on its own line). cryoatlas gc ATLAS: removes what nothing references.
#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addVerifyCommand(CLI::App& app, Context& ctx) {
    auto dir = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("verify", "check the catalog and every blob it references");
    cmd->add_option("atlas", *dir, "atlas directory")->required();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([dir, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(*dir);
        const store::VerifyReport r = atlas.verify();
        nlohmann::json doc = {{"atlas", *dir},
                              {"ok", r.ok()},
                              {"schemaVersion", r.schemaVersion},
                              {"sources", r.sources},
                              {"entries", r.entries},
                              {"versions", r.versions},
                              {"events", r.events},
                              {"blobsChecked", r.blobsChecked},
                              {"bytesChecked", r.bytesChecked},
                              {"problems", r.problems},
                              {"unreferencedBlobs", r.unreferencedBlobs},
                              {"abandonedTemps", r.abandonedTemps}};
        std::string text;
        for (const auto& p : r.problems) text += "  damaged: " + p + "\n";
        text += "atlas " + *dir + ": schema " + std::to_string(r.schemaVersion) + ", " +
                std::to_string(r.sources) + " source(s), " + std::to_string(r.entries) +
                " entr" + (r.entries == 1 ? "y" : "ies") + ", " + std::to_string(r.versions) +
                " version(s), " + std::to_string(r.events) + " event(s); " +
                std::to_string(r.blobsChecked) + " blob(s) checked (" +
                std::to_string(r.bytesChecked) + " bytes)";
        if (!r.unreferencedBlobs.empty() || r.abandonedTemps)
            text += "\n  " + std::to_string(r.unreferencedBlobs.size()) + " unreferenced blob(s), " +
                    std::to_string(r.abandonedTemps) + " abandoned temp file(s): 'cryoatlas gc' "
                    "removes them";
        text += r.ok() ? "\n  ok" : "";
        ctx.result(doc, text);
        if (!r.ok())
            throw VerificationError("verify: atlas " + *dir + " has " +
                                    std::to_string(r.problems.size()) + " problem(s)");
    });
}

void addGcCommand(CLI::App& app, Context& ctx) {
    auto dir = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("gc", "remove blobs nothing references, and abandoned temp files");
    cmd->add_option("atlas", *dir, "atlas directory")->required();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([dir, &ctx] {
        store::Atlas atlas = store::Atlas::open(*dir);
        const store::GcReport g = atlas.gc();
        ctx.result({{"atlas", *dir},
                    {"blobsRemoved", g.blobsRemoved},
                    {"bytesRemoved", g.bytesRemoved},
                    {"tempsRemoved", g.tempsRemoved},
                    {"blobsKept", g.blobsKept}},
                   "removed " + std::to_string(g.blobsRemoved) + " blob(s) (" +
                       std::to_string(g.bytesRemoved) + " bytes) and " +
                       std::to_string(g.tempsRemoved) + " temp file(s); kept " +
                       std::to_string(g.blobsKept) + " blob(s)");
    });
}

}  // namespace cryoatlas::cli
