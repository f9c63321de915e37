#include "store/blob_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"

namespace cryoatlas::store {

namespace fs = std::filesystem;

void syncPath(const fs::path& path, bool directory) {
    const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
    if (fd < 0) throw IoError("cannot open " + path.string() + " to sync: " + std::strerror(errno));
    const int rc = ::fsync(fd);
    const int err = errno;
    ::close(fd);
    if (rc != 0) throw IoError("fsync of " + path.string() + " failed: " + std::strerror(err));
}

BlobStore::BlobStore(fs::path objectsDir) : mDir(std::move(objectsDir)) {}

fs::path BlobStore::tempPath(const std::string& suffix) const {
    static std::atomic<uint64_t> counter{0};
    const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    return mDir / "tmp" /
           ("blob-" + std::to_string(::getpid()) + "-" + std::to_string(now) + "-" +
            std::to_string(counter.fetch_add(1)) + suffix);
}

fs::path BlobStore::pathOf(const std::string& hash) const {
    if (hash.size() < 3) throw InputError("blob hash '" + hash + "' is too short");
    return mDir / hash.substr(0, 2) / hash;
}

bool BlobStore::contains(const std::string& hash) const { return fs::exists(pathOf(hash)); }

BlobStore::Adopted BlobStore::adopt(const fs::path& tempFile) const {
    Adopted a;
    a.hash = hashFile(tempFile);
    const fs::path target = pathOf(a.hash);
    std::error_code ec;
    if (fs::exists(target)) {
        fs::remove(tempFile, ec);
        return a;
    }
    syncPath(tempFile, false);
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw IoError("cannot create " + target.parent_path().string() + ": " + ec.message());
    if (::rename(tempFile.c_str(), target.c_str()) != 0)
        throw IoError("cannot move blob into " + target.string() + ": " + std::strerror(errno));
    syncPath(target.parent_path(), true);
    a.created = true;
    return a;
}

void BlobStore::remove(const std::string& hash) const {
    std::error_code ec;
    fs::remove(pathOf(hash), ec);
}

}  // namespace cryoatlas::store
