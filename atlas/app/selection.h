// Selection: the one way every front end says which entries it means (ls, render, export and the
// HTTP API): entries named as NAME (the newest version) or NAME@V, and/or one query of the
// catalog (a name glob, tags that must all be present, an ontology id, a part-of subtree, a world
// box the mask's bounds meet, the atlas as of an event or time, deleted entries too). Named
// versions come first, in the order given, then the query's matches by name; each version comes
// once, and two versions of one entry are both kept (a teacher compares them side by side).
// JSON: {"entries": ["liver", "kidney_left@2"], "query": {"name": "kidney_*", "tags": ["organ"],
//        "ontology": "FMA:7197", "under": "urinary-system", "overlaps": [x0,y0,z0,x1,y1,z1],
//        "asOf": "12" | "2026-12-12T13:15Z", "deleted": true}}
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "store/atlas.h"

namespace cryoatlas::app {

struct Selection {
    std::vector<store::VersionRef> entries;  ///< named; version 0 = the newest
    std::optional<store::EntryQuery> query;  ///< asOfEvent resolved from asOf on use
    std::string asOf;                        ///< event id or UTC time, applied to the query

    bool empty() const { return entries.empty() && !query; }
};

/// The JSON form above; InputError naming `what` and the field for anything else.
Selection selectionFromJson(const nlohmann::json& j, const std::string& what);
nlohmann::json toJson(const Selection& s);

/// What a selection is for: masks only (render, export: groups met by a query are skipped,
/// groups and tombstones named are refused), or every kind (ls).
enum class SelectionUse { Masks, AnyKind };

/// The selected versions (with recipes when `withRecipes`). Throws NotFoundError for an unknown
/// name, version, subtree root, InputError for a named group or tombstone under Masks, UsageError
/// for a bad asOf; an empty result is not an error here.
std::vector<store::VersionRecord> resolveSelection(const store::Atlas& atlas, const Selection& s,
                                                   SelectionUse use, bool withRecipes = false);

}  // namespace cryoatlas::app
