#include "store/blob_store.h"

#include <fcntl.h>
#include <sys/file.h>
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

TempBlob::TempBlob(TempBlob&& other) noexcept
    : mPath(std::move(other.mPath)), mFd(other.mFd), mAdopted(other.mAdopted) {
    other.mFd = -1;
    other.mAdopted = true;
}

TempBlob::~TempBlob() {
    if (!mAdopted) {
        std::error_code ec;
        fs::remove(mPath, ec);
    }
    if (mFd >= 0) ::close(mFd);  // releases the flock
}

std::filesystem::path BlobStore::tempDir() const {
    const fs::path dir = mDir / "tmp";
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
    return dir;
}

TempBlob BlobStore::newTemp(const std::string& suffix) const {
    static std::atomic<uint64_t> counter{0};
    const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    const fs::path path = mDir / "tmp" /
                          ("blob-" + std::to_string(::getpid()) + "-" + std::to_string(now) + "-" +
                           std::to_string(counter.fetch_add(1)) + suffix);
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError("cannot create " + path.string() + ": " + std::strerror(errno));
    if (::flock(fd, LOCK_SH) != 0) {
        const int err = errno;
        ::close(fd);
        fs::remove(path, ec);
        throw IoError("cannot lock " + path.string() + ": " + std::strerror(err));
    }
    return TempBlob(path, fd);
}

fs::path BlobStore::pathOf(const std::string& hash) const {
    if (hash.size() < 3) throw InputError("blob hash '" + hash + "' is too short");
    return mDir / hash.substr(0, 2) / hash;
}

bool BlobStore::contains(const std::string& hash) const { return fs::exists(pathOf(hash)); }

fs::path BlobStore::existingPath(const std::string& hash, const std::string& who) const {
    fs::path p = pathOf(hash);
    std::error_code ec;
    if (!fs::exists(p, ec))
        throw VerificationError(who + ": its blob " + hash + " is missing from " + mDir.string());
    return p;
}

BlobStore::Adopted BlobStore::adopt(TempBlob& temp, const std::string& sha256) const {
    const fs::path& tempFile = temp.path();
    Adopted a;
    a.hash = sha256.empty() ? hashFile(tempFile) : sha256;
    const fs::path target = pathOf(a.hash);
    std::error_code ec;
    if (fs::exists(target)) return a;  // the TempBlob removes the duplicate
    syncPath(tempFile, false);
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw IoError("cannot create " + target.parent_path().string() + ": " + ec.message());
    if (::rename(tempFile.c_str(), target.c_str()) != 0)
        throw IoError("cannot move blob into " + target.string() + ": " + std::strerror(errno));
    temp.mAdopted = true;
    syncPath(target.parent_path(), true);
    a.created = true;
    return a;
}

std::vector<std::string> BlobStore::list(std::vector<std::string>* strays) const {
    std::vector<std::string> out;
    std::error_code ec;
    for (const auto& sub : fs::directory_iterator(mDir, ec)) {
        const std::string name = sub.path().filename().string();
        if (name == "tmp") continue;
        if (!sub.is_directory() || name.size() != 2) {
            if (strays) strays->push_back(sub.path().string());
            continue;
        }
        for (const auto& f : fs::directory_iterator(sub.path(), ec)) {
            const std::string hash = f.path().filename().string();
            if (f.is_regular_file() && hash.size() == 64 && hash.compare(0, 2, name) == 0)
                out.push_back(hash);
            else if (strays)
                strays->push_back(f.path().string());
        }
    }
    return out;
}

std::vector<fs::path> BlobStore::abandonedTemps() const {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(mDir / "tmp", ec)) {
        const int fd = ::open(f.path().c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) continue;
        if (::flock(fd, LOCK_EX | LOCK_NB) == 0) out.push_back(f.path());
        ::close(fd);
    }
    return out;
}

void BlobStore::remove(const std::string& hash) const {
    std::error_code ec;
    fs::remove(pathOf(hash), ec);
}

}  // namespace cryoatlas::store
