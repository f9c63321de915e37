#include "atlas/core/mask_grid.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/Stream.h>
#include <zlib.h>

#include "atlas/core/chunked_zstd.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"

namespace cryoatlas {
namespace {

using MaskTree = openvdb::MaskTree;
using RootNode = MaskTree::RootNodeType;
using Node2 = RootNode::ChildNodeType;  // 32^3 children, 4096^3 voxels
using Node1 = Node2::ChildNodeType;     // 16^3 children, 128^3 voxels
using Leaf = Node1::ChildNodeType;      // 8^3 voxels
static_assert(Leaf::DIM == 8 && Node1::DIM == 128 && Node2::DIM == 4096);

constexpr int64_t kLeafDim = Leaf::DIM;
constexpr int64_t kNode1Blocks = Node1::DIM / Leaf::DIM;  // blocks per axis of a Node1
constexpr int64_t kNode2Nodes = Node2::DIM / Node1::DIM;  // Node1s per axis of a Node2

// 8x8 bit-matrix transpose in a 64-bit word: bit 8r + c <-> bit 8c + r (Hacker's Delight 7-3).
inline uint64_t transposeBits8(uint64_t x) {
    uint64_t t = (x ^ (x >> 7)) & 0x00AA00AA00AA00AAull;
    x ^= t ^ (t << 7);
    t = (x ^ (x >> 14)) & 0x0000CCCC0000CCCCull;
    x ^= t ^ (t << 14);
    t = (x ^ (x >> 28)) & 0x00000000F0F0F0F0ull;
    x ^= t ^ (t << 28);
    return x;
}

// 8x8 byte-matrix transpose across 8 words: byte c of a[r] <-> byte r of a[c] (block swaps).
inline void transposeBytes8(uint64_t a[8]) {
    for (int r = 0; r < 4; ++r) {
        const uint64_t t = ((a[r] >> 32) ^ a[r + 4]) & 0x00000000FFFFFFFFull;
        a[r] ^= t << 32;
        a[r + 4] ^= t;
    }
    for (int r : {0, 1, 4, 5}) {
        const uint64_t t = ((a[r] >> 16) ^ a[r + 2]) & 0x0000FFFF0000FFFFull;
        a[r] ^= t << 16;
        a[r + 2] ^= t;
    }
    for (int r : {0, 2, 4, 6}) {
        const uint64_t t = ((a[r] >> 8) ^ a[r + 1]) & 0x00FF00FF00FF00FFull;
        a[r] ^= t << 8;
        a[r + 1] ^= t;
    }
}

// The leaf layout is offset = 64 x + 8 y + z, so value-mask word x holds bit 8 y + z. Input:
// p[y] with byte z = the row byte of (y, z) (bit x = voxel x). Output in place: p[x] = word x.
// Both steps are involutions, so leafWordsToRows is the same two steps in reverse order.
inline void rowsToLeafWords(uint64_t p[8]) {
    for (int y = 0; y < 8; ++y) p[y] = transposeBits8(p[y]);  // p[y] byte x = bits z of (x, y)
    transposeBytes8(p);                                       // p[x] byte y = bits z of (x, y)
}
inline void leafWordsToRows(uint64_t p[8]) {
    transposeBytes8(p);
    for (int y = 0; y < 8; ++y) p[y] = transposeBits8(p[y]);
}

int64_t ceilDiv(int64_t a, int64_t b) { return (a + b - 1) / b; }

// Sets bits [x0, x1) of a bit-packed row.
inline void setBitRange(uint64_t* row, int64_t x0, int64_t x1) {
    if (x1 <= x0) return;
    const int64_t w0 = x0 >> 6, w1 = (x1 - 1) >> 6;
    const uint64_t first = ~uint64_t(0) << (x0 & 63);
    const uint64_t last = ~uint64_t(0) >> (63 - ((x1 - 1) & 63));
    if (w0 == w1) {
        row[w0] |= first & last;
        return;
    }
    row[w0] |= first;
    for (int64_t w = w0 + 1; w < w1; ++w) row[w] = ~uint64_t(0);
    row[w1] |= last;
}

std::string formatBox(const openvdb::CoordBBox& b) {
    return "[" + std::to_string(b.min().x()) + ".." + std::to_string(b.max().x()) + "] x [" +
           std::to_string(b.min().y()) + ".." + std::to_string(b.max().y()) + "] x [" +
           std::to_string(b.min().z()) + ".." + std::to_string(b.max().z()) + "]";
}

enum : uint8_t { kEmpty = 0, kFull = 1, kPartial = 2 };

// The 8^3 blocks of block row (ky, kz) of `mask` (blocks kx = 0 .. ceil(dims.x / 8) - 1 along x):
// state[kx] empty, full or partial, and a leaf for each partial one, whose origin has
// `zOffset` added to its z (the mask being rows of a larger volume).
void blockRow(const Mask& mask, int64_t ky, int64_t kz, int64_t zOffset, uint8_t* state,
              std::unique_ptr<Leaf>* leaves) {
    const Dims& d = mask.dims();
    const int64_t bx = ceilDiv(d[0], kLeafDim), y0 = ky * kLeafDim, z0 = kz * kLeafDim;
    const uint64_t* rows[8][8];
    for (int y = 0; y < 8; ++y)
        for (int z = 0; z < 8; ++z)
            rows[y][z] = (y0 + y < d[1] && z0 + z < d[2]) ? mask.row(y0 + y, z0 + z) : nullptr;
    for (int64_t kx = 0; kx < bx; ++kx) {
        const int64_t word = kx >> 3, shift = (kx & 7) * 8;
        uint64_t p[8], any = 0, all = ~uint64_t(0);
        for (int y = 0; y < 8; ++y) {
            uint64_t v = 0;
            for (int z = 0; z < 8; ++z)
                if (rows[y][z]) v |= ((rows[y][z][word] >> shift) & 0xffu) << (8 * z);
            p[y] = v;
            any |= v;
            all &= v;
        }
        state[kx] = kEmpty;
        if (!any) continue;
        // Bits past dims are zero in the mask, so a block that sticks out is never full.
        if (all == ~uint64_t(0)) {
            state[kx] = kFull;
            continue;
        }
        rowsToLeafWords(p);
        auto leaf = std::make_unique<Leaf>(
            openvdb::Coord(int(kx * kLeafDim), int(y0), int(z0 + zOffset)), false);
        for (int x = 0; x < 8; ++x) leaf->getValueMask().getWord<uint64_t>(x) = p[x];
        leaves[kx] = std::move(leaf);
        state[kx] = kPartial;
    }
}

// A grid named "mask" with the geometry's transform, as gridFromMask makes it; UsageError when
// a dimension exceeds OpenVDB's int32 coordinates.
openvdb::MaskGrid::Ptr emptyMaskGrid(const Dims& d, const Geometry& geometry) {
    initializeOpenVdb();
    for (int a = 0; a < 3; ++a)
        if (d[a] > int64_t(std::numeric_limits<int32_t>::max()) - Node2::DIM)
            throw UsageError("mask dimensions " + formatDims(d) +
                             " exceed OpenVDB's int32 coordinates");
    auto grid = openvdb::MaskGrid::create(false);
    grid->setName("mask");
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setTransform(transformFromGeometry(geometry));
    return grid;
}

}  // namespace

void initializeOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr transformFromGeometry(const Geometry& geometry) {
    const glm::dmat4 m = geometry.worldFromVoxel();
    if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
        throw InputError(
            "mask geometry: worldFromVoxel is not affine (its last row must be "
            "0 0 0 1)");
    // glm is column-major with column vectors (m[col][row]); OpenVDB multiplies row vectors on
    // the left (v * M, translation in row 3), so M[i][j] = m[i][j] with no transpose.
    openvdb::math::Mat4d vdb;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) vdb[i][j] = m[i][j];
    try {
        return openvdb::math::Transform::createLinearTransform(vdb);
    } catch (const openvdb::Exception& e) {
        throw InputError(std::string("mask geometry: worldFromVoxel is not a valid affine map (") +
                         e.what() + ")");
    }
}

