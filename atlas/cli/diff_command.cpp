// cryoatlas diff ATLAS A B: what changed between two versions (of one entry, or of two): the
// recipe as a list of JSON-pointer changes, the metadata, and the voxels added and removed.
#include "atlas/app/version_diff.h"
#include "atlas/cli/context.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace {

std::string brief(const nlohmann::json& j) {
    std::string s = j.dump();
    return s.size() > 72 ? s.substr(0, 69) + "..." : s;
}

nlohmann::json at(const nlohmann::json& doc, const std::string& pointer) {
    try {
        return doc.at(nlohmann::json::json_pointer(pointer));
    } catch (const nlohmann::json::exception&) {
        return nullptr;
    }
}

/// A change inside a numeric array (a polygon vertex, a box corner, a seed) is shown as the
/// whole array: strip trailing index segments.
std::string arrayPrefix(std::string path) {
    for (;;) {
        const size_t slash = path.rfind('/');
        if (slash == std::string::npos || slash + 1 == path.size()) return path;
        const std::string last = path.substr(slash + 1);
        if (last.find_first_not_of("0123456789") != std::string::npos) return path;
        path = path.substr(0, slash);
    }
}

}  // namespace

void addDiffCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, a, b;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("diff", "compare two entry versions: recipe, metadata, voxels");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("from", o->a, "NAME@V (the older)")->required();
    cmd->add_option("to", o->b, "NAME@V (the newer)")->required();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        const app::VersionDiff d =
            app::diffVersions(atlas, store::parseVersionRef(o->a), store::parseVersionRef(o->b));
        const nlohmann::json& ra = d.fromRecipe;
        const nlohmann::json& rb = d.toRecipe;
        const nlohmann::json& patch = d.recipePatch;
        std::string text = "diff " + d.from.ref() + " -> " + d.to.ref() + "\n";
        text += patch.empty() ? "  recipe: unchanged\n" : "  recipe:\n";
        // A refit changes every number of an ellipsoid; one line per refitted ellipsoid says it.
        std::string lastRefit;
        for (const auto& op : patch) {
            const std::string path = op.at("path").get<std::string>();
            const std::string kind = op.at("op").get<std::string>();
            if (const size_t e = path.find("/ellipsoid/"); e != std::string::npos) {
                const std::string prefix = path.substr(0, e + 10);
                if (prefix != lastRefit) text += "    refit " + prefix + "\n";
                lastRefit = prefix;
                continue;
            }
            const std::string shown = kind == "replace" ? arrayPrefix(path) : path;
            if (shown != path) {
                if (shown == lastRefit) continue;
                lastRefit = shown;
                text += "    replace " + shown + ": " + brief(at(ra, shown)) + " -> " +
                        brief(at(rb, shown)) + "\n";
                continue;
            }
            std::string line = "    " + kind + " " + (path.empty() ? "/" : path);
            if (kind == "replace")
                line += ": " + brief(at(ra, path)) + " -> " + brief(op.at("value"));
            else if (kind == "add")
                line += ": " + brief(op.at("value"));
            text += line + "\n";
        }
        for (const auto& m : d.metadata)
            text += "  " + m.field + ": " + (m.from.empty() ? "(none)" : m.from) + " -> " +
                    (m.to.empty() ? "(none)" : m.to) + "\n";
        if (d.voxels)
            text += "  voxels: +" + std::to_string(d.voxels->added) + " -" +
                    std::to_string(d.voxels->removed) + " (" + std::to_string(d.voxels->unchanged) +
                    " unchanged)" + (d.from.maskHash == d.to.maskHash ? ", identical masks" : "") +
                    "\n";
        ctx.result(app::toJson(d), text.substr(0, text.size() - 1));
    });
}

}  // namespace cryoatlas::cli
