// An atlas on disk: a directory with atlas.db (the SQLite catalog, WAL mode) and objects/ (the
// content-addressed blobs). This class owns the write rules of DESIGN.md section 4: blobs are made
// durable before the catalog transaction that references them commits, rows are only appended,
// and each change appends an event to the log. It knows nothing of file formats: callers write a
// blob's bytes to a temp path and hand it over.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "store/blob_store.h"
#include "store/source_record.h"

namespace cryoatlas::store {

class Database;

struct EventRecord {
    int64_t id = 0;
    std::string time, author, kind, subject;
    nlohmann::json payload;
};

class Atlas {
public:
    /// Creates a new atlas at `dir` (which must not exist, or be empty). Throws UsageError if it
    /// holds anything.
    static Atlas create(const std::filesystem::path& dir);
    /// Opens an existing atlas; throws NotFoundError when `dir` is not one, VerificationError when
    /// its schema version is unknown or its catalog is damaged.
    static Atlas open(const std::filesystem::path& dir);

    Atlas(Atlas&&) noexcept;
    Atlas& operator=(Atlas&&) noexcept;
    ~Atlas();

    const std::filesystem::path& dir() const { return mDir; }
    const BlobStore& blobs() const { return *mBlobs; }
    int schemaVersion() const;

    /// Stores a new source. `writeBlob(path)` must write the voxel blob to the given temp path;
    /// it runs only after the name was checked free. The source row and an "ingest" event commit
    /// in one transaction. Throws ConflictError when the name exists.
    SourceRecord addSource(SourceRecord record,
                           const std::function<void(const std::filesystem::path&)>& writeBlob);
    /// Records a registration of `moving` to `fixed`; the moving source's world transform becomes
    /// fixed's world transform composed with fixedFromMoving.
    SourceRecord addRegistration(const std::string& moving, const std::string& fixed,
                                 const std::string& model, const glm::dmat4& fixedFromMoving,
                                 double rmsMm, const nlohmann::json& landmarks);
    /// All sources in ingest order.
    std::vector<SourceRecord> sources() const;
    /// True when a source of that name exists.
    bool hasSource(const std::string& name) const;
    /// One source by name; NotFoundError listing the known names when absent.
    SourceRecord source(const std::string& name) const;
    /// The event log, oldest first.
    std::vector<EventRecord> events() const;

private:
    Atlas(std::filesystem::path dir, std::unique_ptr<Database> db);
    int64_t appendEvent(const std::string& kind, const std::string& subject,
                        const nlohmann::json& payload);
    SourceRecord readSource(int64_t id) const;

    std::filesystem::path mDir;
    std::unique_ptr<Database> mDb;
    std::unique_ptr<BlobStore> mBlobs;
};

/// The author recorded for changes: $CRYOATLAS_AUTHOR, else $USER, else "unknown".
std::string currentAuthor();
/// UTC now as ISO 8601 with milliseconds, "2026-12-12T13:14:59.123Z".
std::string utcNow();

}  // namespace cryoatlas::store
