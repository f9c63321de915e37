// Content hashes: SHA-256 through OpenSSL's EVP interface. Hex strings of hashes name blobs on
// disk and pin sources in recipes, so the same bytes always give the same name on every machine.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "atlas/core/volume.h"

namespace cryoatlas {

/// Incremental SHA-256. Not thread-safe; use one per thread.
class Sha256 {
public:
    Sha256();
    ~Sha256();
    Sha256(const Sha256&) = delete;
    Sha256& operator=(const Sha256&) = delete;

    void update(const void* data, size_t bytes);
    void update(std::string_view text) { update(text.data(), text.size()); }
    /// Finishes and returns 64 lower-case hex digits; the object may not be updated afterwards.
    std::string hex();

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// SHA-256 of a byte string, as hex.
std::string sha256Hex(std::string_view bytes);
/// SHA-256 of a file's bytes, as hex. Throws IoError naming the file when it cannot be read.
std::string hashFile(const std::filesystem::path& path);
/// Content hash of a volume: its voxel type, dims and voxel bytes (not its geometry, so the same
/// voxels at another spacing hash the same; geometry is recorded beside the hash).
std::string hashVolume(const AnyVolume& volume);
/// What hashVolume hashes before the voxel bytes, for hashing a volume slab by slab.
std::string volumeHashHeader(VoxelType type, const Dims& dims);

}  // namespace cryoatlas
