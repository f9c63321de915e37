#include "store/atlas.h"

#include <chrono>
#include <cstdlib>
#include <ctime>

#include "atlas/core/error.h"
#include "schema/catalog_schema.h"
#include "store/sqlite.h"

namespace cryoatlas::store {

namespace fs = std::filesystem;

namespace {

constexpr const char* kCatalogFile = "atlas.db";
constexpr const char* kObjectsDir = "objects";

const char* kSourceColumns =
    "id, name, modality, voxel_type, dim_x, dim_y, dim_z, geometry, content_hash, blob, "
    "provenance, created_at";

int readSchemaVersion(Database& db) {
    try {
        auto st = db.prepare("SELECT value FROM meta WHERE key = 'schema_version'");
        if (!st.step()) throw VerificationError("atlas catalog has no schema_version");
        return std::atoi(st.columnText(0).c_str());
    } catch (const IoError& e) {
        throw VerificationError(std::string("atlas catalog is damaged: ") + e.what());
    }
}

/// Lifts the catalog from version `from` to kCatalogVersion inside the caller's transaction.
void applyMigrations(Database& db, int from) {
    const auto& steps = schema::catalogMigrations();
    for (int v = from; v < schema::kCatalogVersion; ++v) db.exec(steps.at(size_t(v - 1)));
    db.prepare("UPDATE meta SET value = ?1 WHERE key = 'schema_version'")
        .bind(1, std::to_string(schema::kCatalogVersion))
        .run();
}

}  // namespace

std::string currentAuthor() {
    for (const char* var : {"CRYOATLAS_AUTHOR", "USER", "LOGNAME"})
        if (const char* v = std::getenv(var); v && *v) return v;
    return "unknown";
}

std::string utcNow() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[40];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    char out[48];
    std::snprintf(out, sizeof out, "%s.%03dZ", buf, int(ms));
    return out;
}

Atlas::Atlas(fs::path dir, std::unique_ptr<Database> db)
    : mDir(std::move(dir)), mDb(std::move(db)),
      mBlobs(std::make_unique<BlobStore>(mDir / kObjectsDir)) {}

Atlas::Atlas(Atlas&&) noexcept = default;
Atlas& Atlas::operator=(Atlas&&) noexcept = default;
Atlas::~Atlas() = default;

Atlas Atlas::create(const fs::path& dir) {
    std::error_code ec;
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir) || !fs::is_empty(dir))
            throw UsageError("cannot create an atlas at " + dir.string() +
                             ": it exists and is not an empty directory");
    }
    fs::create_directories(dir / kObjectsDir / "tmp", ec);
    if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
    auto db = std::make_unique<Database>(dir / kCatalogFile, Database::Mode::Create);
    {
        // Version 1, then every migration: the path an old atlas takes, taken by every new one.
        Transaction tx(*db);
        db->exec(schema::catalogBaseDdl());
        db->prepare("INSERT INTO meta (key, value) VALUES ('schema_version', '1'), "
                    "('format', 'cryoatlas-atlas'), ('created_at', ?1)")
            .bind(1, utcNow())
            .run();
        applyMigrations(*db, 1);
        tx.commit();
    }
    syncPath(dir, true);
    Atlas atlas(dir, std::move(db));
    {
        Transaction tx(*atlas.mDb);
        atlas.appendEvent("init", dir.filename().string(),
                          {{"schemaVersion", schema::kCatalogVersion}});
        tx.commit();
    }
    return atlas;
}

Atlas Atlas::openReadOnly(const fs::path& dir) { return open(dir, OpenMode::ReadOnly); }

Atlas Atlas::openForReading(const fs::path& dir) { return open(dir, OpenMode::ReadOnlyAfterMigrating); }

Atlas Atlas::open(const fs::path& dir) { return open(dir, OpenMode::ReadWrite); }

