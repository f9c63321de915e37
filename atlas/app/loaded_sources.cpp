#include "atlas/app/loaded_sources.h"

#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"

#include <algorithm>
#include <optional>

namespace cryoatlas::app {

namespace {

void requireHashIs(const store::SourceRecord& s, const std::string& h) {
    if (h != s.contentHash)
        throw VerificationError("source '" + s.name + "': its voxels hash to " + h.substr(0, 12) +
                                "..., but the catalog records " + s.contentHash.substr(0, 12) + "...");
}

}  // namespace

void requirePinned(const segment::SourceRef& ref, const std::string& have) {
    if (have != ref.hash)
        throw InputError("the recipe pins source '" + ref.name + "' at content hash " +
                         ref.hash.substr(0, 12) + "..., but the atlas's '" + ref.name + "' is " +
                         have.substr(0, 12) + "...; it was made for other data");
}

void requireSourceHash(const store::SourceRecord& s, const AnyVolume& v) {
    requireHashIs(s, hashVolume(v));
}

void requireSourceHash(const store::SourceRecord& s, SlabReader& reader) {
    const Dims& d = reader.dims();
    Sha256 h;
    h.update(volumeHashHeader(reader.type(), d));
    const size_t sliceBytes = size_t(d[0] * d[1]) * voxelBytes(reader.type());
    const int64_t depth = std::max<int64_t>(1, int64_t((size_t(64) << 20) / std::max<size_t>(1, sliceBytes)));
    std::optional<AnyVolume> slab;
    for (int64_t z0 = 0; z0 < d[2]; z0 += depth) {
        const int64_t n = std::min(depth, d[2] - z0);
        if (!slab || dimsOf(*slab)[2] != n) slab = makeVolume(reader.type(), {d[0], d[1], n});
        reader.read(z0, *slab, Progress::none(), true);
        h.update(bytesOf(*slab), byteCount(*slab));
    }
    requireHashIs(s, h.hex());
}

const AnyVolume& LoadedSources::get(const store::Atlas& atlas, const segment::SourceRef& ref,
                                    bool rehash) {
    std::lock_guard lock(mMutex);
    if (auto it = mSources.find(ref.name); it != mSources.end()) {
        requirePinned(ref, it->second.hash);
        if (rehash && !it->second.rehashed) {
            requireSourceHash(atlas.source(ref.name), it->second.volume);
            it->second.rehashed = true;
        }
        return it->second.volume;
    }
    const store::SourceRecord s = atlas.source(ref.name);
    requirePinned(ref, s.contentHash);
    AnyVolume v = loadSource(atlas, s);
    if (rehash) requireSourceHash(s, v);
    return mSources.emplace(ref.name, Loaded{std::move(v), s.contentHash, rehash}).first->second.volume;
}

}  // namespace cryoatlas::app
