#include "atlas/core/chunked_zstd.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <zlib.h>
#include <zstd.h>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas {
namespace {

constexpr uint32_t kSkippableMagic = 0x184D2A5Cu;  // one of the 16 skippable-frame magics
constexpr char kTag[8] = {'C', 'R', 'Y', 'O', 'Z', 'S', 'T', 'D'};
constexpr uint32_t kLayoutVersion = 1;
constexpr size_t kFixedPayload = 8 + 4 + 4 + 8 + 4 + 4;  // tag .. frame count, and the CRC
constexpr size_t kMinChunk = size_t(1) << 10, kMaxChunk = size_t(1) << 30;
// A zstd block holds at most 128 KiB and takes at least 4 bytes (an RLE block), so no frame
// expands more than 32768:1; checked before the output is allocated.
constexpr uint64_t kMaxRatio = 32768;

void putU32(std::string& s, uint32_t v) {
    for (int i = 0; i < 4; ++i) s.push_back(char((v >> (8 * i)) & 0xffu));
}
void putU64(std::string& s, uint64_t v) {
    for (int i = 0; i < 8; ++i) s.push_back(char((v >> (8 * i)) & 0xffu));
}
uint32_t getU32(const char* p) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(p[i])) << (8 * i);
    return v;
}
uint64_t getU64(const char* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(uint8_t(p[i])) << (8 * i);
    return v;
}

uint32_t crc32Of(const char* data, size_t size) {
    uLong crc = crc32(0L, Z_NULL, 0);
    constexpr size_t kPiece = size_t(1) << 30;  // zlib takes a uInt length
    for (size_t pos = 0; pos < size; pos += kPiece)
        crc = crc32(crc, reinterpret_cast<const Bytef*>(data + pos),
                    uInt(std::min(kPiece, size - pos)));
    return uint32_t(crc);
}

struct CCtxFree {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxFree {
    void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
using CCtxPtr = std::unique_ptr<ZSTD_CCtx, CCtxFree>;
using DCtxPtr = std::unique_ptr<ZSTD_DCtx, DCtxFree>;

}  // namespace

bool isChunkedZstd(std::string_view bytes) {
    return bytes.size() >= 8 + sizeof(kTag) && getU32(bytes.data()) == kSkippableMagic &&
           std::memcmp(bytes.data() + 8, kTag, sizeof(kTag)) == 0;
}

std::string compressChunkedZstd(std::string_view content, int level, size_t chunkBytes,
                                const std::string& what, bool threaded) {
    if (level < 1 || level > ZSTD_maxCLevel())
        throw UsageError(what + ": zstd level " + std::to_string(level) + " is outside 1.." +
                         std::to_string(ZSTD_maxCLevel()));
    if (chunkBytes < kMinChunk || chunkBytes > kMaxChunk)
        throw UsageError(what + ": zstd chunk of " + std::to_string(chunkBytes) +
                         " bytes is outside 1 KiB .. 1 GiB");
    const size_t frames = (content.size() + chunkBytes - 1) / chunkBytes;
    if (frames > (size_t(UINT32_MAX) - kFixedPayload) / 8)
        throw UsageError(what + ": " + std::to_string(content.size()) +
                         " bytes need too many zstd frames of " + std::to_string(chunkBytes));
    std::vector<std::string> parts(frames);
    std::vector<std::string> errors(frames);
    // A context per thread, reset per frame: a frame's bytes do not depend on the context's past.
    tbb::enumerable_thread_specific<CCtxPtr> contexts([] { return CCtxPtr(ZSTD_createCCtx()); });
    parallelFor(
        0, int64_t(frames), 1,
        [&](int64_t i) {
            ZSTD_CCtx* c = contexts.local().get();
            const size_t begin = size_t(i) * chunkBytes;
            const size_t n = std::min(chunkBytes, content.size() - begin);
            std::string out(ZSTD_compressBound(n), '\0');
            size_t rc = c ? ZSTD_CCtx_reset(c, ZSTD_reset_session_and_parameters)
                          : size_t(-1);  // an allocation failure reads as an error
            if (!ZSTD_isError(rc)) rc = ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
            if (!ZSTD_isError(rc)) rc = ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 1);
            if (!ZSTD_isError(rc)) rc = ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 1);
            if (!ZSTD_isError(rc))
                rc = ZSTD_compress2(c, out.data(), out.size(), content.data() + begin, n);
            if (ZSTD_isError(rc)) {
                errors[size_t(i)] = ZSTD_getErrorName(rc);
                return;
            }
            out.resize(rc);
            parts[size_t(i)] = std::move(out);
        },
        threaded);
    for (size_t i = 0; i < frames; ++i)
        if (!errors[i].empty())
            throw Error(what + ": zstd compression of frame " + std::to_string(i) + " failed (" +
                        errors[i] + ")");

    std::string out;
    const size_t payload = kFixedPayload + 8 * frames;
    size_t total = 8 + payload;
    for (const std::string& p : parts) total += p.size();
    out.reserve(total);
    putU32(out, kSkippableMagic);
    putU32(out, uint32_t(payload));
    out.append(kTag, sizeof(kTag));
    putU32(out, kLayoutVersion);
    putU32(out, uint32_t(chunkBytes));
    putU64(out, content.size());
    putU32(out, uint32_t(frames));
    for (const std::string& p : parts) {
        putU32(out, uint32_t(p.size()));
        putU32(out, crc32Of(p.data(), p.size()));
    }
    putU32(out, crc32Of(out.data(), out.size()));
    for (const std::string& p : parts) out += p;
    return out;
}

