// A chunked zstd container: the input cut into fixed chunks, one zstd frame (RFC 8878) per chunk,
// compressed and decompressed in parallel on TBB, behind an index in a zstd skippable frame.
//
//   skippable frame   u32 magic 0x184D2A5C, u32 payload size P = 32 + 8 N, then the payload:
//                     8 bytes "CRYOZSTD", u32 layout version (1), u32 chunk bytes C,
//                     u64 content bytes S, u32 frame count N = ceil(S / C),
//                     N x (u32 frame bytes, u32 CRC-32 of the frame's bytes),
//                     u32 CRC-32 of every byte before it (from the magic on);
//   N zstd frames     frame i holds content bytes [i C, min(S, (i + 1) C)); each carries its
//                     content size and its content checksum (the low 32 bits of XXH64).
// All integers are little-endian. The whole is an ordinary zstd stream, whose decoders skip the
// index (`zstd -dc x.zst` gives the content back), and yet is told apart from any other zstd
// stream by its tag.
//
// Why chunks: a zstd frame is one sequential job, and zstd's own multithreading brings its own
// threads (the project uses TBB only). Chunks of a fixed size do not depend on the thread count,
// so neither do the bytes; each frame is compressed alone, single-threaded, at a fixed level, so
// the output is a pure function of (content, level, chunk size) for a given libzstd. The price
// is that no match crosses a chunk boundary. Why the index: frame sizes let a reader decompress
// every frame at once into its place, and a file cut at a frame boundary, or with bytes after
// the last frame, is refused even though each remaining frame would be valid on its own.
// Checks, before any content is used: the index's CRC-32, the file size against the frame sizes,
// each frame's CRC-32 (so any changed byte is refused, even one that zstd's decoder would not
// notice, such as an unused Huffman weight), each frame's header (content size and checksum
// flag present and as expected), and each frame's content checksum as it is decompressed.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace cryoatlas {

/// True when `bytes` begin with the container's index (its skippable-frame magic and tag); says
/// nothing about whether the rest is intact.
bool isChunkedZstd(std::string_view bytes);

/// Compresses `content` at zstd `level` (1..ZSTD_maxCLevel()) in frames of `chunkBytes` of
/// content each (1 KiB to 1 GiB). Threaded over frames when `threaded`; the bytes do not depend
/// on the thread count. Throws UsageError for a bad level or chunk size, Error (naming `what`)
/// when libzstd fails.
std::string compressChunkedZstd(std::string_view content, int level, size_t chunkBytes,
                                const std::string& what, bool threaded = true);

/// Decompresses a container written by compressChunkedZstd. Throws InputError naming `what` when
/// it is truncated, corrupt, has bytes after its last frame, or is not such a container.
/// Threaded over frames when `threaded`.
std::string decompressChunkedZstd(std::string_view bytes, const std::string& what,
                                  bool threaded = true);

}  // namespace cryoatlas
