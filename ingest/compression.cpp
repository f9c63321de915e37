// zlib and gzip streams with zlib itself. inflateBytes() opens the stream with windowBits 15 + 32,
// so zlib detects a zlib or a gzip header; concatenated gzip members (as `cat a.gz b.gz` makes)
// are read as one stream. Output is bounded before anything is allocated: deflate cannot expand
// data by more than about 1032:1, so a header that claims more than that from a small compressed
// payload is refused instead of allocating what it asks for (these readers face hostile files).
#include "ingest/compression.h"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstring>

#include "atlas/core/error.h"

namespace cryoatlas::ingest {

namespace {

// Deflate's best case is about 1032:1; the slack covers the stream headers of tiny inputs.
constexpr uint64_t kMaxRatio = 1032;
constexpr uint64_t kRatioSlack = 1024;

uint64_t maxInflatedBytes(size_t compressed) {
    const uint64_t c = compressed;
    if (c > (UINT64_MAX - kRatioSlack) / kMaxRatio) return UINT64_MAX;
    return c * kMaxRatio + kRatioSlack;
}

bool isGzipMagic(const uint8_t* p, size_t n) { return n >= 2 && p[0] == 0x1f && p[1] == 0x8b; }

// zlib counts in uInt; feed and drain in pieces no larger than that.
uInt clampToUInt(size_t n) { return static_cast<uInt>(std::min<size_t>(n, UINT_MAX)); }

class Inflater {
public:
    explicit Inflater(const std::string& what) : mWhat(what) {
        if (inflateInit2(&mStream, 15 + 32) != Z_OK)
            throw Error(mWhat + ": cannot initialise zlib");
    }
    ~Inflater() { inflateEnd(&mStream); }
    Inflater(const Inflater&) = delete;
    Inflater& operator=(const Inflater&) = delete;

    // Inflates all of [data, data + bytes) into `out`, growing it up to `limit` bytes. Returns the
    // number of bytes written; throws InputError on corrupt, truncated or oversized streams.
    size_t run(const uint8_t* data, size_t bytes, std::vector<uint8_t>& out, uint64_t limit,
               bool growable) {
        size_t inPos = 0, outPos = 0;
        for (;;) {
            if (outPos == out.size()) {
                if (!growable || out.size() >= limit) {
                    // Output is full: fine only if the stream has nothing more to give.
                    if (streamHasMore(data, bytes, inPos)) throw tooLong(limit);
                    break;
                }
                const uint64_t grown = std::max<uint64_t>(out.size() * 2, 1 << 16);
                out.resize(static_cast<size_t>(std::min<uint64_t>(grown, limit)));
            }
            mStream.next_in = const_cast<Bytef*>(data + inPos);
            mStream.avail_in = clampToUInt(bytes - inPos);
            mStream.next_out = out.data() + outPos;
            mStream.avail_out = clampToUInt(out.size() - outPos);
            const uInt inBefore = mStream.avail_in, outBefore = mStream.avail_out;
            const int rc = inflate(&mStream, Z_NO_FLUSH);
            inPos += inBefore - mStream.avail_in;
            outPos += outBefore - mStream.avail_out;
            if (rc == Z_STREAM_END) {
                if (!anotherMemberFollows(data, bytes, inPos)) break;
                inflateReset(&mStream);
                continue;
            }
            if (rc == Z_BUF_ERROR && inPos == bytes && mStream.avail_out > 0)
                throw InputError(mWhat + ": compressed data is truncated (the stream ends after " +
                                 std::to_string(outPos) + " bytes without its end marker)");
            if (rc != Z_OK && rc != Z_BUF_ERROR)
                throw InputError(mWhat + ": compressed data is corrupt (zlib: " +
                                 std::string(mStream.msg ? mStream.msg : zError(rc)) + ")");
        }
        return outPos;
    }

private:
    // After the end of one stream: true when another gzip member starts at inPos, false at the
    // end of the input; anything else after the end is corrupt.
    bool anotherMemberFollows(const uint8_t* data, size_t bytes, size_t inPos) const {
        if (inPos == bytes) return false;
        if (isGzipMagic(data + inPos, bytes - inPos)) return true;
        throw InputError(mWhat + ": " + std::to_string(bytes - inPos) +
                         " bytes of trailing data after the end of the compressed stream (the "
                         "file is corrupt)");
    }

