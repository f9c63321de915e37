// The atlas's objects/ directory: immutable, content-addressed blobs named by the SHA-256 of their
// bytes (objects/ab/abcdef...). A blob is written to a temp file under objects/tmp/, fsynced,
// then renamed into place and its directory fsynced, so a killed process leaves either nothing
// or a whole blob (at worst one nobody references yet, for gc). Writing the same bytes twice
// stores them once. A temp file is held under a shared flock(2) for as long as its writer lives,
// so gc can tell a commit in flight (locked) from the leftover of a killed one (lock released by
// the kernel) without guessing from ages.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cryoatlas::store {

/// A temp file being written by this process; removed on destruction unless adopted.
class TempBlob {
public:
    TempBlob(std::filesystem::path path, int lockFd) : mPath(std::move(path)), mFd(lockFd) {}
    TempBlob(TempBlob&& other) noexcept;
    TempBlob(const TempBlob&) = delete;
    TempBlob& operator=(const TempBlob&) = delete;
    ~TempBlob();
    const std::filesystem::path& path() const { return mPath; }

private:
    friend class BlobStore;
    std::filesystem::path mPath;
    int mFd = -1;
    bool mAdopted = false;
};

class BlobStore {
public:
    explicit BlobStore(std::filesystem::path objectsDir);

    /// Creates an empty, locked temp file under objects/tmp/ for the caller to write into (by
    /// path; writers must truncate it in place, as std::ofstream does). Throws IoError.
    TempBlob newTemp(const std::string& suffix = "") const;
    struct Adopted {
        std::string hash;
        bool created = false;  ///< false when identical bytes were already stored
    };
    /// Hashes the finished temp file, makes it durable and moves it to its content address (or
    /// drops it when that blob exists). Throws IoError on any failed write, fsync or rename.
    /// `sha256`, when given, is the hash of the bytes the caller wrote (computed as it wrote
    /// them), so that a large blob is not read back; verify checks it like any other.
    Adopted adopt(TempBlob& temp, const std::string& sha256 = "") const;
    /// Where the blob with this hash lives (whether or not it exists).
    std::filesystem::path pathOf(const std::string& hash) const;
    /// Where the blob lives, which must exist: VerificationError "<who>: its blob H is missing
    /// from DIR" otherwise (the one check every reader of a blob makes).
    std::filesystem::path existingPath(const std::string& hash, const std::string& who) const;
    bool contains(const std::string& hash) const;
    /// The hashes of all stored blobs (any order), and the names of files under objects/ that
    /// are neither blobs nor temp files (reported by verify).
    std::vector<std::string> list(std::vector<std::string>* strays = nullptr) const;
    /// Removes a blob (gc only). No error when it is absent.
    void remove(const std::string& hash) const;
    /// Temp files whose writer is gone (no process holds their lock).
    std::vector<std::filesystem::path> abandonedTemps() const;
    const std::filesystem::path& dir() const { return mDir; }
    /// objects/tmp/, created when absent: where temp blobs and scratch files go (same file
    /// system as the blobs). Throws IoError.
    std::filesystem::path tempDir() const;

private:
    std::filesystem::path mDir;
};

/// fsyncs a file or directory; throws IoError naming it.
void syncPath(const std::filesystem::path& path, bool directory);

}  // namespace cryoatlas::store
