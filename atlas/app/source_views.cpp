#include "atlas/app/source_views.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>

#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "ingest/nrrd.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {

/// A read-only mapping of a whole file; unmapped when the last SourceField using it goes.
std::shared_ptr<const void> mapFile(const fs::path& path, uint64_t& bytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw IoError(path.string() + ": cannot open for reading: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size <= 0) {
        ::close(fd);
        throw IoError(path.string() + ": cannot read its size");
    }
    bytes = uint64_t(st.st_size);
    void* base = ::mmap(nullptr, size_t(bytes), PROT_READ, MAP_SHARED, fd, 0);
    const int err = errno;
    ::close(fd);
    if (base == MAP_FAILED)
        throw IoError(path.string() + ": cannot memory-map it: " + std::strerror(err));
    ::madvise(base, size_t(bytes), MADV_RANDOM);
    const size_t length = size_t(bytes);
    return std::shared_ptr<const void>(
        base, [length](const void* p) { ::munmap(const_cast<void*>(p), length); });
}

}  // namespace

store::SourceRecord SourceViews::record(const std::string& name) {
    std::lock_guard lock(mMutex);
    auto it = mRecords.find(name);
    if (it == mRecords.end()) it = mRecords.emplace(name, mAtlas.source(name)).first;
    return it->second;
}

std::shared_ptr<render::SourceField> SourceViews::field(const std::string& name) {
    const store::SourceRecord rec = record(name);
    std::lock_guard lock(mMutex);
    if (const auto it = mOpen.find(name); it != mOpen.end()) return it->second.field;
    Opened s{name, rec, nullptr, false};
    const std::string who = "source '" + name + "'";
    const fs::path path = mAtlas.blobs().existingPath(rec.blob, who);
    ingest::NrrdRawLayout layout;
    try {
        layout = ingest::probeRawNrrd(path);
    } catch (const InputError& e) {
        throw VerificationError(who + ": its blob is damaged: " + e.what());
    }
    requireCatalogShape(rec, layout.type, layout.dims);
    const size_t sample = rec.voxelType == VoxelType::Rgb8 ? 1 : voxelBytes(layout.type);
    const bool swapped = layout.bigEndian != (std::endian::native == std::endian::big);
    if ((sample > 1 && swapped) || layout.dataOffset % sample != 0) {
        // Typed loads cannot read these bytes in place.
        s.field = render::SourceField::fromVolume(name, loadSource(mAtlas, rec));
    } else {
        uint64_t bytes = 0;
        auto owner = mapFile(path, bytes);
        const auto* voxels = static_cast<const uint8_t*>(owner.get()) + layout.dataOffset;
        s.field = std::make_shared<render::SourceField>(name, rec.voxelType, rec.dims,
                                                        rec.geometry, voxels, std::move(owner));
        s.mapped = true;
    }
    return mOpen.emplace(name, std::move(s)).first->second.field;
}

std::string SourceViews::textureSourceName(const std::string& requested) {
    if (!requested.empty()) return requested;
    std::lock_guard lock(mMutex);
    if (!mRgbLooked) {
        mRgbLooked = true;
        for (const auto& s : mAtlas.sources())
            if (s.voxelType == VoxelType::Rgb8) {
                mRgb = s.name;
                break;
            }
    }
    return mRgb;
}

std::vector<SourceViews::Opened> SourceViews::opened() const {
    std::lock_guard lock(mMutex);
    std::vector<Opened> out;
    for (const auto& [name, s] : mOpen) out.push_back(s);
    return out;
}

}  // namespace cryoatlas::app
