// The CLI's RecipeResolver: sources come from the atlas (checked against the recipe's pinned
// content hash and loaded once), entries from their committed masks, or, during a replay, from
// the masks that the replay recomputed; imported label files from disk, checked against the hash
// their recipe pins.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "interop/label_file.h"
#include "segment/recipe_runner.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

class AtlasResolver : public segment::RecipeResolver {
public:
    using EntryMasks = std::function<Mask(const segment::EntryRef&)>;
    /// `entries` overrides where entry masks come from (replay); by default, the stored masks.
    /// With `rehashSources`, each source's voxels are hashed again after loading and compared
    /// with the catalog, so a replay also proves the raw data unchanged.
    explicit AtlasResolver(const store::Atlas& atlas, EntryMasks entries = {},
                           bool rehashSources = false)
        : mAtlas(atlas), mEntries(std::move(entries)), mRehash(rehashSources) {}
    const AnyVolume& source(const segment::SourceRef& ref) override;
    Mask entryMask(const segment::EntryRef& ref) override;
    /// Re-reads the label file (interop/label_file.h), refusing it when its SHA-256 is not the
    /// recipe's or its grid is not the source's.
    Mask importedMask(const segment::ImportedLabel& ref, const AnyVolume& source,
                      const std::string& sourceName) override;

private:
    const store::Atlas& mAtlas;
    EntryMasks mEntries;
    bool mRehash = false;
    std::map<std::string, AnyVolume> mSources;
    // Each imported file's SHA-256, and the last label file read, by content hash: importing a
    // file's segments hashes and reads it once.
    std::map<std::string, std::string> mFileHashes;
    std::string mLabelHash;
    std::shared_ptr<const interop::LabelFile> mLabels;
};

/// The entries a recipe uses (segment::recipeDependencies) as the store names versions.
std::vector<store::VersionRef> dependencyVersions(const segment::Recipe& recipe);

}  // namespace cryoatlas::cli
