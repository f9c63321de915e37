#include "atlas/app/atlas_resolver.h"

#include "atlas/app/source_io.h"
#include "atlas/app/loaded_sources.h"
#include "atlas/core/error.h"
#include "atlas/core/mask_grid.h"
#include "atlas/core/hash.h"
#include "interop/label_file.h"
#include "segment/mask_resample.h"
#include "store/version_grid.h"

namespace cryoatlas::app {

const AnyVolume& AtlasResolver::source(const segment::SourceRef& ref) {
    return mSources->get(mAtlas, ref, mRehash);
}

std::unique_ptr<SlabReader> AtlasResolver::sourceSlabs(const segment::SourceRef& ref) {
    const store::SourceRecord s = mAtlas.source(ref.name);
    requirePinned(ref, s.contentHash);
    std::unique_ptr<SlabReader> reader = openSource(mAtlas, s);
    if (mRehash) requireSourceHash(s, *reader);
    return reader;
}

store::VersionRecord AtlasResolver::maskVersion(const segment::EntryRef& ref) const {
    store::VersionRecord v = mAtlas.version({ref.name, ref.version});
    if (v.kind != store::VersionKind::Mask)
        throw InputError("the recipe uses " + v.ref() + ", which is a " +
                         store::versionKindName(v.kind) + " and has no mask");
    return v;
}

Mask AtlasResolver::entryMask(const segment::EntryRef& ref) {
    if (mEntries) return mEntries(ref);
    return mAtlas.loadMask(maskVersion(ref));
}

segment::MaskRows AtlasResolver::entryRows(const segment::EntryRef& ref, const Dims& dims,
                                           const Geometry& geometry, bool threaded,
                                           std::string& note) {
    if (mEntries) {
        const Mask* m = &mEntries(ref);
        if (!segment::sameGrid(m->dims(), m->geometry(), dims, geometry))
            return RecipeResolver::entryRows(ref, dims, geometry, threaded, note);
        return [m](int64_t z0, int64_t z1) { return maskRows(*m, z0, z1); };
    }
    const store::VersionRecord v = maskVersion(ref);
    const store::SourceRecord src = mAtlas.source(v.source);
    if (!segment::sameGrid(src.dims, src.geometry, dims, geometry))
        return RecipeResolver::entryRows(ref, dims, geometry, threaded, note);
    mAtlas.checkMaskBlob(v);
    const std::shared_ptr<const openvdb::MaskGrid> grid = store::readVersionGrid(mAtlas, v);
    return [grid, dims, geometry, threaded](int64_t z0, int64_t z1) {
        return maskRowsFromGrid(*grid, dims, geometry, z0, z1, threaded);
    };
}

Mask AtlasResolver::importedMask(const segment::ImportedLabel& ref, const Dims& dims,
                                 const Geometry& geometry, const std::string& sourceName) {
    std::lock_guard lock(mMutex);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(ref.file, ec))
        throw InputError("the recipe imports " + ref.file + ", which no longer exists");
    std::string& hash = mFileHashes[ref.file];  // a file's segments are hashed once per resolver
    if (hash.empty()) {
        try {
            hash = hashFile(ref.file);
        } catch (const IoError& e) {
            mFileHashes.erase(ref.file);
            throw InputError(std::string("the recipe imports a file that cannot be read: ") +
                             e.what());
        }
    }
    if (hash != ref.hash)
        throw InputError(ref.file + " changed since it was imported: its SHA-256 is now " +
                         hash.substr(0, 12) + "..., the recipe pins " + ref.hash.substr(0, 12) +
                         "...; import the new file as a new version instead");
    if (!mLabels || mLabelHash != hash) {
        mLabels = std::make_shared<const interop::LabelFile>(interop::readLabelFile(ref.file));
        mLabelHash = hash;
    }
    const interop::LabelFile& f = *mLabels;
    if (ref.layer < 0 || ref.layer >= int64_t(f.layers.size()))
        throw InputError(ref.file + ": the recipe takes layer " + std::to_string(ref.layer) +
                         ", but the file has " + std::to_string(f.layers.size()));
    const AnyVolume& layer = f.layers[size_t(ref.layer)];
    interop::requireOnSourceGrid(f, size_t(ref.layer), ref.file, dims, geometry, sourceName);
    return interop::maskFromLabel(layer, ref.label, geometry, ref.file);
}

}  // namespace cryoatlas::app