std::string decompressChunkedZstd(std::string_view bytes, const std::string& what, bool threaded) {
    const auto corrupt = [&](const std::string& why) {
        return InputError(what + ": truncated or corrupt (chunked zstd: " + why + ")");
    };
    if (!isChunkedZstd(bytes)) throw InputError(what + ": not a chunked zstd container");
    const uint64_t payload = getU32(bytes.data() + 4);
    if (payload < kFixedPayload || (payload - kFixedPayload) % 8 != 0)
        throw corrupt("index of " + std::to_string(payload) + " bytes");
    if (bytes.size() < 8 + payload) throw corrupt("the index ends early");
    const char* index = bytes.data() + 8;
    const size_t crcAt = 8 + size_t(payload) - 4;
    if (getU32(bytes.data() + crcAt) != crc32Of(bytes.data(), crcAt))
        throw corrupt("index CRC-32 mismatch");
    const uint32_t version = getU32(index + 8);
    if (version != kLayoutVersion)
        throw InputError(what + ": chunked zstd layout version " + std::to_string(version) +
                         " is not supported (this build reads version " +
                         std::to_string(kLayoutVersion) + ")");
    const uint64_t chunk = getU32(index + 12), size = getU64(index + 16);
    const uint64_t frames = getU32(index + 24);
    if (frames != (payload - kFixedPayload) / 8) throw corrupt("frame count");
    if (chunk < kMinChunk || chunk > kMaxChunk) throw corrupt("chunk of " + std::to_string(chunk));
    if (frames != (size + chunk - 1) / chunk)
        throw corrupt(std::to_string(frames) + " frames for " + std::to_string(size) + " bytes");

    std::vector<uint64_t> offsets(frames + 1, 8 + payload);
    for (uint64_t i = 0; i < frames; ++i) {
        const uint64_t frameBytes = getU32(index + 28 + 8 * i);
        const uint64_t content = std::min(chunk, size - i * chunk);
        if (content > kMaxRatio * frameBytes)
            throw corrupt("frame " + std::to_string(i) + " of " + std::to_string(frameBytes) +
                          " bytes cannot hold " + std::to_string(content));
        offsets[i + 1] = offsets[i] + frameBytes;
    }
    if (offsets[frames] > bytes.size())
        throw corrupt("the frames end early (" + std::to_string(bytes.size()) + " of " +
                      std::to_string(offsets[frames]) + " bytes)");
    if (offsets[frames] < bytes.size())
        throw corrupt(std::to_string(bytes.size() - offsets[frames]) +
                      " bytes after the last frame");

    std::string out(size_t(size), '\0');
    std::vector<std::string> errors(frames);
    tbb::enumerable_thread_specific<DCtxPtr> contexts([] { return DCtxPtr(ZSTD_createDCtx()); });
    parallelFor(
        0, int64_t(frames), 1,
        [&](int64_t i) {
            const char* src = bytes.data() + offsets[size_t(i)];
            const size_t srcBytes = size_t(offsets[size_t(i) + 1] - offsets[size_t(i)]);
            const size_t content = size_t(std::min(chunk, size - uint64_t(i) * chunk));
            std::string& error = errors[size_t(i)];
            if (crc32Of(src, srcBytes) != getU32(index + 28 + 8 * i + 4)) {
                error = "CRC-32 mismatch";
                return;
            }
            // RFC 8878: magic, then the frame header descriptor, whose bit 2 is the checksum flag.
            if (srcBytes < 5 || getU32(src) != ZSTD_MAGICNUMBER) {
                error = "not a zstd frame";
                return;
            }
            if (!(uint8_t(src[4]) & 0x04)) {
                error = "no content checksum";
                return;
            }
            if (ZSTD_getFrameContentSize(src, srcBytes) != content) {
                error = "content size is not " + std::to_string(content);
                return;
            }
            if (ZSTD_findFrameCompressedSize(src, srcBytes) != srcBytes) {
                error = "frame size is not " + std::to_string(srcBytes);
                return;
            }
            ZSTD_DCtx* d = contexts.local().get();
            if (!d) {
                error = "out of memory";
                return;
            }
            const size_t rc =
                ZSTD_decompressDCtx(d, out.data() + size_t(i) * chunk, content, src, srcBytes);
            if (ZSTD_isError(rc))
                error = ZSTD_getErrorName(rc);
            else if (rc != content)
                error = std::to_string(rc) + " bytes, expected " + std::to_string(content);
        },
        threaded);
    for (uint64_t i = 0; i < frames; ++i)
        if (!errors[i].empty()) throw corrupt("frame " + std::to_string(i) + ": " + errors[i]);
    return out;
}

}  // namespace cryoatlas
