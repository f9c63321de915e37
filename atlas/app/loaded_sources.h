// Source volumes loaded into memory, kept for as long as their holder lives, so that every recipe
// run of a session (a server's previews, a replay's versions) reads a source's blob once. Each is
// checked against the content hash a recipe pins, and optionally hashed again after loading (what
// replay does to prove the raw data unchanged). Thread-safe: loading is serialised, a loaded
// volume never moves; the caller's atlas connection does the reading.
#pragma once

#include <map>
#include <mutex>
#include <string>

#include "atlas/core/slab_reader.h"
#include "atlas/core/volume.h"
#include "segment/recipe.h"
#include "store/atlas.h"

namespace cryoatlas::app {

/// InputError unless `contentHash` (the atlas's source's) is the one the recipe pins.
void requirePinned(const segment::SourceRef& ref, const std::string& contentHash);
/// VerificationError unless the source's voxels hash to its catalog's content hash: the volume
/// in memory, or the reader's slabs streamed through the hash (64 MiB at a time).
void requireSourceHash(const store::SourceRecord& source, const AnyVolume& volume);
void requireSourceHash(const store::SourceRecord& source, SlabReader& reader);

class LoadedSources {
public:
    /// The source `ref` names, loaded through `atlas` on first use. InputError when its content
    /// hash is not the one pinned; VerificationError when `rehash` finds its voxels changed or its
    /// blob is missing or damaged.
    const AnyVolume& get(const store::Atlas& atlas, const segment::SourceRef& ref, bool rehash);

private:
    struct Loaded {
        AnyVolume volume;
        std::string hash;
        bool rehashed = false;
    };
    std::mutex mMutex;
    std::map<std::string, Loaded> mSources;
};

}  // namespace cryoatlas::app
