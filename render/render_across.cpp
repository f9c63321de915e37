#include "render/render_across.h"

#include <exception>
#include <string>

#include "atlas/core/error.h"
#include "render/deep_image.h"

namespace cryoatlas::render {

namespace {
// What a process sends rank 0: its deep image, or the failure that stopped it packing one.
constexpr char kDeep = 'd', kFailure = 'f';
}  // namespace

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
        std::string message;
        try {
            message = kDeep + packDeepImage(mine);
        } catch (...) {
            message = kFailure + packFailure(std::current_exception());
        }
        mine = DeepImage{};
        ranks.send(0, message);
        agree(ranks, "");  // rank 0's compositing, or its failure
        return std::nullopt;
    }
    // Every message is taken before anything can fail here, so that no sender waits for ever.
    std::vector<std::string> received;
    for (int r = 1; r < ranks.size(); ++r) received.push_back(ranks.receive(r));
    std::optional<RenderResult> frame;
    try {
        std::vector<DeepImage> all;
        all.reserve(size_t(ranks.size()));
        all.push_back(std::move(mine));
        int64_t gathered = 0;
        for (std::string& message : received) {
            gathered += int64_t(message.size());
            if (!message.empty() && message[0] == kFailure) throwPackedFailure(message.substr(1));
            if (message.empty() || message[0] != kDeep)
                throw UsageError("a process sent rank 0 something other than its deep image");
            message.erase(0, 1);
            all.push_back(unpackDeepImage(message));
            std::string().swap(message);
        }
        frame = compositeDeepImages(scene, entries, all, threaded);
        frame->stats.gatheredBytes = gathered;
    } catch (...) {
        failure = std::current_exception();
    }
    agree(ranks, "", failure);
    return frame;
}

}  // namespace cryoatlas::render
