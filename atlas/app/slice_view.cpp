#include "atlas/app/slice_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::app {

namespace {

/// The voxel offset of (u, v) on the plane, and the strides of u and v, in voxels.
struct PlaneWalk {
    int64_t origin = 0, du = 0, dv = 0;
    int64_t nu = 0, nv = 0;
};

PlaneWalk walkOf(const Dims& d, const segment::SlicePlane& p) {
    const int64_t stride[3] = {1, d[0], d[0] * d[1]};
    const auto a = segment::planeAxes(p.axis);
    return {p.index * stride[p.axis], stride[a[0]], stride[a[1]], d[size_t(a[0])], d[size_t(a[1])]};
}

template <typename T>
void scalarSlice(const T* v, const PlaneWalk& w, const SliceRequest& r, Image8& img,
                 VoxelType type) {
    // The window: given, the default of 8-bit data (as stored), or the slice's own range.
    double lo = 0, hi = 255;
    if (r.window) {
        lo = r.window->x;
        hi = r.window->y;
    } else if (type != VoxelType::UInt8) {
        lo = std::numeric_limits<double>::infinity();
        hi = -lo;
        for (int64_t b = 0; b < w.nv; ++b)
            for (int64_t a = 0; a < w.nu; ++a) {
                const double x = double(v[w.origin + a * w.du + b * w.dv]);
                if (std::isfinite(x)) {
                    lo = std::min(lo, x);
                    hi = std::max(hi, x);
                }
            }
        if (!(hi > lo)) hi = lo + 1;
    }
    const double scale = 255.0 / (hi - lo);
    const double inv = 1.0 / r.zoom;
    parallelFor(0, img.height, 16, [&](int64_t row) {
        uint8_t* out = img.pixels.data() + size_t(row) * size_t(img.width) * 3;
        for (int64_t col = 0; col < img.width; ++col) {
            double sum = 0;
            int n = 0;
            if (r.zoom >= 1) {
                const int64_t a = std::min(w.nu - 1, int64_t(double(col) * inv));
                const int64_t b = std::min(w.nv - 1, int64_t(double(row) * inv));
                sum = double(v[w.origin + a * w.du + b * w.dv]);
                n = 1;
            } else {
                const int64_t a0 = int64_t(double(col) * inv), a1 = std::min(w.nu, int64_t(double(col + 1) * inv));
                const int64_t b0 = int64_t(double(row) * inv), b1 = std::min(w.nv, int64_t(double(row + 1) * inv));
                for (int64_t b = b0; b < std::max(b1, b0 + 1); ++b)
                    for (int64_t a = a0; a < std::max(a1, a0 + 1); ++a, ++n)
                        sum += double(v[w.origin + a * w.du + b * w.dv]);
            }
            const double g = std::isfinite(sum) ? std::clamp((sum / n - lo) * scale, 0.0, 255.0) : 0.0;
            out[3 * col] = out[3 * col + 1] = out[3 * col + 2] = uint8_t(std::lround(g));
        }
    });
}

void colourSlice(const Rgb8* v, const PlaneWalk& w, const SliceRequest& r, Image8& img) {
    const double inv = 1.0 / r.zoom;
    parallelFor(0, img.height, 16, [&](int64_t row) {
        uint8_t* out = img.pixels.data() + size_t(row) * size_t(img.width) * 3;
        if (r.zoom == 1.0 && w.du == 1) {  // a row of the volume: one copy
            std::memcpy(out, v + w.origin + row * w.dv, size_t(img.width) * 3);
            return;
        }
        for (int64_t col = 0; col < img.width; ++col) {
            if (r.zoom >= 1) {
                const int64_t a = std::min(w.nu - 1, int64_t(double(col) * inv));
                const int64_t b = std::min(w.nv - 1, int64_t(double(row) * inv));
                const Rgb8 c = v[w.origin + a * w.du + b * w.dv];
                out[3 * col] = c.r;
                out[3 * col + 1] = c.g;
                out[3 * col + 2] = c.b;
                continue;
            }
            const int64_t a0 = int64_t(double(col) * inv), a1 = std::min(w.nu, int64_t(double(col + 1) * inv));
            const int64_t b0 = int64_t(double(row) * inv), b1 = std::min(w.nv, int64_t(double(row + 1) * inv));
            int sr = 0, sg = 0, sb = 0, n = 0;
            for (int64_t b = b0; b < std::max(b1, b0 + 1); ++b)
                for (int64_t a = a0; a < std::max(a1, a0 + 1); ++a, ++n) {
                    const Rgb8 c = v[w.origin + a * w.du + b * w.dv];
                    sr += c.r;
                    sg += c.g;
                    sb += c.b;
                }
            out[3 * col] = uint8_t((sr + n / 2) / n);
            out[3 * col + 1] = uint8_t((sg + n / 2) / n);
            out[3 * col + 2] = uint8_t((sb + n / 2) / n);
        }
    });
}

}  // namespace

