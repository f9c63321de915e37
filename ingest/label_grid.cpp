#include "ingest/label_grid.h"

#include <algorithm>
#include <array>

#include "atlas/core/error.h"
#include "atlas/core/mask_grid.h"

namespace cryoatlas::ingest {

namespace {

using Leaf = openvdb::MaskGrid::TreeType::LeafNodeType;
constexpr int64_t kB = 8;                  // OpenVDB's leaf edge
constexpr int64_t kPruneEvery = 128 / kB;  // block layers between prunes (one level-2 node)

}  // namespace

LabelGridBuilder::LabelGridBuilder(const Dims& dims, const Geometry& geometry) : mDims(dims) {
    initializeOpenVdb();
    for (int64_t d : dims)
        if (d < 1 || d > (int64_t(1) << 30))
            throw UsageError("a label grid of " + formatDims(dims) +
                             " does not fit OpenVDB's coordinates");
    mTransform = transformFromGeometry(geometry);
    mGrids.resize(255);
    mHash.update(volumeHashHeader(VoxelType::UInt8, dims));
    mPending.reserve(size_t(dims[0] * dims[1] * kB));
    mCounts.assign(256, 0);
}

openvdb::MaskGrid& LabelGridBuilder::grid(uint8_t label) {
    auto& g = mGrids[size_t(label) - 1];
    if (!g) {
        g = openvdb::MaskGrid::create(false);
        g->setTransform(mTransform->copy());
    }
    return *g;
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
    const int64_t nx = mDims[0], ny = mDims[1];
    const auto at = [&](int64_t x, int64_t y, int64_t z) {
        return mPending[size_t(x + nx * (y + ny * z))];
    };
    std::array<Leaf*, 256> leaves{};
    std::vector<uint8_t> present;
    for (int64_t by = 0; by < ny; by += kB)
        for (int64_t bx = 0; bx < nx; bx += kB) {
            const int64_t ex = std::min(kB, nx - bx), ey = std::min(kB, ny - by);
            const openvdb::Coord origin{int(bx), int(by), int(mPendingZ)};
            const uint8_t first = at(bx, by, 0);
            bool uniform = ex == kB && ey == kB && slices == kB;
            for (int64_t z = 0; z < slices && uniform; ++z)
                for (int64_t y = 0; y < ey && uniform; ++y)
                    for (int64_t x = 0; x < ex; ++x)
                        if (at(bx + x, by + y, z) != first) {
                            uniform = false;
                            break;
                        }
            if (uniform) {
                if (first != 0) grid(first).tree().addTile(1, origin, true, true);
                continue;
            }
            present.clear();
            for (int64_t z = 0; z < slices; ++z)
                for (int64_t y = 0; y < ey; ++y)
                    for (int64_t x = 0; x < ex; ++x) {
                        const uint8_t v = at(bx + x, by + y, z);
                        if (v == 0) continue;
                        if (!leaves[v]) {
                            leaves[v] = new Leaf(origin, false, false);
                            present.push_back(v);
                        }
                        leaves[v]->setValueOn(
                            Leaf::coordToOffset(origin.offsetBy(int(x), int(y), int(z))));
                    }
            for (uint8_t v : present) {
                grid(v).tree().addLeaf(leaves[v]);
                leaves[v] = nullptr;
            }
        }
    mPending.clear();
    mPendingZ += slices;
    if ((mPendingZ / kB) % kPruneEvery == 0)
        for (auto& g : mGrids)
            if (g) g->tree().prune();
}

LabelGridBuilder::Result LabelGridBuilder::finish() {
    if (mNext != mDims[2])
        throw UsageError(std::to_string(mNext) + " of " + std::to_string(mDims[2]) +
                         " label slices added");
    const size_t sliceBytes = size_t(mDims[0] * mDims[1]);
    if (!mPending.empty()) flushBlocks(int64_t(mPending.size() / sliceBytes));
    Result r;
    size_t last = 0;
    for (size_t l = 0; l < mCounts.size(); ++l)
        if (mCounts[l]) last = l;
    r.voxelsByLabel.assign(mCounts.begin(), mCounts.begin() + std::ptrdiff_t(last + 1));
    for (size_t l = 1; l <= last; ++l) {
        if (!mGrids[l - 1]) grid(uint8_t(l));  // a label that is absent gets an empty grid
        mGrids[l - 1]->tree().prune();
        r.grids.push_back(mGrids[l - 1]);
    }
    r.contentHash = mHash.hex();
    return r;
}

Volume<uint8_t> labelsFromGrids(const std::vector<openvdb::MaskGrid::Ptr>& grids, const Dims& dims) {
    Volume<uint8_t> out(dims);
    for (size_t i = 0; i < grids.size(); ++i)
        for (auto it = grids[i]->cbeginValueOn(); it; ++it) {
            const openvdb::CoordBBox box = it.getBoundingBox();
            const auto lo = [&](int a) { return std::max<int64_t>(0, box.min()[a]); };
            const auto hi = [&](int a) { return std::min<int64_t>(dims[size_t(a)] - 1, box.max()[a]); };
            for (int64_t z = lo(2); z <= hi(2); ++z)
                for (int64_t y = lo(1); y <= hi(1); ++y)
                    for (int64_t x = lo(0); x <= hi(0); ++x) out(x, y, z) = uint8_t(i + 1);
        }
    return out;
}

void writeLabelGrids(const std::vector<openvdb::MaskGrid::Ptr>& grids,
                     const std::vector<std::string>& names, const std::filesystem::path& file,
                     const std::map<std::string, std::string>& metadata) {
    if (names.size() < grids.size())
        throw UsageError(file.string() + ": " + std::to_string(grids.size()) + " label grids but " +
                         std::to_string(names.size()) + " names");
    initializeOpenVdb();
    try {
        openvdb::GridCPtrVec out;
        for (size_t i = 0; i < grids.size(); ++i) {
            auto g = grids[i]->copyGrid();
            g->setName(names[i]);
            out.push_back(g);
        }
        openvdb::MetaMap meta;
        for (const auto& [k, v] : metadata) meta.insertMeta(k, openvdb::StringMetadata(v));
        openvdb::io::File f(file.string());
        f.write(out, meta);
        f.close();
    } catch (const std::exception& e) {
        throw IoError(file.string() + ": cannot write the label grids: " + e.what());
    }
}

}  // namespace cryoatlas::ingest
