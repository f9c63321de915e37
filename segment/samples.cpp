#include "segment/samples.h"

#include "atlas/core/error.h"

namespace cryoatlas::segment {

std::vector<Rgb8> collectSamples(const Volume<Rgb8>& volume, const std::vector<Outline>& outlines) {
    std::vector<Rgb8> out;
    for (size_t i = 0; i < outlines.size(); ++i) {
        const Outline& o = outlines[i];
        if (o.z < 0 || o.z >= volume.dim(2))
            throw InputError("outline " + std::to_string(i) + ": z = " + std::to_string(o.z) +
                             " is outside the source's slices [0, " +
                             std::to_string(volume.dim(2) - 1) + "]");
        for (const Span& s : polygonSpans(o.polygon, volume.dim(0), volume.dim(1))) {
            const Rgb8* row = &volume(0, s.y, o.z);
            out.insert(out.end(), row + s.x0, row + s.x1);
        }
    }
    return out;
}

}  // namespace cryoatlas::segment
