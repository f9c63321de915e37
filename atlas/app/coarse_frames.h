// The coarse passes of progressive frames (render/ray_caster.h), kept per client until the rest
// pass of the same frame completes them: the workbench's 3-D view asks for the coarse pass while
// the camera moves and for the rest when it rests, and the rest pass then traces 15 pixels in 16
// instead of all of them. A frame is named by its key: the scene as rendered (camera, cuts,
// light, quality, size) and the entry versions it resolved to, so a commit in between, another
// camera or another size is another frame. One coarse pass is kept per client, and at most
// `capacity` clients (the longest unused goes first); safe to share between threads.
#pragma once

#include <list>
#include <memory>
#include <mutex>
#include <string>

#include "render/ray_caster.h"

namespace cryoatlas::app {

class CoarseFrames {
public:
    explicit CoarseFrames(size_t capacity = 64) : mCapacity(capacity) {}

    /// Keeps `image` as client's coarse pass of frame `key`, in place of the one it had.
    void keep(const std::string& client, const std::string& key,
              std::shared_ptr<const render::RenderImage> image);
    /// client's coarse pass of frame `key`; null when it has none, or one of another frame.
    std::shared_ptr<const render::RenderImage> find(const std::string& client,
                                                    const std::string& key);

private:
    struct Kept {
        std::string client, key;
        std::shared_ptr<const render::RenderImage> image;
    };
    size_t mCapacity;
    std::mutex mMutex;
    std::list<Kept> mKept;  ///< most recently used first
};

}  // namespace cryoatlas::app