openvdb::MaskGrid::Ptr gridFromMask(const Mask& mask, bool threaded) {
    const Dims& d = mask.dims();
    auto grid = emptyMaskGrid(d, mask.geometry());
    if (mask.empty()) return grid;

    // 1. Blocks, in parallel over block rows (ky, kz): empty, full, or a leaf.
    const int64_t bx = ceilDiv(d[0], kLeafDim), by = ceilDiv(d[1], kLeafDim),
                  bz = ceilDiv(d[2], kLeafDim);
    std::vector<uint8_t> state(size_t(bx * by * bz), kEmpty);
    std::vector<std::unique_ptr<Leaf>> leaves(state.size());
    parallelFor(
        0, by * bz, 8,
        [&](int64_t r) {
            blockRow(mask, r % by, r / by, 0, state.data() + bx * r, leaves.data() + bx * r);
        },
        threaded);

    // 2. Node1s (128^3), in parallel: leaves and tiles; a node of 4096 full blocks is full.
    const int64_t nx = ceilDiv(bx, kNode1Blocks), ny = ceilDiv(by, kNode1Blocks),
                  nz = ceilDiv(bz, kNode1Blocks);
    std::vector<uint8_t> nodeState(size_t(nx * ny * nz), kEmpty);
    std::vector<std::unique_ptr<Node1>> nodes(nodeState.size());
    parallelFor(
        0, nx * ny * nz, 1,
        [&](int64_t n) {
            const int64_t ix = n % nx, iy = (n / nx) % ny, iz = n / (nx * ny);
            const openvdb::Coord origin(int(ix * Node1::DIM), int(iy * Node1::DIM),
                                        int(iz * Node1::DIM));
            std::unique_ptr<Node1> node;
            int64_t full = 0;
            for (int64_t kz = iz * kNode1Blocks; kz < std::min(bz, (iz + 1) * kNode1Blocks); ++kz)
                for (int64_t ky = iy * kNode1Blocks; ky < std::min(by, (iy + 1) * kNode1Blocks);
                     ++ky)
                    for (int64_t kx = ix * kNode1Blocks; kx < std::min(bx, (ix + 1) * kNode1Blocks);
                         ++kx) {
                        const size_t b = size_t(kx + bx * (ky + by * kz));
                        if (state[b] == kEmpty) continue;
                        if (!node) node = std::make_unique<Node1>(origin, false, false);
                        const openvdb::Coord c(int(kx * kLeafDim), int(ky * kLeafDim),
                                               int(kz * kLeafDim));
                        if (state[b] == kFull) {
                            node->addTile(Node1::coordToOffset(c), true, true);
                            ++full;
                        } else {
                            node->addChild(leaves[b].release());
                        }
                    }
            if (!node) return;
            if (full == Node1::NUM_VALUES) {
                nodeState[size_t(n)] = kFull;
            } else {
                nodes[size_t(n)] = std::move(node);
                nodeState[size_t(n)] = kPartial;
            }
        },
        threaded);

    // 3. Node2s (4096^3) and the root, serially: a handful of nodes for any real volume.
    RootNode& root = grid->tree().root();
    const int64_t mx = ceilDiv(nx, kNode2Nodes), my = ceilDiv(ny, kNode2Nodes),
                  mz = ceilDiv(nz, kNode2Nodes);
    for (int64_t jz = 0; jz < mz; ++jz)
        for (int64_t jy = 0; jy < my; ++jy)
            for (int64_t jx = 0; jx < mx; ++jx) {
                const openvdb::Coord origin(int(jx * Node2::DIM), int(jy * Node2::DIM),
                                            int(jz * Node2::DIM));
                std::unique_ptr<Node2> node;
                int64_t full = 0;
                for (int64_t iz = jz * kNode2Nodes; iz < std::min(nz, (jz + 1) * kNode2Nodes); ++iz)
                    for (int64_t iy = jy * kNode2Nodes; iy < std::min(ny, (jy + 1) * kNode2Nodes);
                         ++iy)
                        for (int64_t ix = jx * kNode2Nodes;
                             ix < std::min(nx, (jx + 1) * kNode2Nodes); ++ix) {
                            const size_t n = size_t(ix + nx * (iy + ny * iz));
                            if (nodeState[n] == kEmpty) continue;
                            if (!node) node = std::make_unique<Node2>(origin, false, false);
                            const openvdb::Coord c(int(ix * Node1::DIM), int(iy * Node1::DIM),
                                                   int(iz * Node1::DIM));
                            if (nodeState[n] == kFull) {
                                node->addTile(Node2::coordToOffset(c), true, true);
                                ++full;
                            } else {
                                node->addChild(nodes[n].release());
                            }
                        }
                if (!node) continue;
                if (full == Node2::NUM_VALUES)
                    root.addTile(origin, true, true);
                else
                    root.addChild(node.release());
            }
    return grid;
}

