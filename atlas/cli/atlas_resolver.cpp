#include "atlas/cli/atlas_resolver.h"

#include <algorithm>

#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"

namespace cryoatlas::cli {

const AnyVolume& AtlasResolver::source(const segment::SourceRef& ref) {
    if (auto it = mSources.find(ref.name); it != mSources.end()) return it->second;
    const store::SourceRecord s = mAtlas.source(ref.name);
    if (s.contentHash != ref.hash)
        throw InputError("the recipe pins source '" + ref.name + "' at content hash " +
                         ref.hash.substr(0, 12) + "..., but the atlas's '" + ref.name + "' is " +
                         s.contentHash.substr(0, 12) + "...; it was made for other data");
    AnyVolume v = loadSource(mAtlas, s);
    if (mRehash) {
        const std::string h = hashVolume(v);
        if (h != s.contentHash)
            throw VerificationError("source '" + s.name + "': its voxels hash to " +
                                    h.substr(0, 12) + "..., but the catalog records " +
                                    s.contentHash.substr(0, 12) + "...");
    }
    return mSources.emplace(ref.name, std::move(v)).first->second;
}

Mask AtlasResolver::entryMask(const segment::EntryRef& ref) {
    if (mEntries) return mEntries(ref);
    const store::VersionRecord v = mAtlas.version({ref.name, ref.version});
    if (v.kind != store::VersionKind::Mask)
        throw InputError("the recipe uses " + v.ref() + ", which is a " +
                         store::versionKindName(v.kind) + " and has no mask");
    return mAtlas.loadMask(v);
}

std::vector<store::VersionRef> recipeDependencies(const segment::Recipe& recipe) {
    std::vector<store::VersionRef> out;
    auto add = [&](const segment::EntryRef& e) {
        const store::VersionRef r{e.name, e.version};
        if (std::find(out.begin(), out.end(), r) == out.end()) out.push_back(r);
    };
    if (recipe.regionInside) add(*recipe.regionInside);
    for (const auto& l : recipe.logical) add(l.entry);
    return out;
}

}  // namespace cryoatlas::cli
