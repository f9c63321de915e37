// Analytic phantoms for the renderer's tests, built in memory. A shape is a signed distance in
// voxel index units (negative inside, exact near the surface), so a sphere in index space is an
// ellipsoid in the world when the voxels are anisotropic. From the shapes come:
//  - per shape, the mask of the voxels whose centre lies inside (the distance's 0 level);
//  - an RGB volume whose voxel colour is the shape's colour blended over the background by the
//    fraction of the voxel's cube that the shape covers (partial volume, as a scanner's
//    box-filtered sample sees it), so the trilinear colour crosses the half-way colour close to
//    the 0 level;
//  - a uint16 CT-like volume blended the same way.
// The entries then locate their surface by the colour ellipsoid (a sphere around the shape's
// colour reaching half way to the background), the CT threshold (half way between background and
// shape) or the mask: each of them is the shape's 0 level up to sampling, which makes the
// analytic ray intersection the reference.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "atlas/core/volume.h"
#include "render/camera.h"
#include "render/entry_grid.h"
#include "render/render_entry.h"
#include "render/scene.h"
#include "render/source_field.h"

namespace cryoatlas::test {

/// Signed distance in voxel index units, negative inside.
using Sdf = std::function<double(const glm::dvec3&)>;

inline Sdf sphereSdf(const glm::dvec3& centre, double radius) {
    return [=](const glm::dvec3& p) { return glm::length(p - centre) - radius; };
}

/// A torus around the index z axis through `centre`: ring radius R, tube radius r.
inline Sdf torusSdf(const glm::dvec3& centre, double R, double r) {
    return [=](const glm::dvec3& p) {
        const glm::dvec3 q = p - centre;
        const double ring = std::sqrt(q.x * q.x + q.y * q.y) - R;
        return std::sqrt(ring * ring + q.z * q.z) - r;
    };
}

/// An axis-aligned box of half extents `half` around `centre` (exact distance outside, and the
/// negative distance to the nearest face inside).
inline Sdf boxSdf(const glm::dvec3& centre, const glm::dvec3& half) {
    return [=](const glm::dvec3& p) {
        const glm::dvec3 q = glm::abs(p - centre) - half;
        return glm::length(glm::max(q, 0.0)) + std::min(std::max({q.x, q.y, q.z}), 0.0);
    };
}

constexpr int kCoverageSamples = 16;  ///< per axis across the surface's two flattest directions

/// The fraction of the unit cube around voxel centre p that lies inside `sdf`, for the surface's
/// tangent plane at p (the distance's first-order expansion; curvature over one voxel is
/// negligible for the test shapes): exact along the axis nearest the normal, sampled on
/// kCoverageSamples^2 lines across the other two, so the partial volume is free of the
/// staircase that point supersampling gives on nearly axis-aligned surfaces.
inline double coverage(const Sdf& sdf, const glm::dvec3& p) {
    const double d = sdf(p);
    if (d >= 0.87) return 0.0;  // beyond the cube's half diagonal (sqrt(3) / 2)
    if (d <= -0.87) return 1.0;
    constexpr double h = 1e-4;
    glm::dvec3 n(sdf(p + glm::dvec3(h, 0, 0)) - sdf(p - glm::dvec3(h, 0, 0)),
                 sdf(p + glm::dvec3(0, h, 0)) - sdf(p - glm::dvec3(0, h, 0)),
                 sdf(p + glm::dvec3(0, 0, h)) - sdf(p - glm::dvec3(0, 0, h)));
    if (!(glm::length(n) > 1e-9)) return d < 0.0 ? 1.0 : 0.0;
    n = glm::normalize(n);
    const int k = std::abs(n.x) >= std::max(std::abs(n.y), std::abs(n.z)) ? 0
                  : std::abs(n.y) >= std::abs(n.z)                         ? 1
                                                                           : 2;
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    double sum = 0.0;
    for (int a = 0; a < kCoverageSamples; ++a)
        for (int b = 0; b < kCoverageSamples; ++b) {
            const double u = (a + 0.5) / kCoverageSamples - 0.5, v = (b + 0.5) / kCoverageSamples - 0.5;
            // Inside where d + n_i u + n_j v + n_k w < 0, for w in [-0.5, 0.5].
            const double w = -(d + n[i] * u + n[j] * v) / n[k];
            sum += n[k] > 0.0 ? std::clamp(w + 0.5, 0.0, 1.0) : std::clamp(0.5 - w, 0.0, 1.0);
        }
    return sum / double(kCoverageSamples * kCoverageSamples);
}

struct PhantomShape {
    Sdf sdf;
    glm::dvec3 colour;  ///< 8-bit units
    double ct = 1000.0;
};

class Phantom {
public:
    Phantom(const Dims& dims, const Geometry& geometry = {},
            const glm::dvec3& background = {40.0, 45.0, 150.0}, double ctBackground = 100.0)
        : mDims(dims), mGeometry(geometry), mBackground(background), mCtBackground(ctBackground) {}

