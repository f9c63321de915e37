// Visible Human native slices: each file is one planar RGB slice (all red bytes, then green, then
// blue), which is interleaved into the Rgb8 volume. Every file's size is checked before any
// voxels are read, so a wrong layout or a short file fails at once, naming the file. Slices are
// read in parallel (one file per task, each into its own z slice, so the result does not depend
// on threading); an all-zero slice is kept as zeros and reported as missing.
#include "ingest/vh_raw.h"

#include <fstream>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

VhRawReader::VhRawReader(std::vector<fs::path> files, const VhRawLayout& layout)
    : mFiles(std::move(files)) {
    if (mFiles.empty()) throw InputError("Visible Human raw slices: no files given");
    if (layout.width < 1 || layout.height < 1 || layout.width > (int64_t(1) << 20) ||
        layout.height > (int64_t(1) << 20))
        throw UsageError("Visible Human raw layout: width and height must be in [1, 2^20], got " +
                         std::to_string(layout.width) + " x " + std::to_string(layout.height));
    const uint64_t sliceBytes = uint64_t(layout.width * layout.height) * 3;
    for (const auto& f : mFiles) {
        const uint64_t size = fileSize(f);
        if (size != sliceBytes)
            throw InputError(f.string() + ": a Visible Human raw slice of " +
                             std::to_string(layout.width) + " x " + std::to_string(layout.height) +
                             " planar RGB pixels must be " + std::to_string(sliceBytes) +
                             " bytes, but the file has " + std::to_string(size));
    }
    mDims = {layout.width, layout.height, int64_t(mFiles.size())};
    mMissing.assign(mFiles.size(), 0);
}

void VhRawReader::read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) {
    requireSlabFits(*this, z0, slab, "the Visible Human slices");
    auto* vol = &std::get<Volume<Rgb8>>(slab);
    const int64_t pixels = mDims[0] * mDims[1];
    parallelFor(
        0, vol->dim(2), 1,
        [&](int64_t z) {
            // One planar buffer per thread, reused: a fresh 7.5 MB vector per slice was zeroed
            // and faulted in every time.
            thread_local std::vector<uint8_t> planar;
            readFileInto(mFiles[size_t(z0 + z)], 0, uint64_t(pixels) * 3, planar);
            const uint8_t* r = planar.data();
            const uint8_t* g = r + pixels;
            const uint8_t* b = g + pixels;
            Rgb8* out = vol->slice(z);
            bool any = false;
            for (int64_t i = 0; i < pixels; ++i) {
                out[i] = Rgb8{r[i], g[i], b[i]};
                any = any || r[i] || g[i] || b[i];
            }
            mMissing[size_t(z0 + z)] = any ? 0 : 1;
            progress.advance();
        },
        threaded);
}

std::vector<int64_t> VhRawReader::missingSlices() const {
    std::vector<int64_t> out;
    for (size_t z = 0; z < mMissing.size(); ++z)
        if (mMissing[z]) out.push_back(int64_t(z));
    return out;
}

VhRawResult readVhRawSlices(const std::vector<fs::path>& files, const VhRawLayout& layout,
                            Progress& progress, bool threaded) {
    VhRawReader reader(files, layout);
    VhRawResult result;
    result.volume = std::get<Volume<Rgb8>>(readWhole(reader, "Visible Human slices", progress, threaded));
    result.missingSlices = reader.missingSlices();
    return result;
}

}  // namespace cryoatlas::ingest