MaskGridBuilder::MaskGridBuilder(const Dims& dims, const Geometry& geometry)
    : mDims(dims), mGrid(emptyMaskGrid(dims, geometry)),
      mPending({dims[0], dims[1], std::min<int64_t>(kLeafDim, dims[2])}) {}

void MaskGridBuilder::add(const Mask& rows, int64_t z0, bool threaded) {
    const Dims& r = rows.dims();
    if (r[0] != mDims[0] || r[1] != mDims[1] || z0 != mPendingZ + mPendingRows ||
        z0 + r[2] > mDims[2])
        throw UsageError("mask rows of " + formatDims(r) + " at z = " + std::to_string(z0) +
                         " do not follow row " + std::to_string(mPendingZ + mPendingRows) +
                         " of a mask of " + formatDims(mDims));
    const int64_t rowWords = mPending.wordsPerRow() * mDims[1];
    for (int64_t z = 0; z < r[2];) {
        const int64_t n = std::min(r[2] - z, kLeafDim - mPendingRows);
        std::copy(rows.row(0, z), rows.row(0, z) + n * rowWords, mPending.row(0, mPendingRows));
        mPendingRows += n;
        z += n;
        if (mPendingRows == kLeafDim) flush(kLeafDim, threaded);
    }
}

void MaskGridBuilder::flush(int64_t rows, bool threaded) {
    // The rows past `rows` of a last, shorter group must read as empty.
    std::fill(mPending.row(0, rows), mPending.words() + mPending.wordCount(), uint64_t(0));
    const int64_t bx = ceilDiv(mDims[0], kLeafDim), by = ceilDiv(mDims[1], kLeafDim);
    std::vector<uint8_t> state(size_t(bx * by));
    std::vector<std::unique_ptr<Leaf>> leaves(state.size());
    parallelFor(
        0, by, 8,
        [&](int64_t ky) {
            blockRow(mPending, ky, 0, mPendingZ, state.data() + bx * ky, leaves.data() + bx * ky);
        },
        threaded);
    MaskTree& tree = mGrid->tree();
    for (int64_t ky = 0; ky < by; ++ky)
        for (int64_t kx = 0; kx < bx; ++kx) {
            const size_t b = size_t(kx + bx * ky);
            if (state[b] == kFull)
                tree.addTile(1, openvdb::Coord(int(kx * kLeafDim), int(ky * kLeafDim), int(mPendingZ)),
                             true, true);
            else if (state[b] == kPartial)
                tree.addLeaf(leaves[b].release());
        }
    std::fill(mPending.words(), mPending.words() + mPending.wordCount(), uint64_t(0));
    mPendingZ += rows;
    mPendingRows = 0;
}

