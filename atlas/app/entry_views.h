// Render-ready views of entry versions: a version's mask as a render grid on its source's grid,
// and the classifier boundary of its recipe (the colour ellipsoids or the threshold interval
// that place its surface). A version never changes, so each is built once per cache, whoever
// asks, and kept (up to a number of versions, the oldest going first); the cache is safe to
// share between threads (a server keeps one per atlas, so a camera move does not read and parse
// every shown entry again).
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "render/entry_grid.h"
#include "render/render_entry.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct EntryView {
    std::shared_ptr<const render::EntryGrid> grid;
    std::vector<render::Quadric> ellipsoids;
    double thresholdLo = 1.0, thresholdHi = 0.0;  ///< lo > hi: no threshold
    int64_t blobBytes = 0;                        ///< the mask blob's bytes, read when built
};

class EntryViews {
public:
    explicit EntryViews(size_t capacity = 512) : mCapacity(capacity) {}

    /// The view of `v` (a mask version) on the grid of its source `source`; `built` says
    /// whether this call read it (false: it was kept from before).
    std::shared_ptr<const EntryView> view(const store::Atlas& atlas, const store::VersionRecord& v,
                                          const store::SourceRecord& source, bool* built = nullptr);

private:
    size_t mCapacity;
    std::mutex mMutex;
    std::map<std::string, std::shared_ptr<const EntryView>> mViews;
    std::deque<std::string> mOrder;
};

}  // namespace cryoatlas::app
