#include "render/entry_tiles.h"

#include <algorithm>
#include <cmath>

namespace cryoatlas::render {

EntryTiles::EntryTiles(const Camera& camera, const std::vector<RenderEntry>& entries, int width,
                       int height)
    : mTilesX((width + kTile - 1) / kTile), mTilesY((height + kTile - 1) / kTile),
      mWords((entries.size() + 63) / 64) {
    mBits.assign(size_t(mTilesX) * size_t(mTilesY) * mWords, 0);
    const auto mark = [&](size_t entry, int tx0, int ty0, int tx1, int ty1) {
        const uint64_t bit = uint64_t(1) << (entry & 63);
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
                mBits[(size_t(ty) * size_t(mTilesX) + size_t(tx)) * mWords + entry / 64] |= bit;
    };
    // Marks entry i's tiles; false when one of its boxes reaches the eye's plane.
    const auto markEntry = [&](size_t i, const EntryGrid* g) {
        const glm::dmat4& toWorld = g->worldFromVoxel();
        const auto& lo = g->brickLo();
        const auto& dims = g->brickDims();
        // The dual bricks that can be occupied: brickLo - 1 .. brickLo + brickDims - 1.
        for (int64_t bz = lo[2] - 1; bz < lo[2] + dims[2]; ++bz)
            for (int64_t by = lo[1] - 1; by < lo[1] + dims[1]; ++by)
                for (int64_t bx = lo[0] - 1; bx < lo[0] + dims[0]; ++bx) {
                    if (!g->dualOccupied(bx, by, bz)) continue;
                    int64_t end = bx + 1;
                    while (end < lo[0] + dims[0] && g->dualOccupied(end, by, bz)) ++end;
                    // The run's samples lie in [8 bx, 8 end) x [8 by, 8 by + 8) x [8 bz, 8 bz + 8).
                    glm::dvec2 pmin(INFINITY), pmax(-INFINITY);
                    bool all = true;
                    for (int c = 0; c < 8 && all; ++c) {
                        const glm::dvec4 q(double((c & 1) ? end : bx) * 8.0,
                                           double(((c & 2) ? by + 1 : by)) * 8.0,
                                           double(((c & 4) ? bz + 1 : bz)) * 8.0, 1.0);
                        glm::dvec2 p;
                        if (!camera.project(glm::dvec3(toWorld * q), p)) {
                            all = false;
                            break;
                        }
                        pmin = glm::min(pmin, p);
                        pmax = glm::max(pmax, p);
                    }
                    if (!all) return false;
                    if (pmax.x >= -1.0 && pmax.y >= -1.0 && pmin.x <= width + 1.0 &&
                               pmin.y <= height + 1.0) {
                        const auto tile = [](double v, int n) {
                            return int(std::clamp(std::floor(v / kTile), 0.0, double(n - 1)));
                        };
                        mark(i, tile(pmin.x - 1.0, mTilesX), tile(pmin.y - 1.0, mTilesY),
                             tile(pmax.x + 1.0, mTilesX), tile(pmax.y + 1.0, mTilesY));
                    }
                    bx = end;
                }
        return true;
    };
    for (size_t i = 0; i < entries.size(); ++i) {
        const EntryGrid* g = entries[i].mask.get();
        if (!g || g->empty()) continue;
        if (!markEntry(i, g)) mark(i, 0, 0, mTilesX - 1, mTilesY - 1);
    }
}

}  // namespace cryoatlas::render