openvdb::MaskGrid::Ptr MaskGridBuilder::finish(bool threaded) {
    if (mPendingRows > 0) flush(mPendingRows, threaded);
    if (mPendingZ != mDims[2])
        throw UsageError("the mask grid has rows up to z = " + std::to_string(mPendingZ) +
                         " of " + std::to_string(mDims[2]));
    // Full blocks were added as tiles one by one; pruning merges full 128^3 and 4096^3 nodes
    // into tiles of their parents, as gridFromMask builds them.
    mGrid->tree().prune();
    return mGrid;
}

Mask maskFromGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                  bool threaded) {
    Mask mask(dims, geometry);
    const MaskTree& tree = grid.tree();
    openvdb::CoordBBox box;
    if (!tree.evalActiveVoxelBoundingBox(box)) return mask;
    if (box.min().x() < 0 || box.min().y() < 0 || box.min().z() < 0 || box.max().x() >= dims[0] ||
        box.max().y() >= dims[1] || box.max().z() >= dims[2])
        throw InputError("mask grid '" + grid.getName() + "': active voxels span " +
                         formatBox(box) + ", outside the mask dims " + formatDims(dims) +
                         " (valid indices 0..dims-1)");

    // Leaves and active tiles, bucketed by the 8-voxel z slab they touch. Slabs own disjoint
    // rows, so they can be rasterised in parallel without sharing a word.
    const int64_t bz = ceilDiv(dims[2], kLeafDim);
    std::vector<std::vector<const Leaf*>> slabLeaves(static_cast<size_t>(bz));
    std::vector<std::vector<openvdb::CoordBBox>> slabTiles(static_cast<size_t>(bz));
    for (auto it = tree.cbeginLeaf(); it; ++it) {
        const openvdb::Coord& o = it->origin();
        // A leaf outside dims can only be an empty one (the box check above saw no voxel there).
        if (o.x() < 0 || o.y() < 0 || o.z() < 0 || o.x() >= dims[0] || o.y() >= dims[1] ||
            o.z() >= dims[2])
            continue;
        slabLeaves[size_t(o.z() / kLeafDim)].push_back(&*it);
    }
    auto tile = tree.cbeginValueOn();
    tile.setMaxDepth(MaskTree::ValueOnCIter::LEAF_DEPTH - 1);  // tiles only, not leaf voxels
    for (; tile; ++tile) {
        const openvdb::CoordBBox b = tile.getBoundingBox();
        for (int64_t k = b.min().z() / kLeafDim; k <= b.max().z() / kLeafDim; ++k)
            slabTiles[size_t(k)].push_back(b);
    }

    parallelFor(
        0, bz, 1,
        [&](int64_t k) {
            const int64_t z0 = k * kLeafDim, z1 = std::min(dims[2], z0 + kLeafDim);
            for (const openvdb::CoordBBox& b : slabTiles[size_t(k)])
                for (int64_t z = std::max<int64_t>(z0, b.min().z());
                     z < std::min<int64_t>(z1, b.max().z() + 1); ++z)
                    for (int64_t y = b.min().y(); y <= b.max().y(); ++y)
                        setBitRange(mask.row(y, z), b.min().x(), int64_t(b.max().x()) + 1);
            for (const Leaf* leaf : slabLeaves[size_t(k)]) {
                uint64_t p[8];
                for (int x = 0; x < 8; ++x) p[x] = leaf->getValueMask().getWord<uint64_t>(x);
                leafWordsToRows(p);  // p[y] byte z = row byte of (y, z)
                const openvdb::Coord& o = leaf->origin();
                const int64_t word = o.x() >> 6, shift = o.x() & 63;
                for (int y = 0; y < 8 && o.y() + y < dims[1]; ++y)
                    for (int z = 0; z < 8 && o.z() + z < dims[2]; ++z)
                        if (const uint64_t byte = (p[y] >> (8 * z)) & 0xffu)
                            mask.row(o.y() + y, o.z() + z)[word] |= byte << shift;
            }
        },
        threaded);
    return mask;
}