    /// Adds a shape (before the first rgb() / ct()); returns its index.
    size_t add(Sdf sdf, const glm::dvec3& colour, double ct = 1000.0) {
        mShapes.push_back({std::move(sdf), colour, ct});
        mRgb.reset();
        mCt.reset();
        return mShapes.size() - 1;
    }

    const Dims& dims() const { return mDims; }
    const Geometry& geometry() const { return mGeometry; }
    const glm::dvec3& background() const { return mBackground; }
    const PhantomShape& shape(size_t i) const { return mShapes[i]; }

    /// The voxels whose centre lies inside shape i.
    Mask mask(size_t i) const {
        Mask m(mDims, mGeometry);
        forEachVoxel([&](int64_t x, int64_t y, int64_t z, const glm::dvec3& p) {
            if (mShapes[i].sdf(p) <= 0.0) m.set(x, y, z, true);
        });
        return m;
    }

    std::shared_ptr<render::SourceField> rgb() {
        if (!mRgb) {
            Volume<Rgb8> v(mDims, Rgb8{}, mGeometry);
            forEachVoxel([&](int64_t x, int64_t y, int64_t z, const glm::dvec3& p) {
                glm::dvec3 c = mBackground;
                for (const PhantomShape& s : mShapes) c += coverage(s.sdf, p) * (s.colour - c);
                const auto q = [](double u) { return uint8_t(std::lround(std::clamp(u, 0.0, 255.0))); };
                v(x, y, z) = Rgb8{q(c.r), q(c.g), q(c.b)};
            });
            mRgb = render::SourceField::fromVolume("rgb", AnyVolume(std::move(v)));
        }
        return mRgb;
    }

    std::shared_ptr<render::SourceField> ct() {
        if (!mCt) {
            Volume<uint16_t> v(mDims, 0, mGeometry);
            forEachVoxel([&](int64_t x, int64_t y, int64_t z, const glm::dvec3& p) {
                double c = mCtBackground;
                for (const PhantomShape& s : mShapes) c += coverage(s.sdf, p) * (s.ct - c);
                v(x, y, z) = uint16_t(std::lround(std::clamp(c, 0.0, 65535.0)));
            });
            mCt = render::SourceField::fromVolume("ct", AnyVolume(std::move(v)));
        }
        return mCt;
    }

    static std::shared_ptr<const render::EntryGrid> grid(const Mask& m) {
        return std::make_shared<render::EntryGrid>(*gridFromMask(m, false), m.dims(), m.geometry(),
                                                   false);
    }

    /// The colour quadric of shape i: a sphere around its colour reaching half way to the
    /// background (the colour of a voxel half covered).
    render::Quadric quadric(size_t i) const {
        render::Quadric q;
        q.centre = mShapes[i].colour;
        const double r = 0.5 * glm::length(mShapes[i].colour - mBackground);
        q.scale2 = r * r;
        return q;
    }

    /// Surface from the colour ellipsoid, normal from the colour gradients (unless `style` says
    /// otherwise), textured.
    render::RenderEntry colourEntry(size_t i, int id, render::EntryStyle style = {}) {
        if (style.surface == render::SurfaceSource::Auto) style.surface = render::SurfaceSource::Ellipsoids;
        if (style.normal == render::NormalSource::Auto) style.normal = render::NormalSource::Colour;
        render::RenderEntry e = base(i, id, style);
        e.ellipsoids = {quadric(i)};
        e.surfaceField = rgb();
        e.textureField = rgb();
        render::resolveSources(e);
        return e;
    }

    /// Surface from the CT threshold half way between background and shape, scalar normal,
    /// textured from the RGB.
    render::RenderEntry thresholdEntry(size_t i, int id, const render::EntryStyle& style = {}) {
        render::RenderEntry e = base(i, id, style);
        e.thresholdLo = 0.5 * (mCtBackground + mShapes[i].ct);
        e.thresholdHi = 65535.0;
        e.surfaceField = ct();
        e.textureField = rgb();
        render::resolveSources(e);
        return e;
    }