    // True when inflating further would produce output (probe with a one-byte buffer).
    bool streamHasMore(const uint8_t* data, size_t bytes, size_t inPos) {
        uint8_t probe = 0;
        mStream.next_in = const_cast<Bytef*>(data + inPos);
        const uInt avail = clampToUInt(bytes - inPos);
        mStream.avail_in = avail;
        mStream.next_out = &probe;
        mStream.avail_out = 1;
        const int rc = inflate(&mStream, Z_NO_FLUSH);
        if (mStream.avail_out == 0) return true;
        if (rc == Z_STREAM_END)
            return anotherMemberFollows(data, bytes, inPos + (avail - mStream.avail_in));
        if (rc == Z_OK || rc == Z_BUF_ERROR)
            throw InputError(mWhat + ": compressed data is truncated (no end marker)");
        throw InputError(mWhat + ": compressed data is corrupt (zlib: " +
                         std::string(mStream.msg ? mStream.msg : zError(rc)) + ")");
    }

    InputError tooLong(uint64_t limit) const {
        return InputError(mWhat + ": compressed data inflates to more than the " +
                          std::to_string(limit) + " bytes expected");
    }

    std::string mWhat;
    z_stream mStream{};
};

}  // namespace

std::vector<uint8_t> inflateBytes(const uint8_t* data, size_t bytes, int64_t expectedBytes,
                                  const std::string& what) {
    const uint64_t bound = maxInflatedBytes(bytes);
    std::vector<uint8_t> out;
    Inflater inflater(what);
    if (expectedBytes >= 0) {
        if (uint64_t(expectedBytes) > bound)
            throw InputError(what + ": " + std::to_string(bytes) +
                             " bytes of compressed data cannot hold the " +
                             std::to_string(expectedBytes) +
                             " bytes that the header describes (the file is truncated or its "
                             "header is wrong)");
        out.resize(size_t(expectedBytes));
        const size_t got = inflater.run(data, bytes, out, uint64_t(expectedBytes), false);
        if (got != size_t(expectedBytes))
            throw InputError(what + ": compressed data inflates to " + std::to_string(got) +
                             " bytes, but the header needs " + std::to_string(expectedBytes));
        return out;
    }
    out.resize(static_cast<size_t>(std::min<uint64_t>(bound, std::max<size_t>(bytes * 4, 4096))));
    out.resize(inflater.run(data, bytes, out, bound, true));
    return out;
}

struct InflateFile::Impl {
    std::string what;
    std::FILE* file = nullptr;
    z_stream stream{};
    std::vector<uint8_t> buffer = std::vector<uint8_t>(size_t(1) << 20);
    bool eof = false;    // the file has no more bytes
    bool ended = false;  // the stream's last member ended and nothing follows

