#include "store/entry_record.h"

#include "atlas/core/error.h"
#include "atlas/core/text.h"

namespace cryoatlas::store {

const char* versionKindName(VersionKind kind) {
    switch (kind) {
        case VersionKind::Mask: return "mask";
        case VersionKind::Group: return "group";
        case VersionKind::Tombstone: return "tombstone";
    }
    return "mask";
}

VersionKind parseVersionKind(const std::string& text) {
    if (text == "mask") return VersionKind::Mask;
    if (text == "group") return VersionKind::Group;
    if (text == "tombstone") return VersionKind::Tombstone;
    throw InputError("unknown version kind '" + text + "' (valid: mask, group, tombstone)");
}

VersionRef parseVersionRef(const std::string& text) {
    VersionRef ref;
    const size_t at = text.find('@');
    ref.entry = text.substr(0, at);
    if (ref.entry.empty())
        throw UsageError("'" + text + "' names no entry (expected NAME or NAME@VERSION)");
    if (at == std::string::npos) return ref;
    const std::string v = text.substr(at + 1);
    try {
        ref.version = text::parseInt(v, "version", 1);
    } catch (const Error&) {
        throw UsageError("'" + text + "': the version after '@' must be a whole number >= 1");
    }
    return ref;
}

std::string formatVersionRef(const VersionRef& ref) {
    return ref.version > 0 ? ref.entry + "@" + std::to_string(ref.version) : ref.entry;
}

nlohmann::json versionToJson(const VersionRecord& v) {
    nlohmann::json deps = nlohmann::json::array();
    for (const auto& d : v.dependencies) deps.push_back({{"name", d.entry}, {"version", d.version}});
    nlohmann::json j = {{"entry", v.entry},
                        {"version", v.version},
                        {"kind", versionKindName(v.kind)},
                        {"parentVersion", v.parentVersion ? nlohmann::json(*v.parentVersion)
                                                          : nlohmann::json(nullptr)},
                        {"ontology", v.metadata.ontology},
                        {"partOf", v.metadata.partOf},
                        {"tags", v.metadata.tags},
                        {"author", v.author},
                        {"time", v.createdAt},
                        {"message", v.message},
                        {"event", v.eventId}};
    if (v.kind == VersionKind::Mask) {
        j["source"] = v.source;
        j["maskHash"] = v.maskHash;
        j["blob"] = v.blob;
        j["statistics"] = toJson(v.stats);
        j["dependencies"] = deps;
        if (!v.recipe.is_null()) j["recipe"] = v.recipe;
    }
    return j;
}

}  // namespace cryoatlas::store
