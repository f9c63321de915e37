#include "atlas/app/loaded_sources.h"

#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"

namespace cryoatlas::app {

namespace {

void requirePinned(const segment::SourceRef& ref, const std::string& have) {
    if (have != ref.hash)
        throw InputError("the recipe pins source '" + ref.name + "' at content hash " +
                         ref.hash.substr(0, 12) + "..., but the atlas's '" + ref.name + "' is " +
                         have.substr(0, 12) + "...; it was made for other data");
}

void requireHash(const store::SourceRecord& s, const AnyVolume& v) {
    const std::string h = hashVolume(v);
    if (h != s.contentHash)
        throw VerificationError("source '" + s.name + "': its voxels hash to " + h.substr(0, 12) +
                                "..., but the catalog records " + s.contentHash.substr(0, 12) + "...");
}

}  // namespace

const AnyVolume& LoadedSources::get(const store::Atlas& atlas, const segment::SourceRef& ref,
                                    bool rehash) {
    std::lock_guard lock(mMutex);
    if (auto it = mSources.find(ref.name); it != mSources.end()) {
        requirePinned(ref, it->second.hash);
        if (rehash && !it->second.rehashed) {
            requireHash(atlas.source(ref.name), it->second.volume);
            it->second.rehashed = true;
        }
        return it->second.volume;
    }
    const store::SourceRecord s = atlas.source(ref.name);
    requirePinned(ref, s.contentHash);
    AnyVolume v = loadSource(atlas, s);
    if (rehash) requireHash(s, v);
    return mSources.emplace(ref.name, Loaded{std::move(v), s.contentHash, rehash}).first->second.volume;
}

}  // namespace cryoatlas::app