Image8 sliceImage(SourceViews& views, const SliceRequest& r) {
    const auto field = views.field(r.source);
    const Dims& d = field->dims();
    if (r.plane.axis < 0 || r.plane.axis > 2 || r.plane.index < 0 || r.plane.index >= d[size_t(r.plane.axis)])
        throw UsageError("slice " + std::to_string(r.plane.index) + " along " +
                             segment::axisName(r.plane.axis) + " is outside source '" + r.source +
                             "' (" + formatDims(d) + ")",
                         "slice");
    if (!(r.zoom > 0 && r.zoom <= 16))
        throw UsageError("zoom " + std::to_string(r.zoom) + ": valid: (0, 16] pixels per voxel", "zoom");
    if (r.window && !(std::isfinite(r.window->x) && std::isfinite(r.window->y) && r.window->x < r.window->y))
        throw UsageError("window: lo must be below hi, both finite", "window");
    const PlaneWalk w = walkOf(d, r.plane);
    Image8 img;
    img.width = std::max<int>(1, int(std::lround(double(w.nu) * r.zoom)));
    img.height = std::max<int>(1, int(std::lround(double(w.nv) * r.zoom)));
    img.pixels.resize(size_t(img.width) * size_t(img.height) * 3);
    const void* v = field->voxels();
    switch (field->type()) {
        case VoxelType::Rgb8: colourSlice(static_cast<const Rgb8*>(v), w, r, img); break;
        case VoxelType::UInt8: scalarSlice(static_cast<const uint8_t*>(v), w, r, img, field->type()); break;
        case VoxelType::UInt16: scalarSlice(static_cast<const uint16_t*>(v), w, r, img, field->type()); break;
        case VoxelType::Float32: scalarSlice(static_cast<const float*>(v), w, r, img, field->type()); break;
    }
    return img;
}

nlohmann::json voxelValue(SourceViews& views, const std::string& source,
                          const std::array<int64_t, 3>& p) {
    const auto field = views.field(source);
    const Dims& d = field->dims();
    for (int a = 0; a < 3; ++a)
        if (p[size_t(a)] < 0 || p[size_t(a)] >= d[size_t(a)])
            throw UsageError("voxel (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                                 std::to_string(p[2]) + ") is outside source '" + source + "' (" +
                                 formatDims(d) + ")",
                             "voxel");
    const int64_t i = p[0] + d[0] * (p[1] + d[1] * p[2]);
    switch (field->type()) {
        case VoxelType::Rgb8: {
            const Rgb8 c = static_cast<const Rgb8*>(field->voxels())[i];
            return {c.r, c.g, c.b};
        }
        case VoxelType::UInt8: return static_cast<const uint8_t*>(field->voxels())[i];
        case VoxelType::UInt16: return static_cast<const uint16_t*>(field->voxels())[i];
        case VoxelType::Float32: return static_cast<const float*>(field->voxels())[i];
    }
    return nullptr;
}

}  // namespace cryoatlas::app