Mask maskRowsFromGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                      int64_t z0, int64_t z1, bool threaded) {
    if (z0 < 0 || z0 > z1 || z1 > dims[2])
        throw UsageError("mask rows " + std::to_string(z0) + " .. " + std::to_string(z1) +
                         " do not lie in a mask of " + formatDims(dims));
    Mask rows({dims[0], dims[1], z1 - z0}, subGridGeometry(geometry, {0, 0, z0}));
    if (rows.empty()) return rows;
    const MaskTree& tree = grid.tree();
    const int64_t bx = ceilDiv(dims[0], kLeafDim), by = ceilDiv(dims[1], kLeafDim);
    const int64_t k0 = z0 / kLeafDim, k1 = ceilDiv(z1, kLeafDim);
    // Block rows (ky, kz) own disjoint rows of the output, so they fill in parallel.
    parallelChunks(
        0, by * (k1 - k0), 4,
        [&](int64_t r0, int64_t r1) {
            openvdb::tree::ValueAccessor<const MaskTree> acc(tree);
            for (int64_t r = r0; r < r1; ++r) {
                const int64_t ky = r % by, kz = k0 + r / by;
                const int64_t y0 = ky * kLeafDim, bz0 = kz * kLeafDim;
                const int64_t zLo = std::max(z0, bz0), zHi = std::min(z1, bz0 + kLeafDim);
                const int64_t yHi = std::min(dims[1], y0 + kLeafDim);
                for (int64_t kx = 0; kx < bx; ++kx) {
                    const openvdb::Coord c(int(kx * kLeafDim), int(y0), int(bz0));
                    if (const Leaf* leaf = acc.probeConstLeaf(c)) {
                        uint64_t p[8];
                        for (int x = 0; x < 8; ++x) p[x] = leaf->getValueMask().getWord<uint64_t>(x);
                        leafWordsToRows(p);  // p[y] byte z = row byte of (y, z)
                        const int64_t word = c.x() >> 6, shift = c.x() & 63;
                        for (int64_t y = y0; y < yHi; ++y)
                            for (int64_t z = zLo; z < zHi; ++z)
                                if (const uint64_t byte = (p[y - y0] >> (8 * (z - bz0))) & 0xffu)
                                    rows.row(y, z - z0)[word] |= byte << shift;
                    } else if (acc.isValueOn(c)) {
                        // An active tile covers the whole block (tiles are whole blocks).
                        const int64_t xHi = std::min(dims[0], c.x() + kLeafDim);
                        for (int64_t y = y0; y < yHi; ++y)
                            for (int64_t z = zLo; z < zHi; ++z)
                                setBitRange(rows.row(y, z - z0), c.x(), xHi);
                    }
                }
            }
        },
        threaded);
    return rows;
}

