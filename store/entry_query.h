// Which entries a teacher or curator means: the newest version of every entry as of an event
// (the present by default), filtered by a name glob, tags, an ontology id, a part-of subtree and
// a world-space box. Everything but the subtree is one SQL statement over the catalog's indexes;
// the subtree is a closure over the part-of links of those same versions, so a group and all
// that lies under it, however deep, comes back.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace cryoatlas::store {

struct WorldBox {
    glm::dvec3 min{0.0}, max{0.0};  ///< mm
};

struct EntryQuery {
    std::string nameGlob;           ///< shell glob (*, ?, [..]); empty matches all
    std::vector<std::string> tags;  ///< every tag must be present
    std::string ontology;           ///< exact id, such as FMA:7203
    std::string under;              ///< this entry or group and everything part of it
    std::optional<WorldBox> overlaps;  ///< mask bounds that meet this box (mm)
    std::optional<int64_t> asOfEvent;  ///< the state after this event (default: now)
    bool includeDeleted = false;       ///< also list entries whose newest version is a tombstone
};

/// Parses "1,2,3,4,5,6" (min x,y,z then max x,y,z, mm) into a box; UsageError otherwise.
WorldBox parseWorldBox(const std::string& text);

}  // namespace cryoatlas::store
