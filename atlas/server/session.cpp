#include "atlas/server/session.h"

#include "atlas/core/error.h"
#include "store/version_grid.h"

namespace cryoatlas::server {

AtlasSession::AtlasSession(std::filesystem::path dir, bool readOnly)
    : mDir(std::move(dir)), mReadOnly(readOnly), mLoaded(std::make_shared<app::LoadedSources>()) {
    if (!readOnly) openWriter();  // migrates an older catalog once, before any reader needs it
    mViewsAtlas = std::make_unique<store::Atlas>(store::Atlas::openReadOnly(mDir));
    mViews = std::make_unique<app::SourceViews>(*mViewsAtlas);
}

store::Atlas AtlasSession::openWriter() const {
    if (mReadOnly)
        throw UsageError("the server was started with --read-only; nothing is written");
    return store::Atlas::open(mDir);
}

AtlasSession::EntryGrid AtlasSession::entryGrid(const store::Atlas& atlas,
                                                const store::VersionRecord& v) {
    {
        std::lock_guard lock(mGridsMutex);
        if (auto it = mGrids.find(v.blob); it != mGrids.end()) return it->second;
    }
    const store::SourceRecord src = atlas.source(v.source);
    EntryGrid g{store::readVersionGrid(atlas, v), src.dims, src.geometry};
    std::lock_guard lock(mGridsMutex);
    return mGrids.emplace(v.blob, std::move(g)).first->second;
}

std::shared_ptr<void> AtlasSession::beginRender(const std::string& client, Progress& progress) {
    if (client.empty()) return nullptr;
    {
        std::lock_guard lock(mRendersMutex);
        Progress*& current = mRenders[client];
        if (current) current->cancel();
        current = &progress;
    }
    Progress* mine = &progress;
    return std::shared_ptr<void>(nullptr, [this, client, mine](void*) {
        std::lock_guard lock(mRendersMutex);
        auto it = mRenders.find(client);
        if (it != mRenders.end() && it->second == mine) mRenders.erase(it);
    });
}

}  // namespace cryoatlas::server