namespace {

// OpenVDB's archive writer is protected; this exposes it for an in-memory, seekable stream so
// the bytes can be fixed up (the UUID) before they reach the file.
class BufferArchive : public openvdb::io::Archive {
public:
    void writeTo(std::ostream& os, const openvdb::GridCPtrVec& grids,
                 const openvdb::MetaMap& meta) const {
        write(os, grids, /*seekable=*/true, meta);
    }
};

// A read-only, seekable stream buffer over bytes in memory (no copy).
class MemoryBuffer : public std::streambuf {
public:
    MemoryBuffer(const char* data, size_t size) {
        char* p = const_cast<char*>(data);
        setg(p, p, p + size);
    }

protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir,
                     std::ios_base::openmode which) override {
        if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
        const off_type base = dir == std::ios_base::beg   ? 0
                              : dir == std::ios_base::cur ? off_type(gptr() - eback())
                                                          : off_type(egptr() - eback());
        const off_type to = base + off;
        if (to < 0 || to > off_type(egptr() - eback())) return pos_type(off_type(-1));
        setg(eback(), eback() + to, egptr());
        return pos_type(to);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }
};

// The archive header: int64 magic, uint32 file version, uint32 x 2 library version, one byte
// "has grid offsets", then the UUID as 36 characters (Archive::writeHeader).
constexpr size_t kUuidOffset = 8 + 4 + 4 + 4 + 1;
constexpr size_t kUuidChars = 36;
// OpenVDB's own ZIP or Blosc reach only the internal nodes' tile arrays, which the active-value
// packing already makes nearly empty for a mask, and would hide redundancy from the outer pass.
constexpr uint32_t kVdbCompression = openvdb::io::COMPRESS_ACTIVE_MASK;
// The outer codec (the header says why): zstd level 9, one frame per 1 MiB of stream.
constexpr int kZstdLevel = 9;
constexpr size_t kZstdChunk = size_t(1) << 20;

bool looksLikeUuid(const std::string& bytes) {
    if (bytes.size() < kUuidOffset + kUuidChars) return false;
    for (size_t i = 0; i < kUuidChars; ++i) {
        const char c = bytes[kUuidOffset + i];
        const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash ? c != '-' : !std::isxdigit(static_cast<unsigned char>(c))) return false;
    }
    return true;
}

bool isVdbStream(const std::string& bytes) {
    int64_t magic = 0;
    if (bytes.size() >= sizeof(magic)) std::memcpy(&magic, bytes.data(), sizeof(magic));
    return magic == openvdb::OPENVDB_MAGIC && looksLikeUuid(bytes);
}

