// Which entries each tile of a frame can show. A ray finds an entry's surface only with a sample
// inside one of the entry's occupied dual bricks (entry_grid.h: the interpolated mask is 0
// everywhere else), so it must cross such a brick's box. Each run of occupied dual bricks along
// x is projected into the image: its box's 8 corners bound the projection of the box (which is
// their convex hull), and the rectangle around them, one pixel wider on every side, marks the
// tiles it overlaps. The ray caster then marches only the entries of the ray's tile; the others
// cannot hold one of its samples, so the image is the same, and a ray where nothing lies near
// does no per-entry work at all. A box that reaches the eye's plane (a camera inside the scene)
// marks every tile.
#pragma once

#include <cstdint>
#include <vector>

#include "render/camera.h"
#include "render/render_entry.h"

namespace cryoatlas::render {

class EntryTiles {
public:
    static constexpr int kTile = 8;  ///< pixels per side of a tile

    /// The tiles of a width x height frame seen by `camera`.
    EntryTiles(const Camera& camera, const std::vector<RenderEntry>& entries, int width, int height);

    /// The entries that rays through pixel (x, y) can meet: entry i is bit i % 64 of word i / 64.
    const uint64_t* at(int x, int y) const {
        return mBits.data() + (size_t(y / kTile) * size_t(mTilesX) + size_t(x / kTile)) * mWords;
    }
    size_t words() const { return mWords; }

private:
    int mTilesX = 0, mTilesY = 0;
    size_t mWords = 0;
    std::vector<uint64_t> mBits;  ///< mWords per tile, tiles row by row
};

}  // namespace cryoatlas::render
