// The CLI's RecipeResolver: sources come from the atlas (checked against the recipe's pinned
// content hash and loaded once), entries from its committed versions.
#pragma once

#include <map>
#include <string>

#include "segment/recipe_runner.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

class AtlasResolver : public segment::RecipeResolver {
public:
    explicit AtlasResolver(const store::Atlas& atlas) : mAtlas(atlas) {}
    const AnyVolume& source(const segment::SourceRef& ref) override;
    Mask entryMask(const segment::EntryRef& ref) override;

private:
    const store::Atlas& mAtlas;
    std::map<std::string, AnyVolume> mSources;
};

}  // namespace cryoatlas::cli
