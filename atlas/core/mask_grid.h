// The on-disk form of an atlas entry's mask: one OpenVDB MaskGrid in the source volume's index
// space, carrying the source's worldFromVoxel as an affine transform.
//
// Conversion works on whole 8^3 blocks, never voxel by voxel. A block's 64 row bytes are taken
// from the Mask's 64-bit row words and turned into the 8 words of an OpenVDB leaf's value mask by
// two 8x8 transposes (bits within a word, then bytes across words). A full block becomes an active
// tile and an empty block nothing; only blocks that the surface crosses become leaves. A 128^3
// node whose 4096 blocks are all full collapses into one tile of the node above, and so on up to
// the root, so the tree is canonical (the same mask always gives the same tree) and a solid organ
// costs its surface leaves plus a handful of tiles. Both directions run on TBB over fixed chunks
// (core/parallel.h), and the result is identical for any thread count.
//
// Files: the .vdb stream in a chunked zstd container (core/chunked_zstd.h): an index in a zstd
// skippable frame, then one zstd frame per 1 MiB of stream, so the file is an ordinary zstd
// stream whose content is exactly an ordinary .vdb stream (`zstd -dc BLOB > entry.vdb &&
// vdb_print entry.vdb`). Why a wrapper at all: OpenVDB writes each MaskGrid leaf raw (its
// 64-byte value mask in the topology section, again in the buffer section, plus its origin: 140
// bytes) whatever the compression flags, because LeafNode<ValueMask>::writeTopology and
// writeBuffers save the mask as is and only InternalNode::writeTopology goes through
// io::writeCompressedValues; so COMPRESS_ZIP / BLOSC / ACTIVE_MASK reach only the internal
// nodes' tile arrays. Measured (bench/entry_blob.cpp --codecs): COMPRESS_BLOSC leaves the bare
// stream within 0.4% of COMPRESS_ACTIVE_MASK alone on the phantom's objects and the noise blobs
// (3.7% smaller on the 512^3 sphere, whose 60k tiles it does reach), i.e. 1.8 to 4.9 times the
// gzip-6 dense uint8 NRRD of the same mask; inside zstd it changes the size by at most 0.3%
// either way. So the stream keeps only COMPRESS_ACTIVE_MASK (no Blosc needed to read it), and
// the outer codec does the work.
//
// Why zstd level 9 in 1 MiB frames, and not the gzip-9 of earlier blobs: on the same streams
// (ms = codec alone, 2 cores), gzip-9 took 106 ms for the thin skin shell (53.6 KB, 0.98 of its
// NRRD) and 8.4 s single-threaded for the 512^3 noise blobs (2.01 MB, 0.80), which made the
// write 2 to 3 times slower than the NRRD's. zstd by level, skin / noise blobs, bytes as a
// fraction of the NRRD: 1: 0.97 / 0.91, 3: 0.86 / 0.88, 6: 0.77 / 0.80, 9: 0.71 / 0.78 in 8 ms
// / 0.48 s, 12: 0.63 / 0.76 in 41 ms / 0.95 s, 19: 0.53 / 0.67 in 165 ms / 4.3 s. Level 9 is the
// highest whose write stays far below the NRRD's on every mask measured (a quarter of it for
// the skin, the worst case); at level 12 the skin's codec alone takes about half the NRRD's
// whole write. Level 9 is also the lowest that is smaller than gzip-9 on all four masks with
// most leaves (skin, fat: 27% and 22% smaller; sphere, blobs: 1% and 3%); on the small objects
// it is up to 75 bytes larger, 40 of them the container's index and checksums, and still 0.1
// to 0.42 of the NRRD. Frames of 1 MiB: the phantom's streams (under 300 KB) are one frame
// each, a 512^3 mask's 2 to 10, compressed and decompressed in parallel; bigger frames saved
// under 3% (4 MiB, or one frame for the whole stream) and give no parallelism. The price of
// frames: no match crosses a frame boundary.
//
// Bytes are deterministic: OpenVDB's archive stamps every stream with a random UUID, and
// writeMaskGrid replaces it with one derived from the SHA-256 of the rest of the stream; the
// frames are fixed chunks compressed alone at a fixed level, so they do not depend on threads.
// So the same grid and metadata give the same file (the store names blobs by content hash), for
// a given libzstd and OpenVDB version. Truncated or corrupt files are caught before OpenVDB
// parses them: by the container's CRC-32s (index and frames) and zstd's content checksums.
//
// Older blobs stay readable, told apart by their first bytes: a gzip member (1f 8b; the .vdb.gz
// written before, checked by its CRC-32 and length) and a bare .vdb stream (OpenVDB's magic;
// checked by its content UUID), beside the container (skippable-frame magic and tag).
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include <openvdb/openvdb.h>

