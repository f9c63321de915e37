// An atlas on disk: a directory with atlas.db (the SQLite catalog, WAL mode) and objects/ (the
// content-addressed blobs). This class owns the write rules of DESIGN.md section 4: blobs are made
// durable before the catalog transaction that references them commits, rows are only appended,
// and each change appends an event to the log. It knows nothing of file formats: callers write a
// blob's bytes to a temp path and hand it over.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>


#include "atlas/core/mask.h"
#include "atlas/core/mask_stats.h"
#include "store/blob_store.h"
#include "store/entry_query.h"
#include "store/entry_record.h"
#include "store/source_record.h"
#include "store/verify.h"

namespace cryoatlas::store {

class Database;

struct EventRecord {
    int64_t id = 0;
    std::string time, author, kind, subject;
    nlohmann::json payload;
};

/// What a curator asks to record. Metadata left unset is inherited from the entry's previous
/// version; `expectVersion` is optimistic concurrency: the newest version the curator saw (0: the
/// entry must not exist yet), and the commit fails with ConflictError if someone got there first.
struct CommitRequest {
    std::string entry;
    std::string message;
    std::optional<std::string> ontology, partOf;
    std::optional<std::vector<std::string>> tags;
    std::optional<int64_t> expectVersion;
    // Mask versions only:
    std::string source;                    ///< the source the mask was made from
    nlohmann::json recipe;                 ///< the canonical recipe
    std::vector<VersionRef> dependencies;  ///< entries the recipe uses, at pinned versions
};

/// Checks what a request states by itself, before any atlas is touched: the name, message,
/// ontology id, part-of parent and tags against schema/entry.schema.json, and an entry part of
/// itself. Callers with slow work before their commit (running a recipe) call it first; the
/// commit checks again. Throws InputError or UsageError.
void validateRequest(const CommitRequest& request, VersionKind kind);

class Atlas {
public:
    /// Creates a new atlas at `dir` (which must not exist, or be empty). Throws UsageError if it
    /// holds anything.
    static Atlas create(const std::filesystem::path& dir);
    /// Opens an existing atlas; throws NotFoundError when `dir` is not one, VerificationError when
    /// its schema version is unknown or its catalog is damaged.
    static Atlas open(const std::filesystem::path& dir);
    /// Opens an existing atlas for reading only: the catalog is never written (no migration, no
    /// journal change), so reads work on a full disk and never wait for a writer; every write
    /// method throws. UsageError when the catalog needs a migration first.
    static Atlas openReadOnly(const std::filesystem::path& dir);
    /// What commands that only read use: openReadOnly, except that a catalog of an older schema
    /// version is first migrated by a read-write open (logged, as any open did before).
    static Atlas openForReading(const std::filesystem::path& dir);
    bool readOnly() const;

    Atlas(Atlas&&) noexcept;
    Atlas& operator=(Atlas&&) noexcept;
    ~Atlas();

    const std::filesystem::path& dir() const { return mDir; }
    const BlobStore& blobs() const { return *mBlobs; }
    int schemaVersion() const;

    /// Stores a new source. `writeBlob(path, record)` must write the voxel blob to the given temp
    /// path; it runs only after the name was checked free, and may complete the record with what
    /// is known only once the voxels have passed (a streamed source's content hash). It returns
    /// the SHA-256 of the bytes it wrote when it computed it as it wrote them (so that the blob
    /// is not read back), or "" to have the file hashed. The source row and an "ingest" event
    /// commit in one transaction. Throws ConflictError when the name exists.
    using BlobWriter = std::function<std::string(const std::filesystem::path&, SourceRecord&)>;
    SourceRecord addSource(SourceRecord record, const BlobWriter& writeBlob);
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
    /// The newest event's id (0 for none).
    int64_t lastEventId() const;

    // Entries (store/atlas_entries.cpp). Every commit appends one version in one transaction,
    // with its event; the mask's blob is written before, and adopted inside, that transaction.

