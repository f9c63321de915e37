#include "atlas/cli/atlas_resolver.h"

#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"

namespace cryoatlas::cli {

const AnyVolume& AtlasResolver::source(const segment::SourceRef& ref) {
    if (auto it = mSources.find(ref.name); it != mSources.end()) return it->second;
    const store::SourceRecord s = mAtlas.source(ref.name);
    if (s.contentHash != ref.hash)
        throw InputError("the recipe pins source '" + ref.name + "' at content hash " +
                         ref.hash.substr(0, 12) + "..., but the atlas's '" + ref.name + "' is " +
                         s.contentHash.substr(0, 12) + "...; it was made for other data");
    return mSources.emplace(ref.name, loadSource(mAtlas, s)).first->second;
}

Mask AtlasResolver::entryMask(const segment::EntryRef& ref) {
    throw NotFoundError("the recipe refers to entry '" + ref.name + "@" +
                        std::to_string(ref.version) + "', but atlas " + mAtlas.dir().string() +
                        " has no committed entries");
}

}  // namespace cryoatlas::cli
