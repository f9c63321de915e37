#include "atlas/app/version_diff.h"

#include "atlas/core/error.h"
#include "segment/recipe.h"

namespace cryoatlas::app {

namespace {

nlohmann::json canonical(const store::VersionRecord& v) {
    return v.recipe.is_null()
               ? nlohmann::json()
               : segment::toJson(segment::recipeFromJson(v.recipe, "recipe of " + v.ref()));
}

std::string joined(const std::vector<std::string>& t) {
    std::string s;
    for (const auto& x : t) s += (s.empty() ? "" : ",") + x;
    return s;
}

}  // namespace

VersionDiff diffVersions(const store::Atlas& atlas, const store::VersionRef& ra,
                         const store::VersionRef& rb) {
    VersionDiff d;
    d.from = atlas.version(ra);
    d.to = atlas.version(rb);
    d.fromRecipe = canonical(d.from);
    d.toRecipe = canonical(d.to);
    d.recipePatch = nlohmann::json::diff(d.fromRecipe, d.toRecipe);
    auto meta = [&](const char* field, const std::string& x, const std::string& y) {
        if (x != y) d.metadata.push_back({field, x, y});
    };
    meta("kind", versionKindName(d.from.kind), versionKindName(d.to.kind));
    meta("ontology", d.from.metadata.ontology, d.to.metadata.ontology);
    meta("partOf", d.from.metadata.partOf, d.to.metadata.partOf);
    meta("tags", joined(d.from.metadata.tags), joined(d.to.metadata.tags));
    if (d.from.kind == store::VersionKind::Mask && d.to.kind == store::VersionKind::Mask) {
        const Mask ma = atlas.loadMask(d.from), mb = atlas.loadMask(d.to);
        if (ma.dims() != mb.dims())
            throw UsageError(d.from.ref() + " and " + d.to.ref() +
                             " lie on different grids; their voxels cannot be compared");
        d.voxels = compareMasks(ma, mb);
    }
    return d;
}

nlohmann::json toJson(const VersionDiff& d) {
    nlohmann::json doc = {{"from", d.from.ref()}, {"to", d.to.ref()}, {"recipe", d.recipePatch}};
    for (const auto& m : d.metadata) doc["metadata"][m.field] = {m.from, m.to};
    if (d.voxels)
        doc["voxels"] = {{"added", d.voxels->added},
                         {"removed", d.voxels->removed},
                         {"unchanged", d.voxels->unchanged}};
    return doc;
}

}  // namespace cryoatlas::app
