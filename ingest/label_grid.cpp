#include "ingest/label_grid.h"

#include <algorithm>
#include <cstring>

#include "atlas/core/error.h"
#include "atlas/core/mask_grid.h"

namespace cryoatlas::ingest {

namespace {

using Leaf = openvdb::Int32Grid::TreeType::LeafNodeType;
constexpr int64_t kB = 8;                   // OpenVDB's leaf edge
constexpr int64_t kPruneEvery = 128 / kB;   // block layers between prunes (one level-2 node)

}  // namespace

LabelGridBuilder::LabelGridBuilder(const Dims& dims, const Geometry& geometry) : mDims(dims) {
    initializeOpenVdb();
    for (int64_t d : dims)
        if (d < 1 || d > (int64_t(1) << 30))
            throw UsageError("a label grid of " + formatDims(dims) +
                             " does not fit OpenVDB's coordinates");
    mGrid = openvdb::Int32Grid::create(0);
    mGrid->setName("labels");
    mGrid->setTransform(transformFromGeometry(geometry));
    mHash.update(volumeHashHeader(VoxelType::UInt8, dims));
    mPending.reserve(size_t(dims[0] * dims[1] * kB));
    mCounts.assign(256, 0);
}

void LabelGridBuilder::add(int64_t z0, const Volume<uint8_t>& labels) {
    if (z0 != mNext || labels.dim(0) != mDims[0] || labels.dim(1) != mDims[1] ||
        z0 + labels.dim(2) > mDims[2])
        throw UsageError("label slices " + formatDims(labels.dims()) + " at z = " +
                         std::to_string(z0) + " do not follow slice " + std::to_string(mNext) +
                         " of " + formatDims(mDims));
    mHash.update(labels.data(), labels.bytes());
    for (int64_t i = 0; i < labels.size(); ++i) ++mCounts[labels.data()[i]];
    const size_t sliceBytes = size_t(mDims[0] * mDims[1]);
    for (int64_t z = 0; z < labels.dim(2); ++z) {
        mPending.insert(mPending.end(), labels.slice(z), labels.slice(z) + sliceBytes);
        if (int64_t(mPending.size() / sliceBytes) == kB) flushBlocks(kB);
    }
    mNext = z0 + labels.dim(2);
}

void LabelGridBuilder::flushBlocks(int64_t slices) {
    auto& tree = mGrid->tree();
    const int64_t nx = mDims[0], ny = mDims[1];
    const auto at = [&](int64_t x, int64_t y, int64_t z) {
        return mPending[size_t(x + nx * (y + ny * z))];
    };
    for (int64_t by = 0; by < ny; by += kB)
        for (int64_t bx = 0; bx < nx; bx += kB) {
            const int64_t ex = std::min(kB, nx - bx), ey = std::min(kB, ny - by);
            const uint8_t first = at(bx, by, 0);
            bool uniform = ex == kB && ey == kB && slices == kB;
            for (int64_t z = 0; z < slices && uniform; ++z)
                for (int64_t y = 0; y < ey && uniform; ++y)
                    for (int64_t x = 0; x < ex; ++x)
                        if (at(bx + x, by + y, z) != first) {
                            uniform = false;
                            break;
                        }
            const openvdb::Coord origin{int(bx), int(by), int(mPendingZ)};
            if (uniform) {
                if (first != 0) tree.addTile(1, origin, int32_t(first), true);
                continue;
            }
            auto* leaf = new Leaf(origin, 0, false);
            bool any = false;
            for (int64_t z = 0; z < slices; ++z)
                for (int64_t y = 0; y < ey; ++y)
                    for (int64_t x = 0; x < ex; ++x)
                        if (const uint8_t v = at(bx + x, by + y, z)) {
                            leaf->setValueOn(Leaf::coordToOffset(origin.offsetBy(int(x), int(y), int(z))),
                                             int32_t(v));
                            any = true;
                        }
            if (any)
                tree.addLeaf(leaf);
            else
                delete leaf;
        }
    mPending.clear();
    mPendingZ += slices;
    if ((mPendingZ / kB) % kPruneEvery == 0) tree.prune();
}

LabelGridBuilder::Result LabelGridBuilder::finish() {
    if (mNext != mDims[2])
        throw UsageError(std::to_string(mNext) + " of " + std::to_string(mDims[2]) +
                         " label slices added");
    const size_t sliceBytes = size_t(mDims[0] * mDims[1]);
    if (!mPending.empty()) flushBlocks(int64_t(mPending.size() / sliceBytes));
    mGrid->tree().prune();
    Result r;
    r.grid = mGrid;
    r.contentHash = mHash.hex();
    size_t last = 0;
    for (size_t l = 0; l < mCounts.size(); ++l)
        if (mCounts[l]) last = l;
    r.voxelsByLabel.assign(mCounts.begin(), mCounts.begin() + std::ptrdiff_t(last + 1));
    return r;
}

Volume<uint8_t> labelsFromGrid(const openvdb::Int32Grid& grid, const Dims& dims) {
    Volume<uint8_t> out(dims);
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        const openvdb::CoordBBox box = it.getBoundingBox();
        for (int z = std::max(0, box.min().z()); z <= std::min<int>(int(dims[2]) - 1, box.max().z()); ++z)
            for (int y = std::max(0, box.min().y()); y <= std::min<int>(int(dims[1]) - 1, box.max().y()); ++y)
                for (int x = std::max(0, box.min().x()); x <= std::min<int>(int(dims[0]) - 1, box.max().x()); ++x)
                    out(x, y, z) = uint8_t(*it);
    }
    return out;
}

void writeLabelGrid(const openvdb::Int32Grid& grid, const std::filesystem::path& file,
                    const std::map<std::string, std::string>& metadata) {
    initializeOpenVdb();
    try {
        openvdb::io::File f(file.string());
        openvdb::MetaMap meta;
        for (const auto& [k, v] : metadata) meta.insertMeta(k, openvdb::StringMetadata(v));
        openvdb::GridCPtrVec grids{grid.copyGrid()};
        f.write(grids, meta);
        f.close();
    } catch (const std::exception& e) {
        throw IoError(file.string() + ": cannot write the label grid: " + e.what());
    }
}

}  // namespace cryoatlas::ingest
