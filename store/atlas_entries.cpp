// Committing entry versions (reading them: atlas_versions.cpp; their masks: atlas_masks.cpp). A commit does the slow work first and outside the lock
// (hashing the mask, building its sparse grid, writing the blob to a locked temp file), then, in
// one BEGIN IMMEDIATE transaction: checks the expected version, inherits and validates the
// metadata, checks dependencies and the part-of parent, adopts the blob and appends the version,
// its tags and its event. A process killed anywhere leaves either no trace, an abandoned temp
// file, or an unreferenced blob; never a row without its blob.
#include <algorithm>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/mask_stats.h"
#include "atlas/core/json_schema.h"
#include "atlas/core/mask_grid.h"
#include "schema/json_schemas.h"
#include "store/atlas.h"
#include "store/sqlite.h"
#include "store/version_rows.h"

namespace cryoatlas::store {

namespace {

nlohmann::json metadataDocument(const std::string& name, VersionKind kind,
                                const std::string& message, const std::optional<std::string>& ontology,
                                const std::optional<std::string>& partOf,
                                const std::vector<std::string>& tags) {
    nlohmann::json doc = {{"name", name}, {"kind", versionKindName(kind)}, {"message", message},
                          {"tags", tags}};
    if (ontology && !ontology->empty()) doc["ontology"] = *ontology;
    if (partOf && !partOf->empty()) doc["partOf"] = *partOf;
    return doc;
}

std::string dimsText(const Dims& d) {
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::map<std::string, std::string> maskBlobMetadata(const std::string& maskHash, const Dims& dims) {
    return {{"cryoatlas.maskHash", maskHash}, {"cryoatlas.dims", dimsText(dims)}};
}

}  // namespace

VersionRecord Atlas::commitMask(const CommitRequest& request, const Mask& mask) {
    // Whatever the request states itself is checked before any work.
    validateRequest(request, VersionKind::Mask);
    const SourceRecord src = source(request.source);
    if (mask.dims() != src.dims)
        throw InputError("entry '" + request.entry + "': the mask is " + dimsText(mask.dims()) +
                         " but source '" + src.name + "' is " + dimsText(src.dims));
    Mask onSource = mask;
    onSource.geometry() = src.geometry;
    const std::string hash = hashMask(onSource);
    PreparedMask prepared{mBlobs->newTemp(".vdb.zst"), hash, maskStats(onSource)};
    writeMaskGrid(*gridFromMask(onSource), prepared.blob.path(), maskBlobMetadata(hash, src.dims));
    return appendVersion(request, VersionKind::Mask, std::move(prepared));
}

VersionRecord Atlas::commitMaskRows(CommitRequest request, const MaskRowsProducer& produce) {
    validateRequest(request, VersionKind::Mask);
    const SourceRecord src = source(request.source);
    MaskGridBuilder grid(src.dims, src.geometry);
    MaskStatsBuilder stats;
    Sha256 hash;
    hash.update(maskHashHeader(src.dims));
    produce(
        [&](const Mask& rows, int64_t z0) {
            grid.add(rows, z0);  // UsageError for rows out of order or of another x, y
            hash.update(rows.words(), size_t(rows.wordCount()) * sizeof(uint64_t));
            stats.add(rows, z0);
        },
        request);
    const openvdb::MaskGrid::Ptr g = grid.finish();  // UsageError unless every row came
    validateRequest(request, VersionKind::Mask);
    if (request.source != src.name)
        throw UsageError("a commit by rows cannot change its source from '" + src.name + "'");
    PreparedMask prepared{mBlobs->newTemp(".vdb.zst"), hash.hex(), stats.finish(src.geometry)};
    writeMaskGrid(*g, prepared.blob.path(), maskBlobMetadata(prepared.hash, src.dims));
    return appendVersion(request, VersionKind::Mask, std::move(prepared));
}

VersionRecord Atlas::commitGroup(const CommitRequest& request) {
    return appendVersion(request, VersionKind::Group, std::nullopt);
}

VersionRecord Atlas::removeEntry(const CommitRequest& request) {
    return appendVersion(request, VersionKind::Tombstone, std::nullopt);
}

void validateRequest(const CommitRequest& rq, VersionKind kind) {
    const std::string what = "entry '" + rq.entry + "'";
    validateJson(metadataDocument(rq.entry, kind, rq.message, rq.ontology, rq.partOf,
                                  rq.tags.value_or(std::vector<std::string>{})),
                 schema::entrySchema(), what);
    if (rq.partOf && *rq.partOf == rq.entry)
        throw UsageError(what + " cannot be part of itself");
}

VersionRecord Atlas::appendVersion(const CommitRequest& rq, VersionKind kind,
                                   std::optional<PreparedMask> mask) {
    const std::string what = "entry '" + rq.entry + "'";
    // Whatever the request states itself is checked before any work.
    validateRequest(rq, kind);

    const std::string maskHash = mask ? mask->hash : std::string();
    const MaskStats stats = mask ? mask->stats : MaskStats{};
    SourceRecord src;
    if (kind == VersionKind::Mask) src = source(rq.source);

    Transaction tx(*mDb);
    const std::optional<VersionRecord> prev = newestVersion(rq.entry);
    const int64_t newest = prev ? prev->version : 0;
    if (rq.expectVersion && *rq.expectVersion != newest)
        throw ConflictError(
            what + " is at version " + std::to_string(newest) + ", not the expected " +
                std::to_string(*rq.expectVersion) +
                (newest > *rq.expectVersion ? ": someone committed since; review its log and "
                                              "retry expecting version " + std::to_string(newest)
                                            : ""),
            "expectVersion");
    if (kind == VersionKind::Tombstone && (!prev || prev->kind == VersionKind::Tombstone))
        throw NotFoundError(what + (prev ? " is already deleted" : " does not exist") +
                            " in atlas " + mDir.string());

    EntryMetadata meta = prev ? prev->metadata : EntryMetadata{};
    if (rq.ontology) meta.ontology = *rq.ontology;
    if (rq.partOf) meta.partOf = *rq.partOf;
    if (rq.tags) {
        meta.tags = *rq.tags;
        std::sort(meta.tags.begin(), meta.tags.end());
    }

    if (kind != VersionKind::Tombstone && rq.partOf && !rq.partOf->empty()) {
        // The parent must exist, and following part-of links from it must not lead back here.
        std::string at = *rq.partOf;
        for (int depth = 0;; ++depth) {
            const auto p = newestVersion(at);
            if (!p || p->kind == VersionKind::Tombstone) {
                if (at == *rq.partOf)
                    throw NotFoundError(what + ": its part-of parent '" + at +
                                        "' is not an entry of the atlas; create it with "
                                        "'cryoatlas group ATLAS " + at + "'");
                break;
            }
            if (p->metadata.partOf.empty()) break;
            if (p->metadata.partOf == rq.entry || depth > 100000)
                throw UsageError(what + " cannot be part of '" + *rq.partOf + "': '" +
                                 *rq.partOf + "' is already (part of) part of '" + rq.entry + "'");
            at = p->metadata.partOf;
        }
    }

    nlohmann::json deps = nlohmann::json::array();
    for (const VersionRef& d : rq.dependencies) {
        const auto st = version(d);  // NotFoundError names what exists
        if (st.kind != VersionKind::Mask)
            throw InputError(what + ": the recipe uses " + st.ref() + ", which is a " +
                             versionKindName(st.kind) + " and has no mask");
        deps.push_back({{"name", d.entry}, {"version", st.version}});
    }

    int64_t entryId = 0;
    {
        auto st = mDb->prepare("SELECT id FROM entries WHERE name = ?1");
        st.bind(1, rq.entry);
        if (st.step()) entryId = st.columnInt(0);
    }
    std::string blob;
    if (mask) blob = mBlobs->adopt(mask->blob).hash;

    nlohmann::json payload = {{"version", newest + 1}, {"kind", versionKindName(kind)}};
    if (kind == VersionKind::Mask) payload["maskHash"] = maskHash;
    const char* eventKind = kind == VersionKind::Mask    ? "commit"
                            : kind == VersionKind::Group ? "group"
                                                         : "delete";
    const int64_t event = appendEvent(eventKind, rq.entry, payload);
    const std::string now = utcNow();
    if (entryId == 0) {
        mDb->prepare("INSERT INTO entries (name, created_at, event_id) VALUES (?1, ?2, ?3)")
            .bind(1, rq.entry)
            .bind(2, now)
            .bind(3, event)
            .run();
        entryId = mDb->lastInsertId();
    }

    auto ins = mDb->prepare(
        "INSERT INTO versions (entry_id, version, kind, parent_version, source_id, recipe, "
        "dependencies, mask_hash, blob, voxels, volume_mm3, bounds_voxel, min_x, min_y, min_z, "
        "max_x, max_y, max_z, ontology, part_of, author, created_at, message, event_id) VALUES "
        "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, "
        "?20, ?21, ?22, ?23, ?24)");
    ins.bind(1, entryId).bind(2, newest + 1).bind(3, std::string_view(versionKindName(kind)));
    if (prev) ins.bind(4, prev->version);
    if (kind == VersionKind::Mask) {
        ins.bind(5, src.id).bind(6, rq.recipe.dump()).bind(8, maskHash).bind(9, blob);
        if (!stats.empty) {
            ins.bind(12, nlohmann::json{stats.minVoxel, stats.maxVoxel}.dump());
            for (int a = 0; a < 3; ++a) {
                ins.bind(13 + a, stats.minMm[a]);
                ins.bind(16 + a, stats.maxMm[a]);
            }
        }
    }
    ins.bind(7, deps.dump()).bind(10, stats.voxels).bind(11, stats.volumeMm3);
    ins.bind(19, meta.ontology).bind(20, meta.partOf).bind(21, currentAuthor()).bind(22, now);
    ins.bind(23, rq.message).bind(24, event);
    ins.run();
    const int64_t versionId = mDb->lastInsertId();
    for (const std::string& t : meta.tags) {
        Statement one = mDb->prepare("INSERT INTO version_tags (version_id, tag) VALUES (?1, ?2)");
        one.bind(1, versionId).bind(2, t).run();
    }
    tx.commit();
    return version({rq.entry, newest + 1});
}

}  // namespace cryoatlas::store
