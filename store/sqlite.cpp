#include "store/sqlite.h"

#include <sqlite3.h>

#include <cerrno>
#include <cstdio>

#include "atlas/core/error.h"

namespace cryoatlas::store {

namespace {

/// `file` as an SQLite URI that opens it immutable (no locks, no -wal or -shm).
std::string immutableUri(const std::filesystem::path& file) {
    std::string uri = "file:";
    for (const char c : file.string()) {
        if (c == '%' || c == '?' || c == '#') {
            char hex[4];
            std::snprintf(hex, sizeof hex, "%%%02X", unsigned(static_cast<unsigned char>(c)));
            uri += hex;
        } else {
            uri += c;
        }
    }
    return uri + "?immutable=1";
}

/// True when the catalog's write-ahead log is absent or empty: the main file then holds every
/// committed transaction and no checkpoint can be writing to it.
bool walIsEmpty(const std::filesystem::path& file) {
    std::error_code ec;
    const auto wal = std::filesystem::path(file.string() + "-wal");
    return !std::filesystem::exists(wal, ec) || std::filesystem::file_size(wal, ec) == 0;
}

bool isIoFailure(int code) {
    const int primary = code & 0xff;
    return primary == SQLITE_IOERR || primary == SQLITE_FULL || primary == SQLITE_CANTOPEN ||
           primary == SQLITE_READONLY;
}

}  // namespace

Database::Database(const std::filesystem::path& file, Mode mode)
    : mFile(file), mReadOnly(mode == Mode::ReadOnly) {
    open(mode, false);
    // A reader of a WAL catalog still writes SQLite's shared-memory index (the -shm file), which
    // fails on a full disk ("disk I/O error"). When nothing is in the log, the main file alone is
    // the whole catalog, and an immutable open reads it without touching anything else.
    if (mReadOnly) {
        const int rc = sqlite3_exec(mDb, "SELECT count(*) FROM sqlite_master;", nullptr, nullptr, nullptr);
        if (rc != SQLITE_OK && isIoFailure(sqlite3_extended_errcode(mDb)) && walIsEmpty(file)) {
            sqlite3_close(mDb);
            mDb = nullptr;
            open(mode, true);
        }
    }
}

void Database::open(Mode mode, bool immutable) {
    const int flags = (mReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE) |
                      (mode == Mode::Create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_NOMUTEX |
                      (immutable ? SQLITE_OPEN_URI : 0);
    const std::string name = immutable ? immutableUri(mFile) : mFile.string();
    if (sqlite3_open_v2(name.c_str(), &mDb, flags, nullptr) != SQLITE_OK) {
        const std::string msg = mDb ? sqlite3_errmsg(mDb) : "out of memory";
        sqlite3_close(mDb);
        mDb = nullptr;
        throw IoError("cannot open atlas catalog " + mFile.string() + ": " + msg);
    }
    sqlite3_busy_timeout(mDb, 10000);
    try {
        exec(mReadOnly ? "PRAGMA foreign_keys = ON;"
                       : "PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;");
    } catch (...) {
        sqlite3_close(mDb);
        mDb = nullptr;
        throw;
    }
}

Database::~Database() { sqlite3_close(mDb); }

void Database::fail(const std::string& what) const {
    const int code = sqlite3_extended_errcode(mDb);
    std::string msg = "atlas catalog " + mFile.string() + ": " + what + ": " + sqlite3_errmsg(mDb);
    if ((code & 0xff) == SQLITE_FULL || sqlite3_system_errno(mDb) == ENOSPC)
        msg += " (no space left on device)";
    if (code == SQLITE_CONSTRAINT_UNIQUE || code == SQLITE_CONSTRAINT_PRIMARYKEY)
        throw ConflictError(msg);
    if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB) throw VerificationError(msg);
    throw IoError(msg);
}

void Database::exec(std::string_view sql) {
    const std::string s(sql);
    char* err = nullptr;
    if (sqlite3_exec(mDb, s.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
        sqlite3_free(err);
        fail("statement failed");
    }
}

Statement Database::prepare(std::string_view sql) { return Statement(*this, sql); }

int64_t Database::lastInsertId() const { return sqlite3_last_insert_rowid(mDb); }

Statement::Statement(Database& db, std::string_view sql) : mDb(&db) {
    if (sqlite3_prepare_v2(db.mDb, sql.data(), int(sql.size()), &mStmt, nullptr) != SQLITE_OK)
        db.fail("cannot prepare statement");
}

Statement::~Statement() { sqlite3_finalize(mStmt); }

Statement::Statement(Statement&& other) noexcept : mDb(other.mDb), mStmt(other.mStmt) {
    other.mStmt = nullptr;
}

Statement& Statement::bind(int index, int64_t value) {
    if (sqlite3_bind_int64(mStmt, index, value) != SQLITE_OK) mDb->fail("bind failed");
    return *this;
}

Statement& Statement::bind(int index, double value) {
    if (sqlite3_bind_double(mStmt, index, value) != SQLITE_OK) mDb->fail("bind failed");
    return *this;
}

Statement& Statement::bind(int index, std::string_view value) {
    if (sqlite3_bind_text(mStmt, index, value.data(), int(value.size()), SQLITE_TRANSIENT) !=
        SQLITE_OK)
        mDb->fail("bind failed");
    return *this;
}

bool Statement::step() {
    const int rc = sqlite3_step(mStmt);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    mDb->fail("statement failed");
}

void Statement::run() {
    while (step()) {
    }
}

int64_t Statement::columnInt(int col) const { return sqlite3_column_int64(mStmt, col); }

double Statement::columnDouble(int col) const { return sqlite3_column_double(mStmt, col); }

std::string Statement::columnText(int col) const {
    const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(mStmt, col));
    return t ? std::string(t, size_t(sqlite3_column_bytes(mStmt, col))) : std::string();
}

bool Statement::columnIsNull(int col) const {
    return sqlite3_column_type(mStmt, col) == SQLITE_NULL;
}

Transaction::Transaction(Database& db) : mDb(db) {
    if (mDb.readOnly())
        throw UsageError("atlas catalog " + mDb.file().string() +
                         " is open for reading only; nothing is written");
    mDb.exec("BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
    if (!mDone) {
        try {
            mDb.exec("ROLLBACK");
        } catch (...) {
            // Rolling back a failed transaction can itself fail (e.g. SQLite already rolled
            // back); the catalog is unchanged either way.
        }
    }
}

ReadTransaction::ReadTransaction(Database& db) : mDb(db) { mDb.exec("BEGIN DEFERRED"); }

ReadTransaction::~ReadTransaction() {
    try {
        mDb.exec("COMMIT");
    } catch (...) {
        // Ending a read-only transaction cannot lose anything.
    }
}

void Transaction::commit() {
    mDb.exec("COMMIT");
    mDone = true;
}

}  // namespace cryoatlas::store
