// One version of an atlas entry as the catalog records it. An entry is a name; each commit appends
// an immutable version: a mask (with the recipe that made it, the source it was made from, the
// entries it depends on at pinned versions, the mask's content hash, its blob and statistics), a
// group (a node of the part-of hierarchy without a mask, such as "digestive-system") or a
// tombstone (the entry was deleted; history stays). Each version also carries the entry's
// metadata at that version, so any past state of the atlas can be queried.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/core/mask_stats.h"

namespace cryoatlas::store {

enum class VersionKind { Mask, Group, Tombstone };
const char* versionKindName(VersionKind kind);
/// "mask", "group" or "tombstone"; InputError otherwise.
VersionKind parseVersionKind(const std::string& text);

/// NAME (the newest version, version = 0) or NAME@V.
struct VersionRef {
    std::string entry;
    int64_t version = 0;
    bool operator==(const VersionRef&) const = default;
};
/// Parses "liver" or "liver@3"; UsageError naming the text otherwise.
VersionRef parseVersionRef(const std::string& text);
std::string formatVersionRef(const VersionRef& ref);

struct EntryMetadata {
    std::string ontology;  ///< "FMA:7203", or empty
    std::string partOf;    ///< the entry or group this one is part of, or empty
    std::vector<std::string> tags;
};

struct VersionRecord {
    int64_t id = 0;  ///< catalog row; increases with every commit, so it orders dependencies
    std::string entry;
    int64_t version = 0;
    VersionKind kind = VersionKind::Mask;
    std::optional<int64_t> parentVersion;  ///< the version this one follows (none for 1)
    std::string source;                    ///< mask versions: the source's name
    /// Mask versions: the canonical recipe. Left null by queries that list many versions (ls,
    /// log), which do not read recipes; Atlas::version() fills it.
    nlohmann::json recipe;
    std::vector<VersionRef> dependencies;  ///< entries the recipe uses, at pinned versions
    std::string maskHash, blob;            ///< mask versions
    MaskStats stats;
    EntryMetadata metadata;
    std::string author, createdAt, message;
    int64_t eventId = 0;

    std::string ref() const { return entry + "@" + std::to_string(version); }
};

/// The record as JSON (what `show --json` prints; recipe included when loaded).
nlohmann::json versionToJson(const VersionRecord& v);

}  // namespace cryoatlas::store
