#include <algorithm>
#include <cctype>
#include <unordered_map>
#include <unordered_set>

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "store/atlas.h"
#include "store/sqlite.h"
#include "store/version_rows.h"

namespace cryoatlas::store {

namespace {

/// The newest version of every entry up to event ?1.
constexpr const char* kHeads =
    "v.id IN (SELECT MAX(id) FROM versions WHERE event_id <= ?1 GROUP BY entry_id)";

/// "2026-12-12", "2026-12-12T13:15", "...:07", "...:07.5", each with an optional Z, to the
/// catalog's form "2026-12-12T13:15:07.500Z"; empty when the text is not such a time.
std::string normaliseTime(std::string t) {
    if (!t.empty() && (t.back() == 'Z' || t.back() == 'z')) t.pop_back();
    auto digits = [&](size_t at, size_t n) {
        if (at + n > t.size()) return false;
        for (size_t i = at; i < at + n; ++i)
            if (!std::isdigit(static_cast<unsigned char>(t[i]))) return false;
        return true;
    };
    if (!digits(0, 4) || t.size() < 10 || t[4] != '-' || !digits(5, 2) || t[7] != '-' ||
        !digits(8, 2))
        return {};
    std::string out = t.substr(0, 10), hh = "00", mm = "00", ss = "00", frac = "000";
    if (t.size() > 10) {
        if ((t[10] != 'T' && t[10] != ' ') || !digits(11, 2) || t.size() < 16 || t[13] != ':' ||
            !digits(14, 2))
            return {};
        hh = t.substr(11, 2);
        mm = t.substr(14, 2);
        if (t.size() > 16) {
            if (t[16] != ':' || !digits(17, 2)) return {};
            ss = t.substr(17, 2);
            if (t.size() > 19) {
                if (t[19] != '.' || t.size() == 20 || !digits(20, t.size() - 20)) return {};
                frac = (t.substr(20) + "000").substr(0, 3);
            }
        }
    }
    const int month = std::stoi(out.substr(5, 2)), day = std::stoi(out.substr(8, 2));
    if (month < 1 || month > 12 || day < 1 || day > 31 || std::stoi(hh) > 23 ||
        std::stoi(mm) > 59 || std::stoi(ss) > 60)
        return {};
    return out + "T" + hh + ":" + mm + ":" + ss + "." + frac + "Z";
}

}  // namespace

WorldBox parseWorldBox(const std::string& text) {
    std::vector<double> v;
    try {
        v = text::parseDoubles(text, 6, "overlaps");
    } catch (const Error& e) {
        throw UsageError(std::string(e.what()) + " (expected minX,minY,minZ,maxX,maxY,maxZ in mm)",
                         "overlaps");
    }
    WorldBox b{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    for (int a = 0; a < 3; ++a)
        if (b.min[a] > b.max[a])
            throw UsageError("overlaps '" + text + "': each minimum must not exceed its maximum",
                             "overlaps");
    return b;
}

int64_t Atlas::resolveAsOf(const std::string& text) const {
    const std::string t(text::trim(text));
    if (!t.empty() && std::all_of(t.begin(), t.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
        const int64_t last = lastEventId();
        int64_t id = 0;
        try {
            id = text::parseInt(t, "asOf", 1);
        } catch (const Error&) {
            id = last + 1;
        }
        if (id > last)
            throw UsageError("asOf " + t + ": the atlas's events are numbered 1.." +
                                 std::to_string(last),
                             "asOf");
        return id;
    }
    const std::string when = normaliseTime(t);
    if (when.empty())
        throw UsageError("asOf '" + text + "' is neither an event number nor a UTC time "
                         "(YYYY-MM-DD, YYYY-MM-DDTHH:MM, YYYY-MM-DDTHH:MM:SS[.fff], optional Z)",
                         "asOf");
    auto st = mDb->prepare("SELECT COALESCE(MAX(id), 0) FROM events WHERE time <= ?1");
    st.bind(1, when);
    st.step();
    return st.columnInt(0);
}

std::vector<VersionRecord> Atlas::query(const EntryQuery& q) const {
    const int64_t asOf = q.asOfEvent.value_or(INT64_MAX);
    std::string sql = std::string("SELECT ") + rows::kVersionColumns + rows::kVersionJoin +
                      "WHERE " + kHeads;
    int next = 2;
    std::vector<std::pair<int, std::string>> textBinds;
    std::vector<std::pair<int, double>> realBinds;
    if (!q.includeDeleted) sql += " AND v.kind != 'tombstone'";
    if (!q.nameGlob.empty()) {
        sql += " AND e.name GLOB ?" + std::to_string(next);
        textBinds.push_back({next++, q.nameGlob});
    }
    if (!q.ontology.empty()) {
        sql += " AND v.ontology = ?" + std::to_string(next);
        textBinds.push_back({next++, q.ontology});
    }
    for (const std::string& tag : q.tags) {
        sql += " AND EXISTS (SELECT 1 FROM version_tags t WHERE t.version_id = v.id AND t.tag = ?" +
               std::to_string(next) + ")";
        textBinds.push_back({next++, tag});
    }
    if (q.overlaps) {
        const char* axis[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
            sql += std::string(" AND v.min_") + axis[a] + " <= ?" + std::to_string(next);
            realBinds.push_back({next++, q.overlaps->max[a]});
            sql += std::string(" AND v.max_") + axis[a] + " >= ?" + std::to_string(next);
            realBinds.push_back({next++, q.overlaps->min[a]});
        }
    }
    sql += " ORDER BY e.name";
    auto st = mDb->prepare(sql);
    st.bind(1, asOf);
    for (const auto& [i, s] : textBinds) st.bind(i, s);
    for (const auto& [i, d] : realBinds) st.bind(i, d);
    std::vector<VersionRecord> out;
    while (st.step()) out.push_back(rows::versionFromRow(st, false));

    if (!q.under.empty()) {
        // Children by parent over the same state (deleted entries break no chain: a group
        // deleted with its parts still listed keeps them under their grandparent).
        std::unordered_map<std::string, std::vector<std::string>> children;
        auto links = mDb->prepare(std::string("SELECT e.name, v.part_of FROM versions v JOIN "
                                              "entries e ON e.id = v.entry_id WHERE ") + kHeads);
        links.bind(1, asOf);
        bool rootExists = false;
        while (links.step()) {
            const std::string name = links.columnText(0), parent = links.columnText(1);
            if (name == q.under) rootExists = true;
            if (!parent.empty()) children[parent].push_back(name);
        }
        if (!rootExists)
            throw NotFoundError("under '" + q.under + "': no such entry or group in atlas " +
                                    mDir.string() + (q.asOfEvent ? " at that time" : ""),
                                "under");
        std::unordered_set<std::string> inside{q.under};
        std::vector<std::string> todo{q.under};
        while (!todo.empty()) {
            const std::string n = todo.back();
            todo.pop_back();
            for (const std::string& c : children[n])
                if (inside.insert(c).second) todo.push_back(c);
        }
        std::erase_if(out, [&](const VersionRecord& v) { return !inside.count(v.entry); });
    }
    rows::attachTags(*mDb, out);
    return out;
}

}  // namespace cryoatlas::store