#include "atlas/core/geometry.h"
#include "atlas/core/mask.h"

namespace cryoatlas {

/// Initialises OpenVDB (registers the grid types) once per process; thread-safe, cheap after the
/// first call. The functions below call it themselves.
void initializeOpenVdb();

/// The OpenVDB affine transform of `geometry`: index (i, j, k) maps to the same world point, in
/// mm, as geometry.worldFromVoxel(). Throws InputError when worldFromVoxel is not affine.
openvdb::math::Transform::Ptr transformFromGeometry(const Geometry& geometry);

/// The mask as a canonical sparse MaskGrid in voxel index space (voxel (x, y, z) is grid
/// coordinate (x, y, z)): full 8^3 blocks and full coarser nodes are active tiles, partly set
/// blocks are leaves. Grid name "mask", class unknown, transform = transformFromGeometry of the
/// mask's geometry. Threaded over blocks when `threaded`; the tree is the same for any thread
/// count. Throws UsageError when a dimension exceeds OpenVDB's int32 coordinates.
openvdb::MaskGrid::Ptr gridFromMask(const Mask& mask, bool threaded = true);

/// gridFromMask for a mask that arrives as z-slabs (a recipe run by slabs), never held whole:
/// slabs of any depth, in order; rows are buffered up to the next multiple of 8 in z, then their
/// blocks become leaves and tiles of the grid, and finish() prunes the tree, so the grid is the
/// canonical one gridFromMask gives for the whole mask. Memory: the grid plus 8 rows.
class MaskGridBuilder {
public:
    /// The whole mask's dims and geometry; UsageError as gridFromMask.
    MaskGridBuilder(const Dims& dims, const Geometry& geometry);
    /// The next rows: z0 must be where the previous ones ended, x and y the volume's.
    void add(const Mask& rows, int64_t z0, bool threaded = true);
    /// UsageError unless every row was added.
    openvdb::MaskGrid::Ptr finish(bool threaded = true);

private:
    void flush(int64_t rows, bool threaded);
    Dims mDims;
    openvdb::MaskGrid::Ptr mGrid;
    Mask mPending;           ///< 8 rows starting at mPendingZ, the first mPendingRows filled
    int64_t mPendingZ = 0;
    int64_t mPendingRows = 0;
};

/// Rasterises the grid's active tiles and leaves back into a Mask of `dims` with `geometry`
/// (word operations per row; the grid's own transform is not consulted). Throws InputError when
/// the grid has an active voxel outside [0, dims). Threaded over z slabs when `threaded`.
Mask maskFromGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                  bool threaded = true);

/// Rows z0 <= z < z1 of maskFromGrid(grid, dims, geometry), as a mask of those rows on their
/// sub-grid, never the whole mask: each 8^3 block of the rows is looked up in the tree (a leaf,
/// an active tile, or nothing), so the cost is the rows' blocks. Voxels outside dims are not
/// checked (maskFromGrid does). UsageError unless 0 <= z0 <= z1 <= dims.z. Threaded over block
/// rows.
Mask maskRowsFromGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                      int64_t z0, int64_t z1, bool threaded = true);

/// Writes the grid as a .vdb stream in chunked zstd frames with `metadata` as file-level string
/// metadata. The bytes are a pure function of (grid, metadata): the archive UUID is derived
/// from the content. The file is written in place (the caller does temp-file + fsync + rename).
/// Throws IoError naming the file when it cannot be written. zstd is threaded over fixed 1 MiB
/// frames of the stream, so the bytes do not depend on the thread count.
void writeMaskGrid(const openvdb::MaskGrid& grid, const std::filesystem::path& file,
                   const std::map<std::string, std::string>& metadata);

/// Reads a file written by writeMaskGrid, an older .vdb.gz blob, or a bare .vdb stream (as
/// `zstd -dc` or `gunzip -c` give it); fills `metadata` (when given) with the file-level metadata
/// as strings. Throws IoError naming the file when it cannot be opened or read, InputError
/// naming it when it is truncated, corrupt (the container's CRC-32s and zstd checksums, the
/// gzip CRC, or the content UUID of a bare stream), not a mask grid file, or holds anything but
/// one MaskGrid. No OpenVDB exception escapes. zstd frames are decompressed in parallel.
openvdb::MaskGrid::Ptr readMaskGrid(const std::filesystem::path& file,
                                    std::map<std::string, std::string>* metadata = nullptr);

}  // namespace cryoatlas
