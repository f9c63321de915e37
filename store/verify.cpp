#include "store/verify.h"

#include <map>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "schema/catalog_schema.h"
#include "store/atlas.h"
#include "store/sqlite.h"

namespace cryoatlas::store {

namespace fs = std::filesystem;

VerifyReport Atlas::verify() const {
    VerifyReport r;
    auto guard = [&](const std::string& part, const auto& check) {
        try {
            check();
        } catch (const std::exception& e) {
            r.problems.push_back(part + ": " + e.what());
        }
    };
    ReadTransaction snapshot(*mDb);
    guard("catalog", [&] {
        r.schemaVersion = schemaVersion();
        if (r.schemaVersion != schema::kCatalogVersion)
            r.problems.push_back("catalog: schema version " + std::to_string(r.schemaVersion) +
                                 ", expected " + std::to_string(schema::kCatalogVersion));
        auto ic = mDb->prepare("PRAGMA integrity_check");
        while (ic.step())
            if (const std::string m = ic.columnText(0); m != "ok")
                r.problems.push_back("catalog: integrity: " + m);
        auto fk = mDb->prepare("PRAGMA foreign_key_check");
        while (fk.step())
            r.problems.push_back("catalog: row " + std::to_string(fk.columnInt(1)) + " of " +
                                 fk.columnText(0) + " references a missing row of " +
                                 fk.columnText(2));
        auto ev = mDb->prepare("SELECT COUNT(*) FROM events");
        ev.step();
        r.events = ev.columnInt(0);
    });

    std::set<std::string> referenced;
    auto checkBlob = [&](const std::string& owner, const std::string& hash) {
        referenced.insert(hash);
        const fs::path p = mBlobs->pathOf(hash);
        if (!fs::exists(p)) {
            r.problems.push_back(owner + ": blob " + hash + " is missing");
            return false;
        }
        const std::string actual = hashFile(p);
        ++r.blobsChecked;
        r.bytesChecked += int64_t(fs::file_size(p));
        if (actual != hash) {
            r.problems.push_back(owner + ": blob " + hash.substr(0, 12) +
                                 "... is damaged (its bytes hash to " + actual.substr(0, 12) +
                                 "...)");
            return false;
        }
        return true;
    };

    guard("sources", [&] {
        for (const SourceRecord& s : sources()) {
            ++r.sources;
            checkBlob("source '" + s.name + "'", s.blob);
        }
    });

    guard("entries", [&] {
        std::map<std::string, int64_t> newest;
        std::map<std::pair<std::string, int64_t>, const VersionRecord*> byRef;
        const std::vector<VersionRecord> all = allVersions();
        for (const VersionRecord& v : all) {
            byRef[{v.entry, v.version}] = &v;
            const std::string who = "entry version " + v.ref();
            ++r.versions;
            int64_t& n = newest[v.entry];
            if (v.version != n + 1)
                r.problems.push_back(who + ": follows version " + std::to_string(n) +
                                     " (versions must count up from 1)");
            const std::optional<int64_t> expectParent =
                v.version > 1 ? std::optional<int64_t>(v.version - 1) : std::nullopt;
            if (v.parentVersion != expectParent)
                r.problems.push_back(who + ": records parent version " +
                                     (v.parentVersion ? std::to_string(*v.parentVersion) : "none"));
            n = v.version;
            if (v.kind != VersionKind::Mask) continue;
            for (const VersionRef& d : v.dependencies) {
                const auto it = byRef.find({d.entry, d.version});
                if (it == byRef.end())
                    r.problems.push_back(who + ": depends on " + formatVersionRef(d) +
                                         ", which was not committed before it");
                else if (it->second->kind != VersionKind::Mask)
                    r.problems.push_back(who + ": depends on " + formatVersionRef(d) +
                                         ", which has no mask");
            }
            if (v.source.empty()) {
                r.problems.push_back(who + ": its source is missing from the catalog");
                continue;
            }
            if (!checkBlob(who, v.blob)) continue;
            try {
                const Mask m = loadMask(v);
                if (m.count() != v.stats.voxels)
                    r.problems.push_back(who + ": the catalog records " +
                                         std::to_string(v.stats.voxels) + " voxels, its mask has " +
                                         std::to_string(m.count()));
            } catch (const std::exception& e) {
                r.problems.push_back(e.what());
            }
            auto rc = mDb->prepare("SELECT recipe FROM versions WHERE id = ?1");
            rc.bind(1, v.id);
            if (!rc.step() || !nlohmann::json::accept(rc.columnText(0)))
                r.problems.push_back(who + ": its recipe is not valid JSON");
        }
        r.entries = int64_t(newest.size());
    });

    guard("objects", [&] {
        std::vector<std::string> strays;
        for (const std::string& h : mBlobs->list(&strays))
            if (!referenced.count(h)) r.unreferencedBlobs.push_back(h);
        for (const std::string& s : strays)
            r.problems.push_back("objects: " + s + " is not a blob (its name is not its hash)");
        r.abandonedTemps = int64_t(mBlobs->abandonedTemps().size());
    });
    return r;
}

GcReport Atlas::gc() {
    GcReport g;
    Transaction tx(*mDb);  // no commit can adopt a blob while we decide what is unreferenced
    std::set<std::string> referenced;
    for (const char* sql : {"SELECT blob FROM sources", "SELECT blob FROM versions WHERE blob IS NOT NULL"}) {
        auto st = mDb->prepare(sql);
        while (st.step()) referenced.insert(st.columnText(0));
    }
    for (const std::string& h : mBlobs->list()) {
        if (referenced.count(h)) {
            ++g.blobsKept;
            continue;
        }
        std::error_code ec;
        g.bytesRemoved += int64_t(fs::file_size(mBlobs->pathOf(h), ec));
        mBlobs->remove(h);
        ++g.blobsRemoved;
    }
    for (const fs::path& t : mBlobs->abandonedTemps()) {
        std::error_code ec;
        if (fs::remove(t, ec)) ++g.tempsRemoved;
    }
    if (g.blobsRemoved || g.tempsRemoved)
        appendEvent("gc", mDir.filename().string(),
                    {{"blobsRemoved", g.blobsRemoved},
                     {"bytesRemoved", g.bytesRemoved},
                     {"tempsRemoved", g.tempsRemoved}});
    tx.commit();
    return g;
}

}  // namespace cryoatlas::store
