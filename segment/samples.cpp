#include "segment/samples.h"

#include <bit>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

std::vector<Rgb8> collectSamples(const Volume<Rgb8>& volume, const std::vector<Outline>& outlines,
                                 const std::string& what) {
    std::vector<Rgb8> out;
    for (size_t i = 0; i < outlines.size(); ++i) {
        const Outline& o = outlines[i];
        const std::string name = outlines.size() == 1 ? what : what + " " + std::to_string(i);
        const Mask inside = rasterizePolygon(o.polygon, o.plane, volume.dims(), name);
        for (int64_t v = 0; v < inside.dim(1); ++v) {
            const uint64_t* row = inside.row(v, 0);
            for (int64_t w = 0; w < inside.wordsPerRow(); ++w)
                for (uint64_t bits = row[w]; bits; bits &= bits - 1) {
                    const int64_t u = 64 * w + std::countr_zero(bits);
                    const auto p = voxelOnPlane(o.plane, u, v);
                    out.push_back(volume(p[0], p[1], p[2]));
                }
        }
    }
    return out;
}

}  // namespace cryoatlas::segment
