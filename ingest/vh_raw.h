// The Visible Human's native full-colour slices: headerless .raw files of 2048 x 1216 pixels, 8
// bits per channel, planar (all red bytes, then all green, then all blue). An all-zero slice is a
// missing slice: it is kept (zeros) so that z stays true, and reported.
#pragma once

#include <filesystem>
#include <vector>

#include "atlas/core/progress.h"
#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

struct VhRawLayout {
    int64_t width = 2048;
    int64_t height = 1216;
};

struct VhRawResult {
    Volume<Rgb8> volume;
    std::vector<int64_t> missingSlices;  ///< z indices of all-zero slices
};

/// The files as slices of one volume, read slab by slab. Opening checks every file's size (so a
/// wrong layout or a short file fails before anything is read); missingSlices() lists the
/// all-zero slices among those read so far, in z order.
class VhRawReader final : public SlabReader {
public:
    VhRawReader(std::vector<std::filesystem::path> files, const VhRawLayout& layout);
    VoxelType type() const override { return VoxelType::Rgb8; }
    const Dims& dims() const override { return mDims; }
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) override;
    std::vector<int64_t> missingSlices() const;

private:
    std::vector<std::filesystem::path> mFiles;
    Dims mDims{0, 0, 0};
    std::vector<uint8_t> mMissing;  ///< per slice: 1 when read and all zero
};

/// Reads the files in the given order (one slice each, z = position in `files`). Every file must
/// be exactly width * height * 3 bytes, else InputError naming the file and both sizes.
VhRawResult readVhRawSlices(const std::vector<std::filesystem::path>& files,
                            const VhRawLayout& layout = {}, Progress& progress = Progress::none(),
                            bool threaded = true);

}  // namespace cryoatlas::ingest
