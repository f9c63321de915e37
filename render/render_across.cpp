#include "render/render_across.h"

#include <exception>

#include "render/deep_image.h"

namespace cryoatlas::render {

std::optional<RenderResult> renderAcross(const Scene& scene, const std::vector<RenderEntry>& entries,
                                         Ranks& ranks, bool threaded, const Progress* progress) {
    std::exception_ptr failure;
    DeepImage mine;
    try {
        const std::vector<ZPart> parts = zParts(entries, ranks.size());
        mine = traceDeepImage(scene, entries, parts[size_t(ranks.rank())], threaded, progress);
    } catch (...) {
        failure = std::current_exception();
    }
    agree(ranks, "", failure);
    if (ranks.rank() != 0) {
        ranks.send(0, packDeepImage(mine));
        return std::nullopt;
    }
    std::vector<DeepImage> all;
    all.reserve(size_t(ranks.size()));
    all.push_back(std::move(mine));
    int64_t gathered = 0;
    for (int r = 1; r < ranks.size(); ++r) {
        const std::string bytes = ranks.receive(r);
        gathered += int64_t(bytes.size());
        all.push_back(unpackDeepImage(bytes));
    }
    RenderResult frame = compositeDeepImages(scene, entries, all, threaded);
    frame.stats.gatheredBytes = gathered;
    return frame;
}

}  // namespace cryoatlas::render