    /// Surface and normal from the mask alone, textured from the RGB.
    render::RenderEntry maskEntry(size_t i, int id, render::EntryStyle style = {}) {
        style.surface = render::SurfaceSource::Mask;
        style.normal = render::NormalSource::Mask;
        render::RenderEntry e = base(i, id, style);
        e.textureField = rgb();
        render::resolveSources(e);
        return e;
    }

private:
    template <typename F>
    void forEachVoxel(F&& f) const {
        for (int64_t z = 0; z < mDims[2]; ++z)
            for (int64_t y = 0; y < mDims[1]; ++y)
                for (int64_t x = 0; x < mDims[0]; ++x)
                    f(x, y, z, glm::dvec3(double(x), double(y), double(z)));
    }

    render::RenderEntry base(size_t i, int id, const render::EntryStyle& style) const {
        render::RenderEntry e;
        e.id = id;
        e.name = "shape" + std::to_string(i);
        e.version = 1;
        e.mask = grid(mask(i));
        e.style = style;
        return e;
    }

    Dims mDims;
    Geometry mGeometry;
    glm::dvec3 mBackground;
    double mCtBackground;
    std::vector<PhantomShape> mShapes;
    std::shared_ptr<render::SourceField> mRgb, mCt;
};

/// A world ray in the index space of `geometry`: o + t d, t in world mm, d not normalised.
struct IndexRay {
    glm::dvec3 o, d;
};

inline IndexRay toIndex(const Geometry& g, const render::Ray& ray) {
    const glm::dmat4 m = g.voxelFromWorld();
    return {glm::dvec3(m * glm::dvec4(ray.origin, 1.0)), glm::dmat3(m) * ray.dir};
}

/// The first t >= 0 (mm) where the ray enters the index-space sphere, or nullopt.
inline std::optional<double> sphereHit(const Geometry& g, const glm::dvec3& centre, double radius,
                                       const render::Ray& ray) {
    const IndexRay r = toIndex(g, ray);
    const glm::dvec3 u = r.o - centre;
    const double a = glm::dot(r.d, r.d), b = glm::dot(u, r.d), c = glm::dot(u, u) - radius * radius;
    const double disc = b * b - a * c;
    if (disc < 0.0) return std::nullopt;
    const double s = std::sqrt(disc);
    const double t0 = (-b - s) / a, t1 = (-b + s) / a;
    if (t1 < 0.0) return std::nullopt;
    return std::max(t0, 0.0);
}

/// The world unit normal of the index-space sphere at world point x.
inline glm::dvec3 sphereNormal(const Geometry& g, const glm::dvec3& centre, const glm::dvec3& x) {
    const glm::dmat4 m = g.voxelFromWorld();
    const glm::dvec3 q = glm::dvec3(m * glm::dvec4(x, 1.0));
    return glm::normalize(glm::transpose(glm::dmat3(m)) * (q - centre));
}

/// The index-space distance of the ray's line from `centre` (voxels).
inline double closestApproach(const Geometry& g, const glm::dvec3& centre, const render::Ray& ray) {
    const IndexRay r = toIndex(g, ray);
    const glm::dvec3 u = centre - r.o;
    const double t = std::max(0.0, glm::dot(u, r.d) / glm::dot(r.d, r.d));
    return glm::length(r.o + t * r.d - centre);
}

/// Index units (voxels) per mm along the world direction `dir`.
inline double voxelsPerMm(const Geometry& g, const glm::dvec3& dir) {
    return glm::length(glm::dmat3(g.voxelFromWorld()) * dir);
}

/// A w x h frame seen by a perspective camera from `eye` towards `at`, up z (y when looking
/// along z).
inline render::Scene perspectiveView(const glm::dvec3& eye, const glm::dvec3& at, int w, int h,
                                     double fovDeg = 40.0) {
    render::Scene s;
    s.camera.projection = render::Projection::Perspective;
    s.camera.view = render::View::None;
    s.camera.eye = eye;
    s.camera.lookAt = at;
    s.camera.up = std::abs(glm::normalize(at - eye).z) > 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    s.camera.fovYDeg = fovDeg;
    s.image.width = w;
    s.image.height = h;
    return s;
}

/// A w x h frame of a named orthographic view (framed on the entries).
inline render::Scene orthographicView(render::View view, int w, int h) {
    render::Scene s;
    s.camera.projection = render::Projection::Orthographic;
    s.camera.view = view;
    s.image.width = w;
    s.image.height = h;
    return s;
}

}  // namespace cryoatlas::test
