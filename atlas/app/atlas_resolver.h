// The atlas's RecipeResolver: sources come from the atlas (checked against the recipe's pinned
// content hash and loaded once), entries from their committed masks, or, during a replay, from
// the masks that the replay recomputed; imported label files from disk, checked against the hash
// their recipe pins. Loaded sources can be shared between resolvers (loaded_sources.h).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "atlas/app/loaded_sources.h"
#include "interop/label_file.h"
#include "segment/recipe_runner.h"
#include "store/atlas.h"

namespace cryoatlas::app {

class AtlasResolver : public segment::RecipeResolver {
public:
    /// Masks that stay valid while the recipe that asks for them runs.
    using EntryMasks = std::function<const Mask&(const segment::EntryRef&)>;
    /// `entries` overrides where entry masks come from (replay); by default, the stored masks.
    /// With `rehashSources`, each source's voxels are hashed again after loading and compared
    /// with the catalog, so a replay also proves the raw data unchanged.
    /// `sources` shares loaded volumes with other resolvers (a server's session); by default the
    /// resolver keeps its own.
    explicit AtlasResolver(const store::Atlas& atlas, EntryMasks entries = {},
                           bool rehashSources = false,
                           std::shared_ptr<LoadedSources> sources = nullptr)
        : mAtlas(atlas), mEntries(std::move(entries)), mRehash(rehashSources),
          mSources(sources ? std::move(sources) : std::make_shared<LoadedSources>()) {}
    const AnyVolume& source(const segment::SourceRef& ref) override;
    /// The source's blob read in place by slabs, checked against the pinned hash (and, with
    /// rehashSources, its voxels hashed as a whole first: one more pass over the blob).
    std::unique_ptr<SlabReader> sourceSlabs(const segment::SourceRef& ref) override;
    Mask entryMask(const segment::EntryRef& ref) override;
    /// By rows from the stored sparse grid (its blob checked against its hash first, by rows),
    /// or from the replay's mask; resampled whole only when the entry is on another grid.
    segment::MaskRows entryRows(const segment::EntryRef& ref, const Dims& dims,
                                const Geometry& geometry, bool threaded, std::string& note) override;
    /// Re-reads the label file (interop/label_file.h), refusing it when its SHA-256 is not the
    /// recipe's or its grid is not the source's.
    Mask importedMask(const segment::ImportedLabel& ref, const Dims& dims, const Geometry& geometry,
                      const std::string& sourceName) override;

private:
    store::VersionRecord maskVersion(const segment::EntryRef& ref) const;

    const store::Atlas& mAtlas;
    EntryMasks mEntries;
    bool mRehash = false;
    std::shared_ptr<LoadedSources> mSources;
    std::mutex mMutex;  ///< label files load once, whichever thread asks first
    // Each imported file's SHA-256, and the last label file read, by content hash: importing a
    // file's segments hashes and reads it once.
    std::map<std::string, std::string> mFileHashes;
    std::string mLabelHash;
    std::shared_ptr<const interop::LabelFile> mLabels;
};

}  // namespace cryoatlas::app
