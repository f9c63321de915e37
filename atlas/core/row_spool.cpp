#include "atlas/core/row_spool.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "atlas/core/error.h"

namespace cryoatlas {

RowSpool::RowSpool(const std::filesystem::path& dir) : mDir(dir) {
    if (dir.empty()) return;
    mFd = ::open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
    if (mFd < 0) {
        // File systems without O_TMPFILE: a named file, unlinked at once.
        std::string name = (dir / "spool-XXXXXX").string();
        mFd = ::mkostemp(name.data(), O_CLOEXEC);
        if (mFd >= 0) ::unlink(name.c_str());
    }
    if (mFd < 0)
        throw IoError("cannot make a scratch file in " + dir.string() + ": " + std::strerror(errno));
}

RowSpool::~RowSpool() {
    if (mFd >= 0) ::close(mFd);
}

void RowSpool::append(const void* data, size_t bytes) {
    if (mFd < 0) {
        const auto* p = static_cast<const unsigned char*>(data);
        mMemory.insert(mMemory.end(), p, p + bytes);
        mSize += bytes;
        return;
    }
    const auto* p = static_cast<const char*>(data);
    for (size_t done = 0; done < bytes;) {
        const ssize_t n = ::pwrite(mFd, p + done, bytes - done, off_t(mSize + done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0)
            throw IoError("cannot write " + std::to_string(bytes) + " bytes of scratch in " +
                          mDir.string() + ": " + std::strerror(n < 0 ? errno : ENOSPC));
        done += size_t(n);
    }
    mSize += bytes;
}

void RowSpool::read(uint64_t offset, void* data, size_t bytes) const {
    if (offset > mSize || bytes > mSize - offset)
        throw UsageError("scratch read of " + std::to_string(bytes) + " bytes at " +
                         std::to_string(offset) + " is past its " + std::to_string(mSize));
    if (mFd < 0) {
        std::memcpy(data, mMemory.data() + offset, bytes);
        return;
    }
    auto* p = static_cast<char*>(data);
    for (size_t done = 0; done < bytes;) {
        const ssize_t n = ::pread(mFd, p + done, bytes - done, off_t(offset + done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0)
            throw IoError("cannot read back scratch in " + mDir.string() + ": " +
                          std::strerror(n < 0 ? errno : EIO));
        done += size_t(n);
    }
}

}  // namespace cryoatlas
