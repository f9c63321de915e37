#include "store/version_rows.h"

#include <unordered_map>

#include "atlas/core/error.h"

namespace cryoatlas::store::rows {

VersionRecord versionFromRow(const Statement& st, bool withRecipe) {
    VersionRecord v;
    v.id = st.columnInt(0);
    v.entry = st.columnText(1);
    try {
        v.version = st.columnInt(2);
        v.kind = parseVersionKind(st.columnText(3));
        if (!st.columnIsNull(4)) v.parentVersion = st.columnInt(4);
        v.source = st.columnText(5);
        for (const auto& d : nlohmann::json::parse(st.columnText(6)))
            v.dependencies.push_back({d.at("name").get<std::string>(), d.at("version").get<int64_t>()});
        v.maskHash = st.columnText(7);
        v.blob = st.columnText(8);
        v.stats.voxels = st.columnInt(9);
        v.stats.volumeMm3 = st.columnDouble(10);
        v.stats.empty = v.stats.voxels == 0;
        if (!st.columnIsNull(11)) {
            const auto b = nlohmann::json::parse(st.columnText(11));
            for (int a = 0; a < 3; ++a) {
                v.stats.minVoxel[a] = b.at(0).at(a).get<int64_t>();
                v.stats.maxVoxel[a] = b.at(1).at(a).get<int64_t>();
            }
            v.stats.minMm = {st.columnDouble(12), st.columnDouble(13), st.columnDouble(14)};
            v.stats.maxMm = {st.columnDouble(15), st.columnDouble(16), st.columnDouble(17)};
        }
        v.metadata.ontology = st.columnText(18);
        v.metadata.partOf = st.columnText(19);
        v.author = st.columnText(20);
        v.createdAt = st.columnText(21);
        v.message = st.columnText(22);
        v.eventId = st.columnInt(23);
        if (withRecipe && !st.columnIsNull(kRecipeColumn))
            v.recipe = nlohmann::json::parse(st.columnText(kRecipeColumn));
    } catch (const nlohmann::json::exception& e) {
        throw VerificationError("atlas catalog: version " + v.ref() + " has a damaged row: " +
                                e.what());
    } catch (const InputError& e) {
        throw VerificationError("atlas catalog: version " + v.ref() + " has a damaged row: " +
                                e.what());
    }
    return v;
}

void attachTags(Database& db, std::vector<VersionRecord>& versions) {
    std::unordered_map<int64_t, VersionRecord*> byId;
    for (auto& v : versions) byId[v.id] = &v;
    // Ids are integers from the catalog itself, so listing them inline is safe; chunks keep the
    // statement within SQLite's limits.
    constexpr size_t kChunk = 500;
    for (size_t b = 0; b < versions.size(); b += kChunk) {
        std::string sql = "SELECT version_id, tag FROM version_tags WHERE version_id IN (";
        for (size_t i = b; i < std::min(versions.size(), b + kChunk); ++i)
            sql += (i > b ? "," : "") + std::to_string(versions[i].id);
        sql += ") ORDER BY version_id, tag";
        auto st = db.prepare(sql);
        while (st.step()) byId.at(st.columnInt(0))->metadata.tags.push_back(st.columnText(1));
    }
}

}  // namespace cryoatlas::store::rows
