// The atlas's objects/ directory: immutable, content-addressed blobs named by the SHA-256 of their
// bytes (objects/ab/abcdef...). A blob is written to objects/tmp/, fsynced, then renamed into
// place and its directory fsynced, so a killed process leaves either nothing or a whole blob
// (at worst one nobody references yet, for gc). Writing the same bytes twice stores them once.
#pragma once

#include <filesystem>
#include <string>

namespace cryoatlas::store {

class BlobStore {
public:
    explicit BlobStore(std::filesystem::path objectsDir);

    /// A fresh path under objects/tmp/ for the caller to write a blob into.
    std::filesystem::path tempPath(const std::string& suffix = "") const;
    struct Adopted {
        std::string hash;
        bool created = false;  ///< false when identical bytes were already stored
    };
    /// Hashes the finished temp file, makes it durable and moves it to its content address (or
    /// drops it when that blob exists). Throws IoError on any failed write, fsync or rename.
    Adopted adopt(const std::filesystem::path& tempFile) const;
    /// Where the blob with this hash lives (whether or not it exists).
    std::filesystem::path pathOf(const std::string& hash) const;
    bool contains(const std::string& hash) const;
    /// Removes a blob (gc only). No error when it is absent.
    void remove(const std::string& hash) const;
    const std::filesystem::path& dir() const { return mDir; }

private:
    std::filesystem::path mDir;
};

/// fsyncs a file or directory; throws IoError naming it.
void syncPath(const std::filesystem::path& path, bool directory);

}  // namespace cryoatlas::store
