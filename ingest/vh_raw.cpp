// Visible Human native slices: each file is one planar RGB slice (all red bytes, then green, then
// blue), which is interleaved into the Rgb8 volume. Every file's size is checked before the
// volume is allocated, so a wrong layout or a short file fails at once, naming the file. Slices
// are read in parallel (one file per task, each into its own z slab, so the result does not
// depend on threading); an all-zero slice is kept as zeros and reported as missing.
#include "ingest/vh_raw.h"

#include <fstream>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

VhRawResult readVhRawSlices(const std::vector<fs::path>& files, const VhRawLayout& layout,
                            Progress& progress, bool threaded) {
    if (files.empty()) throw InputError("Visible Human raw slices: no files given");
    if (layout.width < 1 || layout.height < 1 || layout.width > (int64_t(1) << 20) ||
        layout.height > (int64_t(1) << 20))
        throw UsageError("Visible Human raw layout: width and height must be in [1, 2^20], got " +
                         std::to_string(layout.width) + " x " + std::to_string(layout.height));
    const int64_t pixels = layout.width * layout.height;
    const uint64_t sliceBytes = uint64_t(pixels) * 3;
    for (const auto& f : files) {
        const uint64_t size = fileSize(f);
        if (size != sliceBytes)
            throw InputError(f.string() + ": a Visible Human raw slice of " +
                             std::to_string(layout.width) + " x " + std::to_string(layout.height) +
                             " planar RGB pixels must be " + std::to_string(sliceBytes) +
                             " bytes, but the file has " + std::to_string(size));
    }

    VhRawResult result;
    result.volume = Volume<Rgb8>({layout.width, layout.height, int64_t(files.size())});
    std::vector<uint8_t> missing(files.size(), 0);
    progress.begin("reading Visible Human slices", int64_t(files.size()), "slices");
    parallelFor(
        0, int64_t(files.size()), 1,
        [&](int64_t z) {
            const auto planar = readFileBytes(files[size_t(z)], 0, sliceBytes);
            const uint8_t* r = planar.data();
            const uint8_t* g = r + pixels;
            const uint8_t* b = g + pixels;
            Rgb8* out = result.volume.slice(z);
            bool any = false;
            for (int64_t i = 0; i < pixels; ++i) {
                out[i] = Rgb8{r[i], g[i], b[i]};
                any = any || r[i] || g[i] || b[i];
            }
            missing[size_t(z)] = any ? 0 : 1;
            progress.advance();
        },
        threaded);
    progress.end();
    for (size_t z = 0; z < missing.size(); ++z)
        if (missing[z]) result.missingSlices.push_back(int64_t(z));
    return result;
}

}  // namespace cryoatlas::ingest
