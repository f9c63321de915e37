#include "atlas/core/hash.h"

#include <openssl/evp.h>

#include <cstdio>
#include <vector>

#include "atlas/core/error.h"

namespace cryoatlas {

struct Sha256::Impl {
    EVP_MD_CTX* ctx = nullptr;
    bool done = false;
};

Sha256::Sha256() : mImpl(std::make_unique<Impl>()) {
    mImpl->ctx = EVP_MD_CTX_new();
    if (!mImpl->ctx || EVP_DigestInit_ex(mImpl->ctx, EVP_sha256(), nullptr) != 1)
        throw Error("SHA-256: OpenSSL could not initialise a digest");
}

Sha256::~Sha256() { EVP_MD_CTX_free(mImpl->ctx); }

void Sha256::update(const void* data, size_t bytes) {
    if (mImpl->done) throw Error("SHA-256: update after hex()");
    if (bytes && EVP_DigestUpdate(mImpl->ctx, data, bytes) != 1)
        throw Error("SHA-256: OpenSSL digest update failed");
}

std::string Sha256::hex() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (EVP_DigestFinal_ex(mImpl->ctx, md, &len) != 1) throw Error("SHA-256: finalise failed");
    mImpl->done = true;
    static const char* digits = "0123456789abcdef";
    std::string out(len * 2, '0');
    for (unsigned i = 0; i < len; ++i) {
        out[2 * i] = digits[md[i] >> 4];
        out[2 * i + 1] = digits[md[i] & 15];
    }
    return out;
}

std::string sha256Hex(std::string_view bytes) {
    Sha256 h;
    h.update(bytes);
    return h.hex();
}

std::string hashFile(const std::filesystem::path& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw IoError("cannot read " + path.string());
    Sha256 h;
    std::vector<char> buf(1 << 20);
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) h.update(buf.data(), n);
    const bool bad = std::ferror(f);
    std::fclose(f);
    if (bad) throw IoError("error while reading " + path.string());
    return h.hex();
}

std::string volumeHashHeader(VoxelType type, const Dims& dims) {
    return "cryoatlas-volume-v1 " + std::string(voxelTypeName(type)) + " " + formatDims(dims) +
           "\n";
}

std::string hashVolume(const AnyVolume& volume) {
    Sha256 h;
    h.update(volumeHashHeader(voxelTypeOf(volume), dimsOf(volume)));
    h.update(bytesOf(volume), byteCount(volume));
    return h.hex();
}

}  // namespace cryoatlas
