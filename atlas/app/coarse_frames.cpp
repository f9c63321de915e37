#include "atlas/app/coarse_frames.h"

namespace cryoatlas::app {

void CoarseFrames::keep(const std::string& client, const std::string& key,
                        std::shared_ptr<const render::RenderImage> image) {
    std::lock_guard lock(mMutex);
    mKept.remove_if([&](const Kept& k) { return k.client == client; });
    mKept.push_front({client, key, std::move(image)});
    while (mKept.size() > mCapacity) mKept.pop_back();
}

std::shared_ptr<const render::RenderImage> CoarseFrames::find(const std::string& client,
                                                              const std::string& key) {
    std::lock_guard lock(mMutex);
    for (auto it = mKept.begin(); it != mKept.end(); ++it)
        if (it->client == client) {
            if (it->key != key) return nullptr;
            mKept.splice(mKept.begin(), mKept, it);
            return mKept.front().image;
        }
    return nullptr;
}

}  // namespace cryoatlas::app