bool isGzip(const std::string& bytes) {
    return bytes.size() >= 2 && uint8_t(bytes[0]) == 0x1f && uint8_t(bytes[1]) == 0x8b;
}

// UUID from the SHA-256 of everything but the UUID field: version 8 (custom), RFC variant.
std::string contentUuid(const std::string& bytes) {
    Sha256 h;
    h.update(bytes.data(), kUuidOffset);
    h.update(bytes.data() + kUuidOffset + kUuidChars, bytes.size() - kUuidOffset - kUuidChars);
    std::string hex = h.hex().substr(0, 32);
    hex[12] = '8';
    hex[16] = "89ab"[std::stoi(hex.substr(16, 1), nullptr, 16) & 3];
    return hex.substr(0, 8) + "-" + hex.substr(8, 4) + "-" + hex.substr(12, 4) + "-" +
           hex.substr(16, 4) + "-" + hex.substr(20, 12);
}

// zlib takes at most 4 GiB per call; feed it in pieces of 1 GiB.
constexpr size_t kZlibPiece = size_t(1) << 30;

// Inflates one gzip member; zlib checks its CRC-32 and length, so truncation and corruption are
// caught here. Bytes after the member are an error too.
std::string gunzip(const std::string& in, const std::string& what) {
    const auto corrupt = [&](const std::string& why) {
        return InputError(what + ": the mask grid file is truncated or corrupt (gzip: " + why +
                          ")");
    };
    z_stream s{};
    if (inflateInit2(&s, 15 + 16) != Z_OK) throw Error(what + ": zlib inflateInit2 failed");
    // ISIZE (the length mod 2^32) is only a hint; deflate cannot expand more than 1032:1.
    uint32_t isize = 0;
    if (in.size() >= 4) std::memcpy(&isize, in.data() + in.size() - 4, 4);
    std::string out(std::max<size_t>(64, std::min<size_t>(isize, in.size() * 1032 + 64)), '\0');
    size_t inPos = 0, outPos = 0;
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
        if (outPos == out.size()) out.resize(out.size() * 2);
        const size_t inPiece = std::min(in.size() - inPos, kZlibPiece);
        const size_t outPiece = std::min(out.size() - outPos, kZlibPiece);
        s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + inPos));
        s.avail_in = uInt(inPiece);
        s.next_out = reinterpret_cast<Bytef*>(out.data() + outPos);
        s.avail_out = uInt(outPiece);
        rc = inflate(&s, Z_NO_FLUSH);
        inPos += inPiece - s.avail_in;
        outPos += outPiece - s.avail_out;
        const bool ended = rc == Z_BUF_ERROR && inPos == in.size();
        if (ended || (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR)) {
            const std::string why = ended ? "the stream ends early" : s.msg ? s.msg : zError(rc);
            inflateEnd(&s);
            throw corrupt(why);
        }
    }
    inflateEnd(&s);
    if (inPos != in.size())
        throw corrupt(std::to_string(in.size() - inPos) + " bytes after the end of the stream");
    out.resize(outPos);
    return out;
}

std::string readBytes(const std::filesystem::path& file) {
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec))
        throw IoError(file.string() + ": cannot read the mask grid file: it is a directory");
    std::string bytes;
    try {
        std::ifstream f(file, std::ios::binary);
        if (!f) throw IoError(file.string() + ": cannot open the mask grid file for reading");
        f.seekg(0, std::ios::end);
        const std::streamoff size = f.tellg();
        f.seekg(0, std::ios::beg);
        if (!f || size < 0) throw IoError(file.string() + ": cannot size the mask grid file");
        bytes.resize(size_t(size));
        f.read(bytes.data(), std::streamsize(size));
        if (!f) throw IoError(file.string() + ": reading the mask grid file failed");
    } catch (const std::ios_base::failure& e) {
        throw IoError(file.string() + ": reading the mask grid file failed (" + e.what() + ")");
    }
    return bytes;
}

}  // namespace

