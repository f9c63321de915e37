#include "atlas/app/selection.h"

#include <set>

#include "atlas/core/error.h"

namespace cryoatlas::app {

namespace {

std::string str(const nlohmann::json& j, const std::string& field, const std::string& what) {
    if (!j.is_string()) throw InputError(what + ": " + field + " must be a string", field);
    return j.get<std::string>();
}

}  // namespace

Selection selectionFromJson(const nlohmann::json& j, const std::string& what) {
    if (!j.is_object()) throw InputError(what + ": a selection is an object {\"entries\", \"query\"}");
    Selection s;
    for (const auto& [key, value] : j.items())
        if (key != "entries" && key != "query")
            throw InputError(what + ": '" + key + "' is not a selection field (valid: entries, query)",
                             key);
    if (j.contains("entries")) {
        if (!j["entries"].is_array())
            throw InputError(what + ": entries must be an array of \"NAME\" or \"NAME@V\"", "entries");
        for (const auto& e : j["entries"])
            s.entries.push_back(store::parseVersionRef(str(e, "entries", what)));
    }
    if (j.contains("query")) {
        const auto& q = j["query"];
        if (!q.is_object()) throw InputError(what + ": query must be an object", "query");
        store::EntryQuery out;
        for (const auto& [key, value] : q.items()) {
            const std::string field = "query/" + key;
            if (key == "name") {
                out.nameGlob = str(value, field, what);
            } else if (key == "tags") {
                if (!value.is_array()) throw InputError(what + ": " + field + " must be an array", field);
                for (const auto& t : value) out.tags.push_back(str(t, field, what));
            } else if (key == "ontology") {
                out.ontology = str(value, field, what);
            } else if (key == "under") {
                out.under = str(value, field, what);
            } else if (key == "overlaps") {
                if (!value.is_array() || value.size() != 6)
                    throw InputError(what + ": " + field + " must be [x0, y0, z0, x1, y1, z1] in mm", field);
                std::vector<double> v;
                for (const auto& x : value) {
                    if (!x.is_number()) throw InputError(what + ": " + field + " must hold numbers", field);
                    v.push_back(x.get<double>());
                }
                store::WorldBox b{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
                for (int a = 0; a < 3; ++a)
                    if (!(b.min[a] <= b.max[a]))
                        throw InputError(what + ": " + field + ": each minimum must not exceed its maximum", field);
                out.overlaps = b;
            } else if (key == "asOf") {
                s.asOf = value.is_number_integer() ? std::to_string(value.get<int64_t>())
                                                   : str(value, field, what);
            } else if (key == "deleted") {
                if (!value.is_boolean()) throw InputError(what + ": " + field + " must be true or false", field);
                out.includeDeleted = value.get<bool>();
            } else {
                throw InputError(what + ": '" + key + "' is not a query field (valid: name, tags, "
                                 "ontology, under, overlaps, asOf, deleted)",
                                 field);
            }
        }
        s.query = out;
    }
    return s;
}

nlohmann::json toJson(const Selection& s) {
    nlohmann::json j = nlohmann::json::object();
    if (!s.entries.empty()) {
        j["entries"] = nlohmann::json::array();
        for (const auto& r : s.entries) j["entries"].push_back(store::formatVersionRef(r));
    }
    if (s.query) {
        const store::EntryQuery& q = *s.query;
        nlohmann::json k = nlohmann::json::object();
        if (!q.nameGlob.empty()) k["name"] = q.nameGlob;
        if (!q.tags.empty()) k["tags"] = q.tags;
        if (!q.ontology.empty()) k["ontology"] = q.ontology;
        if (!q.under.empty()) k["under"] = q.under;
        if (q.overlaps)
            k["overlaps"] = {q.overlaps->min.x, q.overlaps->min.y, q.overlaps->min.z,
                             q.overlaps->max.x, q.overlaps->max.y, q.overlaps->max.z};
        if (!s.asOf.empty()) k["asOf"] = s.asOf;
        if (q.includeDeleted) k["deleted"] = true;
        j["query"] = k;
    }
    return j;
}

std::vector<store::VersionRecord> resolveSelection(const store::Atlas& atlas, const Selection& s,
                                                   SelectionUse use, bool withRecipes) {
    std::vector<store::VersionRecord> out;
    std::set<std::pair<std::string, int64_t>> seen;
    auto add = [&](store::VersionRecord v) {
        if (seen.insert({v.entry, v.version}).second) out.push_back(std::move(v));
    };
    for (const store::VersionRef& ref : s.entries) {
        store::VersionRecord v = atlas.version(ref);
        if (use == SelectionUse::Masks && v.kind == store::VersionKind::Group)
            throw InputError("'" + ref.entry + "' is a group (a part-of node without a mask); "
                             "select what is part of it instead",
                             "under", ref.entry);
        if (use == SelectionUse::Masks && v.kind == store::VersionKind::Tombstone)
            throw InputError("'" + store::formatVersionRef(ref) + "' is deleted (" + v.ref() +
                                 " is a tombstone); name an earlier version, such as " + ref.entry +
                                 "@" + std::to_string(std::max<int64_t>(1, v.version - 1)),
                             "entries");
        if (!withRecipes) v.recipe = nullptr;
        add(std::move(v));
    }
    if (s.query) {
        store::EntryQuery q = *s.query;
        if (!s.asOf.empty()) q.asOfEvent = atlas.resolveAsOf(s.asOf);
        for (store::VersionRecord& head : atlas.query(q)) {
            if (use == SelectionUse::Masks && head.kind != store::VersionKind::Mask) continue;
            add(withRecipes ? atlas.version({head.entry, head.version}) : std::move(head));
        }
    }
    return out;
}

}  // namespace cryoatlas::app