    // Keeps the unread input, and fills the rest of the buffer from the file.
    void refill() {
        const size_t keep = stream.avail_in;
        if (keep > 0 && stream.next_in != buffer.data()) std::memmove(buffer.data(), stream.next_in, keep);
        const size_t got = std::fread(buffer.data() + keep, 1, buffer.size() - keep, file);
        if (got == 0) {
            if (std::ferror(file)) throw IoError(what + ": reading compressed data failed");
            eof = true;
        }
        stream.next_in = buffer.data();
        stream.avail_in = uInt(keep + got);
    }
    InputError truncated() const {
        return InputError(what + ": compressed data is truncated (the stream ends without its end "
                                 "marker)");
    }
    // After a member's end: another gzip member, the end of the file, or corrupt trailing data.
    void afterMember() {
        if (stream.avail_in < 2 && !eof) refill();
        if (stream.avail_in == 0 && eof) {
            ended = true;
            return;
        }
        if (isGzipMagic(stream.next_in, stream.avail_in)) {
            inflateReset(&stream);
            return;
        }
        throw InputError(what + ": trailing data after the end of the compressed stream (the "
                                "file is corrupt)");
    }
    // Inflates into [dst, dst + n); returns the bytes produced (fewer only at the stream's end).
    size_t inflateSome(uint8_t* dst, size_t n) {
        size_t done = 0;
        while (done < n && !ended) {
            if (stream.avail_in == 0) {
                refill();
                if (stream.avail_in == 0) throw truncated();
            }
            stream.next_out = dst + done;
            stream.avail_out = clampToUInt(n - done);
            const uInt before = stream.avail_out;
            const int rc = inflate(&stream, Z_NO_FLUSH);
            done += before - stream.avail_out;
            if (rc == Z_STREAM_END) {
                afterMember();
            } else if (rc == Z_BUF_ERROR) {
                if (stream.avail_in == 0 && eof) throw truncated();
            } else if (rc != Z_OK) {
                throw InputError(what + ": compressed data is corrupt (zlib: " +
                                 std::string(stream.msg ? stream.msg : zError(rc)) + ")");
            }
        }
        return done;
    }
};

InflateFile::InflateFile(const std::filesystem::path& path, uint64_t offset, std::string what)
    : m(std::make_unique<Impl>()) {
    m->what = std::move(what);
    m->file = std::fopen(path.c_str(), "rb");
    if (!m->file) throw InputError(m->what + ": cannot open " + path.string());
    if (std::fseek(m->file, long(offset), SEEK_SET) != 0) {
        std::fclose(m->file);
        throw InputError(m->what + ": cannot seek to byte " + std::to_string(offset));
    }
    if (inflateInit2(&m->stream, 15 + 32) != Z_OK) {
        std::fclose(m->file);
        throw Error(m->what + ": cannot initialise zlib");
    }
}

InflateFile::~InflateFile() {
    inflateEnd(&m->stream);
    std::fclose(m->file);
}

void InflateFile::read(uint8_t* dst, size_t n) {
    if (m->inflateSome(dst, n) != n) throw m->truncated();
}

void InflateFile::skip(uint64_t n) {
    std::vector<uint8_t> sink(size_t(std::min<uint64_t>(n, uint64_t(1) << 20)));
    while (n > 0) {
        const size_t k = size_t(std::min<uint64_t>(n, sink.size()));
        read(sink.data(), k);
        n -= k;
    }
}

void InflateFile::expectEnd() {
    uint8_t probe = 0;
    if (m->inflateSome(&probe, 1) != 0)
        throw InputError(m->what + ": compressed data inflates to more bytes than the header "
                                   "describes");
}

std::vector<uint8_t> gzipBytes(const uint8_t* data, size_t bytes, int level) {
    z_stream s{};
    if (deflateInit2(&s, std::clamp(level, 0, 9), Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) !=
        Z_OK)
        throw Error("gzip: cannot initialise zlib");
    std::vector<uint8_t> out(deflateBound(&s, uLong(bytes)) + 64);
    size_t inPos = 0, outPos = 0;
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
        if (outPos == out.size()) out.resize(out.size() * 2);
        s.next_in = const_cast<Bytef*>(data + inPos);
        s.avail_in = clampToUInt(bytes - inPos);
        s.next_out = out.data() + outPos;
        s.avail_out = clampToUInt(out.size() - outPos);
        const uInt inBefore = s.avail_in, outBefore = s.avail_out;
        rc = deflate(&s, inPos + inBefore == bytes ? Z_FINISH : Z_NO_FLUSH);
        inPos += inBefore - s.avail_in;
        outPos += outBefore - s.avail_out;
        if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
            deflateEnd(&s);
            throw Error("gzip: zlib deflate failed (" + std::string(zError(rc)) + ")");
        }
    }
    deflateEnd(&s);
    out.resize(outPos);
    return out;
}

}  // namespace cryoatlas::ingest