void writeMaskGrid(const openvdb::MaskGrid& grid, const std::filesystem::path& file,
                   const std::map<std::string, std::string>& metadata) {
    initializeOpenVdb();
    std::string bytes;
    try {
        openvdb::MetaMap meta;
        for (const auto& [key, value] : metadata)
            meta.insertMeta(key, openvdb::StringMetadata(value));
        BufferArchive archive;
        archive.setCompression(kVdbCompression);
        archive.setGridStatsMetadataEnabled(true);
        // A non-owning pointer: the archive only reads the grid during the call.
        openvdb::GridCPtrVec grids{openvdb::MaskGrid::ConstPtr(&grid, [](const void*) {})};
        std::ostringstream os(std::ios::binary);
        archive.writeTo(os, grids, meta);
        bytes = std::move(os).str();
    } catch (const openvdb::Exception& e) {
        throw UsageError(file.string() + ": cannot encode the mask grid (" + e.what() + ")");
    }
    if (!looksLikeUuid(bytes))
        throw Error(file.string() + ": unexpected OpenVDB archive header layout (no UUID at byte " +
                    std::to_string(kUuidOffset) + ")");
    const std::string uuid = contentUuid(bytes);
    std::copy(uuid.begin(), uuid.end(), bytes.begin() + kUuidOffset);
    bytes = compressChunkedZstd(bytes, kZstdLevel, kZstdChunk, file.string());

    // stdio rather than a stream, so that the reason (a full disk) reaches the message.
    std::FILE* f = std::fopen(file.c_str(), "wb");
    if (!f)
        throw IoError(file.string() + ": cannot open the mask grid file for writing: " + std::strerror(errno));
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const int writeErr = errno;
    const bool closed = std::fclose(f) == 0;
    if (!written || !closed)
        throw IoError(file.string() + ": writing the mask grid file failed: " +
                      std::strerror(written ? errno : writeErr));
}

openvdb::MaskGrid::Ptr readMaskGrid(const std::filesystem::path& file,
                                    std::map<std::string, std::string>* metadata) {
    initializeOpenVdb();
    std::string bytes = readBytes(file);
    if (isChunkedZstd(bytes)) {
        bytes = decompressChunkedZstd(bytes, file.string());  // index CRC and frame checksums
        if (!isVdbStream(bytes))
            throw InputError(file.string() + ": the zstd frames do not hold an OpenVDB stream");
    } else if (isGzip(bytes)) {
        // The form written before the zstd container (.vdb.gz): still read.
        bytes = gunzip(bytes, file.string());  // CRC-checked
        if (!isVdbStream(bytes))
            throw InputError(file.string() + ": the gzip member does not hold an OpenVDB stream");
    } else if (isVdbStream(bytes)) {
        // A bare stream (e.g. gunzipped by hand) has no CRC: its content UUID checks it instead.
        if (bytes.compare(kUuidOffset, kUuidChars, contentUuid(bytes)) != 0)
            throw InputError(file.string() +
                             ": the mask grid is truncated or corrupt (its content does not "
                             "match its UUID " +
                             bytes.substr(kUuidOffset, kUuidChars) + ")");
    } else {
        throw InputError(file.string() + ": not a mask grid file (" + std::to_string(bytes.size()) +
                         " bytes, neither a chunked zstd container, a gzip member nor an OpenVDB "
                         "stream)");
    }
    openvdb::GridPtrVecPtr grids;
    openvdb::MetaMap::Ptr meta;
    try {
        MemoryBuffer buffer(bytes.data(), bytes.size());
        std::istream is(&buffer);
        openvdb::io::Stream stream(is, /*delayLoad=*/false);
        grids = stream.getGrids();
        meta = stream.getMetadata();
    } catch (const std::exception& e) {
        throw InputError(file.string() + ": cannot decode the mask grid (" + e.what() + ")");
    }
    if (!grids || grids->size() != 1)
        throw InputError(file.string() + ": expected exactly one grid, found " +
                         std::to_string(grids ? grids->size() : 0));
    auto grid = openvdb::gridPtrCast<openvdb::MaskGrid>(grids->front());
    if (!grid)
        throw InputError(file.string() + ": the grid is a " + grids->front()->type() +
                         ", expected a MaskGrid (" + openvdb::MaskGrid::gridType() + ")");
    if (metadata) {
        metadata->clear();
        if (meta)
            for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it)
                (*metadata)[it->first] = it->second ? it->second->str() : std::string();
    }
    return grid;
}

}  // namespace cryoatlas
