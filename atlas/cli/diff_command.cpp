// cryoatlas diff ATLAS A B: what changed between two versions (of one entry, or of two): the
// recipe as a list of JSON-pointer changes, the metadata, and the voxels added and removed.
#include <bit>

#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "segment/recipe.h"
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
        const store::Atlas atlas = store::Atlas::open(o->atlas);
        const store::VersionRecord a = atlas.version(store::parseVersionRef(o->a));
        const store::VersionRecord b = atlas.version(store::parseVersionRef(o->b));
        std::string text = "diff " + a.ref() + " -> " + b.ref() + "\n";
        nlohmann::json doc = {{"from", a.ref()}, {"to", b.ref()}};

        // Both recipes in the current format, so a format-1 version and its format-2 successor
        // differ only where their steps do.
        auto canonical = [](const store::VersionRecord& v) {
            return v.recipe.is_null()
                       ? nlohmann::json()
                       : segment::toJson(segment::recipeFromJson(v.recipe, "recipe of " + v.ref()));
        };
        const nlohmann::json ra = canonical(a), rb = canonical(b);
        const nlohmann::json patch = nlohmann::json::diff(ra, rb);
        doc["recipe"] = patch;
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
        auto meta = [&](const char* field, const std::string& x, const std::string& y) {
            if (x == y) return;
            doc["metadata"][field] = {x, y};
            text += std::string("  ") + field + ": " + (x.empty() ? "(none)" : x) + " -> " +
                    (y.empty() ? "(none)" : y) + "\n";
        };
        auto join = [](const std::vector<std::string>& t) {
            std::string s;
            for (const auto& x : t) s += (s.empty() ? "" : ",") + x;
            return s;
        };
        meta("kind", versionKindName(a.kind), versionKindName(b.kind));
        meta("ontology", a.metadata.ontology, b.metadata.ontology);
        meta("partOf", a.metadata.partOf, b.metadata.partOf);
        meta("tags", join(a.metadata.tags), join(b.metadata.tags));

        if (a.kind == store::VersionKind::Mask && b.kind == store::VersionKind::Mask) {
            const Mask ma = atlas.loadMask(a), mb = atlas.loadMask(b);
            if (ma.dims() != mb.dims())
                throw UsageError(a.ref() + " and " + b.ref() +
                                 " lie on different grids; their voxels cannot be compared");
            int64_t added = 0, removed = 0, kept = 0;
            for (int64_t i = 0; i < ma.wordCount(); ++i) {
                added += std::popcount(mb.words()[i] & ~ma.words()[i]);
                removed += std::popcount(ma.words()[i] & ~mb.words()[i]);
                kept += std::popcount(ma.words()[i] & mb.words()[i]);
            }
            doc["voxels"] = {{"added", added}, {"removed", removed}, {"unchanged", kept}};
            text += "  voxels: +" + std::to_string(added) + " -" + std::to_string(removed) + " (" +
                    std::to_string(kept) + " unchanged)" +
                    (a.maskHash == b.maskHash ? ", identical masks" : "") + "\n";
        }
        ctx.result(doc, text.substr(0, text.size() - 1));
    });
}

}  // namespace cryoatlas::cli
