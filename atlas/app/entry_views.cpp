#include "atlas/app/entry_views.h"

#include "segment/recipe.h"
#include "store/version_grid.h"

namespace cryoatlas::app {

std::shared_ptr<const EntryView> EntryViews::view(const store::Atlas& atlas, const store::VersionRecord& v,
                                                  const store::SourceRecord& source, bool* built) {
    // The blob names the mask's bytes; the version, its recipe.
    const std::string key = v.ref() + " " + v.blob;
    {
        std::lock_guard lock(mMutex);
        if (const auto it = mViews.find(key); it != mViews.end()) {
            if (built) *built = false;
            return it->second;
        }
    }
    auto view = std::make_shared<EntryView>();
    const auto grid = store::readVersionGrid(atlas, v, &view->blobBytes);
    view->grid = std::make_shared<const render::EntryGrid>(*grid, source.dims, source.geometry, true);
    if (!v.recipe.is_null()) {
        const segment::ClassifierBoundary boundary =
            segment::classifierBoundary(segment::recipeFromJson(v.recipe, v.ref() + " recipe"));
        for (const segment::Ellipsoid& el : boundary.ellipsoids)
            view->ellipsoids.push_back({el.centre(), el.inverseCovariance(), el.scale() * el.scale()});
        if (boundary.threshold) {
            view->thresholdLo = boundary.threshold->lo;
            view->thresholdHi = boundary.threshold->hi;
        }
    }
    if (built) *built = true;
    std::lock_guard lock(mMutex);
    // Two threads may have built the same view; the first one kept wins.
    const auto [it, inserted] = mViews.emplace(key, std::move(view));
    if (inserted) {
        mOrder.push_back(key);
        while (mOrder.size() > mCapacity) {
            mViews.erase(mOrder.front());
            mOrder.pop_front();
        }
    }
    return it->second;
}

}  // namespace cryoatlas::app
