// A thin RAII layer over SQLite's C API for the catalog: a connection with WAL mode and a busy
// timeout (so concurrent curators wait rather than fail), prepared statements with typed binds,
// and transactions that roll back unless committed. Every SQLite failure becomes an IoError (or a
// ConflictError for a UNIQUE violation) that names the catalog file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace cryoatlas::store {

class Statement;

class Database {
public:
    enum class Mode { ReadWrite, Create, ReadOnly };
    /// Opens the file (Create: creates it; ReadOnly: never writes, not even to switch the journal
    /// mode, so readers work beside a running writer; on a full disk, where SQLite cannot make its
    /// shared-memory index, a catalog whose log is empty is opened immutable instead); sets WAL (not
    /// ReadOnly), foreign keys and a 10 s busy timeout.
    Database(const std::filesystem::path& file, Mode mode);
    bool readOnly() const { return mReadOnly; }
    ~Database();
    Database(const Database&) = delete;
    Database& operator=(const Database&) = delete;

    /// Runs one or more statements without results.
    void exec(std::string_view sql);
    Statement prepare(std::string_view sql);
    int64_t lastInsertId() const;
    const std::filesystem::path& file() const { return mFile; }
    [[noreturn]] void fail(const std::string& what) const;

private:
    friend class Statement;
    void open(Mode mode, bool immutable);
    std::filesystem::path mFile;
    sqlite3* mDb = nullptr;
    bool mReadOnly = false;
};

class Statement {
public:
    Statement(Database& db, std::string_view sql);
    ~Statement();
    Statement(Statement&& other) noexcept;
    Statement(const Statement&) = delete;
    Statement& operator=(const Statement&) = delete;

    Statement& bind(int index, int64_t value);
    Statement& bind(int index, double value);
    Statement& bind(int index, std::string_view value);
    /// Advances; true while a row is available.
    bool step();
    /// Steps to completion (for statements without rows).
    void run();
    int64_t columnInt(int col) const;
    double columnDouble(int col) const;
    std::string columnText(int col) const;
    bool columnIsNull(int col) const;

private:
    Database* mDb;
    sqlite3_stmt* mStmt = nullptr;
};

/// BEGIN IMMEDIATE on construction (takes the write lock up front, so two writers serialise
/// instead of deadlocking), ROLLBACK on destruction unless commit() ran.
class Transaction {
public:
    explicit Transaction(Database& db);
    ~Transaction();
    void commit();

private:
    Database& mDb;
    bool mDone = false;
};

/// A read snapshot: BEGIN (deferred) on construction, so every query until destruction sees the
/// catalog as of its first read, however many commits land meanwhile (WAL readers never block).
class ReadTransaction {
public:
    explicit ReadTransaction(Database& db);
    ~ReadTransaction();

private:
    Database& mDb;
};

}  // namespace cryoatlas::store
