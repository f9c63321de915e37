// Reading entry versions from the catalog: one version, an entry's history, all versions. These
// touch no blob, so that the commands that only read the catalog (ls, log, show) link no grid code
// (atlas_masks.cpp reads the masks).
#include "atlas/core/error.h"
#include "store/atlas.h"
#include "store/sqlite.h"
#include "store/version_rows.h"

namespace cryoatlas::store {

std::optional<VersionRecord> Atlas::newestVersion(const std::string& entry) const {
    auto st = mDb->prepare(std::string("SELECT ") + rows::kVersionColumns + rows::kVersionJoin +
                           "WHERE e.name = ?1 ORDER BY v.version DESC LIMIT 1");
    st.bind(1, entry);
    if (!st.step()) return std::nullopt;
    std::vector<VersionRecord> one{rows::versionFromRow(st, false)};
    rows::attachTags(*mDb, one);
    return one.front();
}

VersionRecord Atlas::version(const VersionRef& ref) const {
    std::string sql = std::string("SELECT ") + rows::kVersionColumns + ", v.recipe" +
                      rows::kVersionJoin + "WHERE e.name = ?1 ";
    sql += ref.version > 0 ? "AND v.version = ?2" : "ORDER BY v.version DESC LIMIT 1";
    auto st = mDb->prepare(sql);
    st.bind(1, ref.entry);
    if (ref.version > 0) st.bind(2, ref.version);
    if (st.step()) {
        std::vector<VersionRecord> one{rows::versionFromRow(st, true)};
        rows::attachTags(*mDb, one);
        return one.front();
    }
    auto n = mDb->prepare("SELECT MAX(v.version) FROM versions v JOIN entries e ON e.id = "
                          "v.entry_id WHERE e.name = ?1");
    n.bind(1, ref.entry);
    if (n.step() && !n.columnIsNull(0))
        throw NotFoundError("entry '" + ref.entry + "' has no version " +
                            std::to_string(ref.version) + " (versions 1.." +
                            std::to_string(n.columnInt(0)) + ")");
    throw NotFoundError("no entry '" + ref.entry + "' in atlas " + mDir.string() +
                        "; 'cryoatlas ls " + mDir.string() + "' lists the entries");
}

std::vector<VersionRecord> Atlas::history(const std::string& entry) const {
    auto st = mDb->prepare(std::string("SELECT ") + rows::kVersionColumns + rows::kVersionJoin +
                           "WHERE e.name = ?1 ORDER BY v.version");
    st.bind(1, entry);
    std::vector<VersionRecord> out;
    while (st.step()) out.push_back(rows::versionFromRow(st, false));
    if (out.empty()) version({entry, 0});  // throws the helpful NotFoundError
    rows::attachTags(*mDb, out);
    return out;
}

std::vector<VersionRecord> Atlas::allVersions() const {
    auto st = mDb->prepare(std::string("SELECT ") + rows::kVersionColumns + rows::kVersionJoin +
                           "ORDER BY v.id");
    std::vector<VersionRecord> out;
    while (st.step()) out.push_back(rows::versionFromRow(st, false));
    rows::attachTags(*mDb, out);
    return out;
}

}  // namespace cryoatlas::store