Atlas Atlas::open(const fs::path& dir, OpenMode mode) {
    const bool readOnly = mode != OpenMode::ReadWrite;
    if (!fs::is_regular_file(dir / kCatalogFile) || !fs::is_directory(dir / kObjectsDir))
        throw NotFoundError(dir.string() + " is not an atlas (no atlas.db and objects/); create "
                            "one with 'cryoatlas init " + dir.string() + "'");
    // SQLite takes an empty file for a new database and writes a header into it on open; an
    // atlas whose catalog lost all its bytes is damaged, not new, and stays as it is.
    std::error_code ec;
    if (fs::file_size(dir / kCatalogFile, ec) == 0 && !ec)
        throw VerificationError("atlas catalog " + (dir / kCatalogFile).string() +
                                " is empty (0 bytes): the atlas is damaged");
    auto db = std::make_unique<Database>(
        dir / kCatalogFile, readOnly ? Database::Mode::ReadOnly : Database::Mode::ReadWrite);
    Atlas atlas(dir, std::move(db));
    const int v = atlas.schemaVersion();
    if (v < 1 || v > schema::kCatalogVersion)
        throw VerificationError("atlas " + dir.string() + " has catalog schema version " +
                                std::to_string(v) + "; this build knows versions 1.." +
                                std::to_string(schema::kCatalogVersion));
    if (v < schema::kCatalogVersion) {
        if (mode == OpenMode::ReadOnlyAfterMigrating) {
            open(dir, OpenMode::ReadWrite);  // migrates, under the catalog's write lock
            return open(dir, OpenMode::ReadOnly);
        }
        if (readOnly)
            throw UsageError("atlas " + dir.string() + " has catalog schema version " +
                             std::to_string(v) + " and needs migrating to version " +
                             std::to_string(schema::kCatalogVersion) +
                             "; open it for writing once (any command that writes, or 'cryoatlas "
                             "verify') to migrate it");
        atlas.migrate();
    }
    return atlas;
}

void Atlas::migrate() {
    Transaction tx(*mDb);
    const int from = readSchemaVersion(*mDb);  // again under the lock: another process may
                                               // have migrated it meanwhile
    if (from >= schema::kCatalogVersion) return;
    applyMigrations(*mDb, from);
    appendEvent("migrate", mDir.filename().string(),
                {{"from", from}, {"to", schema::kCatalogVersion}});
    tx.commit();
}

int Atlas::schemaVersion() const { return readSchemaVersion(*mDb); }

bool Atlas::readOnly() const { return mDb->readOnly(); }

int64_t Atlas::lastEventId() const {
    auto st = mDb->prepare("SELECT COALESCE(MAX(id), 0) FROM events");
    st.step();
    return st.columnInt(0);
}

int64_t Atlas::appendEvent(const std::string& kind, const std::string& subject,
                           const nlohmann::json& payload) {
    mDb->prepare("INSERT INTO events (time, author, kind, subject, payload) "
                 "VALUES (?1, ?2, ?3, ?4, ?5)")
        .bind(1, utcNow())
        .bind(2, currentAuthor())
        .bind(3, kind)
        .bind(4, subject)
        .bind(5, payload.dump())
        .run();
    return mDb->lastInsertId();
}

bool Atlas::hasSource(const std::string& name) const {
    auto st = mDb->prepare("SELECT 1 FROM sources WHERE name = ?1");
    st.bind(1, name);
    return st.step();
}

SourceRecord Atlas::addSource(SourceRecord record, const BlobWriter& writeBlob) {
    if (hasSource(record.name))
        throw ConflictError("source '" + record.name + "' already exists in atlas " +
                                mDir.string() + "; choose another name",
                            "name");
    TempBlob tmp = mBlobs->newTemp(".nrrd");
    const std::string written = writeBlob(tmp.path(), record);

    // Adopting under the write lock keeps gc (which holds it too) from removing the blob before
    // the row that references it commits.
    Transaction tx(*mDb);
    if (hasSource(record.name))
        throw ConflictError("source '" + record.name + "' already exists in atlas " +
                                mDir.string() + "; choose another name",
                            "name");
    record.blob = mBlobs->adopt(tmp, written).hash;
    record.createdAt = utcNow();
    const int64_t event = appendEvent(
        "ingest", record.name,
        {{"contentHash", record.contentHash}, {"blob", record.blob}, {"modality", record.modality}});
    mDb->prepare("INSERT INTO sources (name, modality, voxel_type, dim_x, dim_y, dim_z, geometry, "
                 "content_hash, blob, provenance, created_at, event_id) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)")
        .bind(1, record.name)
        .bind(2, record.modality)
        .bind(3, voxelTypeName(record.voxelType))
        .bind(4, record.dims[0])
        .bind(5, record.dims[1])
        .bind(6, record.dims[2])
        .bind(7, geometryToJson(record.geometry).dump())
        .bind(8, record.contentHash)
        .bind(9, record.blob)
        .bind(10, record.provenance.dump())
        .bind(11, record.createdAt)
        .bind(12, event)
        .run();
    const int64_t id = mDb->lastInsertId();
    tx.commit();
    return readSource(id);
}

