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
// Files: a .vdb.gz, i.e. one gzip member (RFC 1952) whose content is exactly an ordinary .vdb
// stream (`gunzip -c entry.vdb.gz > entry.vdb && vdb_print entry.vdb`). Why the wrapper: OpenVDB
// writes each MaskGrid leaf raw (its 64-byte value mask in the topology section, again in the
// buffer section, plus its origin: 140 bytes) whatever the compression flags, because
// COMPRESS_ZIP / BLOSC / ACTIVE_MASK only reach the internal nodes' tile arrays; a BoolGrid is
// worse (a third 64-byte buffer), and the fixed ~10 KB of upper-node masks weighs on small
// masks. So a bare .vdb is 2 to 5 times the gzip-6 dense uint8 NRRD of the same mask (measured
// on the phantom's objects, spheres and noise blobs). Deflate at level 9 brings it below that
// NRRD for every mask measured (bench/entry_blob.cpp; level 6 leaves the thin skin shell 1%
// above it, and deflate's 32 KiB window cannot reach a leaf's second copy). Inside, the stream
// keeps only COMPRESS_ACTIVE_MASK: its own ZIP would hide redundancy from the outer pass. The
// price is the write: level 9 is slow on surface-rich masks (seconds for a 512^3 noise-blob
// mask), so deflate runs in parallel over fixed chunks. readMaskGrid also takes a bare stream.
//
// Bytes are deterministic: OpenVDB's archive stamps every stream with a random UUID, and
// writeMaskGrid replaces it with one derived from the SHA-256 of the rest of the stream; the
// gzip header has no time stamp and the deflate chunks do not depend on threads. So the same
// grid and metadata give the same file (the store names blobs by content hash), for a given
// zlib and OpenVDB version. Truncated or corrupt files are caught before OpenVDB parses them:
// by the gzip CRC-32 and length, or for a bare stream by its content UUID.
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

/// Rasterises the grid's active tiles and leaves back into a Mask of `dims` with `geometry`
/// (word operations per row; the grid's own transform is not consulted). Throws InputError when
/// the grid has an active voxel outside [0, dims). Threaded over z slabs when `threaded`.
Mask maskFromGrid(const openvdb::MaskGrid& grid, const Dims& dims, const Geometry& geometry,
                  bool threaded = true);

/// Writes the grid as a gzip-wrapped .vdb stream (a .vdb.gz) with `metadata` as file-level
/// string metadata. The bytes are a pure function of (grid, metadata): the archive UUID is
/// derived from the content. The file is written in place (the caller does temp-file + fsync +
/// rename). Throws IoError naming the file when it cannot be written. Deflate is threaded over
/// fixed 1 MiB chunks of the stream, so the bytes do not depend on the thread count.
void writeMaskGrid(const openvdb::MaskGrid& grid, const std::filesystem::path& file,
                   const std::map<std::string, std::string>& metadata);

/// Reads a file written by writeMaskGrid (or its gunzipped .vdb); fills `metadata` (when given)
/// with the file-level metadata as strings. Throws IoError naming the file when it cannot be
/// opened or read, InputError naming it when it is truncated, corrupt (gzip CRC, or the content
/// UUID of a bare stream), not a mask grid file, or holds anything but one MaskGrid. No OpenVDB
/// exception escapes. Single-threaded.
openvdb::MaskGrid::Ptr readMaskGrid(const std::filesystem::path& file,
                                    std::map<std::string, std::string>* metadata = nullptr);

}  // namespace cryoatlas