    /// Records a mask version: writes the mask as a sparse OpenVDB grid blob (in the source's
    /// index space), its content hash and statistics. The mask must be on the source's grid.
    /// Throws InputError (metadata that breaks schema/entry.schema.json, a mask on another grid),
    /// NotFoundError (unknown source, dependency or part-of parent), ConflictError.
    VersionRecord commitMask(const CommitRequest& request, const Mask& mask);
    /// Gives the rows of the mask to commit to `sink`, in order, and may complete the request
    /// (the recipe's fits are known only once it runs).
    using MaskRowsProducer = std::function<void(const MaskRowsSink& sink, CommitRequest& request)>;
    /// commitMask for a mask never held whole (a recipe run by slabs): `produce` is called once,
    /// after the request's own checks, and its rows are written to the blob leaf by leaf, hashed
    /// and counted as they pass. UsageError unless it gives every row of the source's grid once,
    /// in order. As commitMask otherwise; nothing is recorded when produce throws.
    VersionRecord commitMaskRows(CommitRequest request, const MaskRowsProducer& produce);
    /// Records a group version: a part-of node without a mask.
    VersionRecord commitGroup(const CommitRequest& request);
    /// Deletes an entry by appending a tombstone version; earlier versions stay.
    VersionRecord removeEntry(const CommitRequest& request);
    /// One version with its recipe (ref.version 0: the newest). NotFoundError listing what exists.
    VersionRecord version(const VersionRef& ref) const;
    /// All versions of an entry, oldest first (without recipes).
    std::vector<VersionRecord> history(const std::string& entry) const;
    /// All versions of all entries in commit order (without recipes).
    std::vector<VersionRecord> allVersions() const;
    /// Loads a mask version's mask on its source's grid (geometry included). Throws
    /// VerificationError when the blob is missing, damaged or does not hash to the recorded mask.
    Mask loadMask(const VersionRecord& version) const;
    /// The same check without the whole mask: the blob's rows are decoded and hashed 64 slices
    /// at a time (a mask of the full-resolution Visible Human is 1.6 GB). Throws as loadMask.
    void checkMaskBlob(const VersionRecord& version) const;
    // The stored sparse grid of a mask version: store/version_grid.h (this header names no
    // OpenVDB type, so that the commands that only read the catalog link no grid code).

    // Queries (store/entry_query.cpp).

    /// The newest version of each matching entry, by name (without recipes).
    std::vector<VersionRecord> query(const EntryQuery& query) const;
    /// An event id (digits) or a UTC time (YYYY-MM-DD[THH:MM[:SS[.fff]]][Z]) as the id of the last
    /// event at or before it (0 when the atlas is younger). UsageError for anything else.
    int64_t resolveAsOf(const std::string& text) const;

    // Integrity (store/verify.cpp).

    /// Checks everything; never throws for damage it can describe (it lands in problems).
    VerifyReport verify() const;
    /// Removes unreferenced blobs and abandoned temp files, holding the write lock so that no
    /// commit adopts a blob meanwhile.
    GcReport gc();

private:
    enum class OpenMode { ReadWrite, ReadOnly, ReadOnlyAfterMigrating };
    static Atlas open(const std::filesystem::path& dir, OpenMode mode);
    Atlas(std::filesystem::path dir, std::unique_ptr<Database> db);
    int64_t appendEvent(const std::string& kind, const std::string& subject,
                        const nlohmann::json& payload);
    SourceRecord readSource(int64_t id) const;
    void migrate();
    /// A mask's blob written to a temp file, with its hash and stats: what a commit adopts.
    struct PreparedMask {
        TempBlob blob;
        std::string hash;
        MaskStats stats;
    };
    VersionRecord appendVersion(const CommitRequest& request, VersionKind kind,
                                std::optional<PreparedMask> mask);
    std::optional<VersionRecord> newestVersion(const std::string& entry) const;

    std::filesystem::path mDir;
    std::unique_ptr<Database> mDb;
    std::unique_ptr<BlobStore> mBlobs;
};

/// The author recorded for changes: $CRYOATLAS_AUTHOR, else $USER, else "unknown".
std::string currentAuthor();
/// UTC now as ISO 8601 with milliseconds, "2026-12-12T13:14:59.123Z".
std::string utcNow();

}  // namespace cryoatlas::store