SourceRecord Atlas::addRegistration(const std::string& moving, const std::string& fixed,
                                    const std::string& model, const glm::dmat4& fixedFromMoving,
                                    double rmsMm, const nlohmann::json& landmarks) {
    if (moving == fixed) throw UsageError("a source cannot be registered to itself ('" + moving + "')");
    Transaction tx(*mDb);
    const SourceRecord m = source(moving), f = source(fixed);
    const glm::dmat4 worldFromScanner = f.geometry.registration * fixedFromMoving;
    const int64_t event = appendEvent("register", moving,
                                      {{"to", fixed}, {"model", model}, {"rmsMm", rmsMm}});
    mDb->prepare("INSERT INTO registrations (source_id, to_source_id, model, fixed_from_moving, "
                 "world_from_scanner, rms_mm, landmarks, created_at, event_id) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)")
        .bind(1, m.id)
        .bind(2, f.id)
        .bind(3, model)
        .bind(4, matrixToJson(fixedFromMoving).dump())
        .bind(5, matrixToJson(worldFromScanner).dump())
        .bind(6, rmsMm)
        .bind(7, landmarks.dump())
        .bind(8, utcNow())
        .bind(9, event)
        .run();
    tx.commit();
    return readSource(m.id);
}

SourceRecord Atlas::readSource(int64_t id) const {
    auto st = mDb->prepare(std::string("SELECT ") + kSourceColumns + " FROM sources WHERE id = ?1");
    st.bind(1, id);
    if (!st.step()) throw NotFoundError("no source with id " + std::to_string(id));
    SourceRecord s;
    try {
        s.id = st.columnInt(0);
        s.name = st.columnText(1);
        s.modality = st.columnText(2);
        s.voxelType = parseVoxelType(st.columnText(3));
        s.dims = {st.columnInt(4), st.columnInt(5), st.columnInt(6)};
        s.geometry = geometryFromJson(nlohmann::json::parse(st.columnText(7)));
        s.contentHash = st.columnText(8);
        s.blob = st.columnText(9);
        s.provenance = nlohmann::json::parse(st.columnText(10));
        s.createdAt = st.columnText(11);
    } catch (const nlohmann::json::exception& e) {
        throw VerificationError("atlas catalog: source " + std::to_string(id) +
                                " has a damaged row: " + e.what());
    } catch (const InputError& e) {
        throw VerificationError("atlas catalog: source " + std::to_string(id) +
                                " has a damaged row: " + e.what());
    }
    auto r = mDb->prepare("SELECT s.name, r.model, r.fixed_from_moving, r.world_from_scanner, "
                          "r.rms_mm, r.landmarks, r.created_at FROM registrations r "
                          "JOIN sources s ON s.id = r.to_source_id WHERE r.source_id = ?1 "
                          "ORDER BY r.id DESC LIMIT 1");
    r.bind(1, id);
    if (r.step()) {
        RegistrationRecord reg;
        try {
            reg.toSource = r.columnText(0);
            reg.model = r.columnText(1);
            reg.fixedFromMoving = matrixFromJson(nlohmann::json::parse(r.columnText(2)));
            s.geometry.registration = matrixFromJson(nlohmann::json::parse(r.columnText(3)));
            reg.rmsMm = r.columnDouble(4);
            reg.landmarks = nlohmann::json::parse(r.columnText(5));
            reg.createdAt = r.columnText(6);
        } catch (const nlohmann::json::exception& e) {
            throw VerificationError("atlas catalog: registration of source " + s.name +
                                    " is damaged: " + e.what());
        }
        s.registration = reg;
    }
    return s;
}

std::vector<SourceRecord> Atlas::sources() const {
    std::vector<int64_t> ids;
    auto st = mDb->prepare("SELECT id FROM sources ORDER BY id");
    while (st.step()) ids.push_back(st.columnInt(0));
    std::vector<SourceRecord> out;
    for (int64_t id : ids) out.push_back(readSource(id));
    return out;
}

SourceRecord Atlas::source(const std::string& name) const {
    auto st = mDb->prepare("SELECT id FROM sources WHERE name = ?1");
    st.bind(1, name);
    if (st.step()) return readSource(st.columnInt(0));
    std::string known;
    auto all = mDb->prepare("SELECT name FROM sources ORDER BY id");
    while (all.step()) known += (known.empty() ? "" : ", ") + all.columnText(0);
    throw NotFoundError("no source '" + name + "' in atlas " + mDir.string() +
                        (known.empty() ? " (it has no sources yet)" : " (sources: " + known + ")"));
}

std::vector<EventRecord> Atlas::events() const {
    std::vector<EventRecord> out;
    auto st = mDb->prepare("SELECT id, time, author, kind, subject, payload FROM events ORDER BY id");
    while (st.step()) {
        EventRecord e;
        e.id = st.columnInt(0);
        e.time = st.columnText(1);
        e.author = st.columnText(2);
        e.kind = st.columnText(3);
        e.subject = st.columnText(4);
        e.payload = nlohmann::json::parse(st.columnText(5), nullptr, false);
        out.push_back(std::move(e));
    }
    return out;
}

}  // namespace cryoatlas::store
