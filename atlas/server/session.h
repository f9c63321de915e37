// What a running server keeps of one atlas between requests, so that a curator's loop (a new
// outline, another f) costs a preview, not a load:
//   - the sources as loaded volumes (recipe runs) and as memory-mapped views (slices, renders),
//     each read once, each on a catalog connection of its own;
//   - the entries' sparse grids, for "which entries hold this voxel" (loaded on first use, by
//     blob hash, so a new version is a new grid);
//   - one writer at a time: commits and jobs that write take the writer lock, readers never do
//     (the catalog is in WAL mode, and each read opens a read-only connection, so readers neither
//     wait for a writer nor write anything themselves, not even on a full disk);
//   - the render in flight of each client, which a newer one from the same client cancels, and
//     its latest coarse pass of a progressive frame.
// Connections are per request: SQLite connections are not shared between threads.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <openvdb/openvdb.h>

#include "atlas/app/coarse_frames.h"
#include "atlas/app/loaded_sources.h"
#include "atlas/app/entry_views.h"
#include "atlas/app/source_views.h"
#include "atlas/core/progress.h"
#include "store/atlas.h"

namespace cryoatlas::server {

class AtlasSession {
public:
    AtlasSession(std::filesystem::path dir, bool readOnly);

    const std::filesystem::path& dir() const { return mDir; }
    bool readOnly() const { return mReadOnly; }

    /// A read-only catalog connection for one request.
    store::Atlas reader() const { return store::Atlas::openReadOnly(mDir); }
    /// A writable connection, with the writer lock held while `fn` runs; UsageError in read-only
    /// mode.
    template <typename Fn>
    auto write(Fn&& fn) -> decltype(fn(std::declval<store::Atlas&>())) {
        std::lock_guard lock(mWriter);
        store::Atlas atlas = openWriter();
        return fn(atlas);
    }

    std::shared_ptr<app::LoadedSources> loadedSources() const { return mLoaded; }
    app::SourceViews& views() { return *mViews; }
    /// The entry versions rendered so far, as render grids (kept: a version never changes).
    app::EntryViews& entryViews() { return mEntryViews; }
    /// Each render client's latest coarse pass, for its rest pass to complete.
    app::CoarseFrames& coarseFrames() { return mCoarseFrames; }

    /// The sparse grid of a mask version (cached by its blob), with its source's grid.
    struct EntryGrid {
        openvdb::MaskGrid::ConstPtr grid;
        Dims dims{};
        Geometry geometry;
    };
    EntryGrid entryGrid(const store::Atlas& atlas, const store::VersionRecord& v);

    /// Registers the render `progress` as client `client`'s current one, cancelling the one it
    /// replaces; the returned token unregisters it when the render ends.
    std::shared_ptr<void> beginRender(const std::string& client, Progress& progress);

private:
    store::Atlas openWriter() const;

    std::filesystem::path mDir;
    bool mReadOnly;
    std::mutex mWriter;
    std::shared_ptr<app::LoadedSources> mLoaded;
    std::unique_ptr<store::Atlas> mViewsAtlas;  ///< SourceViews' own connection
    std::unique_ptr<app::SourceViews> mViews;
    app::EntryViews mEntryViews;
    app::CoarseFrames mCoarseFrames;
    std::mutex mGridsMutex;
    std::map<std::string, EntryGrid> mGrids;    ///< by blob hash
    std::mutex mRendersMutex;
    std::map<std::string, Progress*> mRenders;  ///< client -> its render in flight
};

}  // namespace cryoatlas::server
