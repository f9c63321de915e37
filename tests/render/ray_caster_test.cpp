// The ray caster against analytic phantoms (tests/support/render_phantom.h): a sphere's
// silhouette area, the depth and normal of its colour, threshold and mask surfaces, refined and
// blocky; a cut plane's disk of raw colours; excluded, occluding and semi-transparent entries;
// and the numerical stability cases of DESIGN.md section 5 and issue 5: rays parallel to the
// axes and through voxel edges and corners, grazing rays, a camera on a voxel face, inside an
// object and outside looking away, a cut on a voxel face, one-voxel objects, colour lines tangent
// to the ellipsoid, 0.01 x 0.01 x 10 mm voxels and an origin at 1e6 mm. Every image is checked
// for NaN and for holes (a pixel whose ray passes well inside the sphere but hits nothing).
// Figures (areas, depth and normal errors) are printed as "[ figures ]" lines.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "render/image_output.h"
#include "render/shading.h"
#include "render/ray_caster.h"
#include "support/render_phantom.h"

namespace cryoatlas::render {
namespace {

using test::Phantom;
using test::closestApproach;
using test::sphereHit;
using test::sphereNormal;
using test::voxelsPerMm;

// Tolerances (voxels along the ray unless said otherwise).
constexpr double kAreaTol = 0.03;            // relative, silhouette and cut-disk pixel counts
constexpr double kRefinedDepthTol = 0.25;    // colour / threshold surfaces, rays along the normal
constexpr double kMaskDepthTol = 0.6;        // the mask's 0.5 crossing (half a voxel + slack), and
                                             // any refined hit, since the mask is the fallback
constexpr double kBlockyDepthTol = 1.0;      // voxel faces
constexpr double kMeanDepthTol = 0.25;       // mean over the silhouette, refined (issue 5's goal)
constexpr double kMeanNormalTolDeg = 5.0;    // mean over the silhouette, refined (issue 5's goal)
constexpr double kHoleMargin = 1.0;          // rays passing this far inside the surface must hit
constexpr double kColourTol = 1e-6;          // linear colour, exact paths
constexpr double kFloatTol = 2e-6;           // linear colour through the float image
constexpr double kLayer = 0.5;               // voxels: how far the mask's layers may move a cut
constexpr double kDegenerateSurfaceTol = 1.5;  // a classifier true only on inner voxels: the mask
                                               // crossing, or the colour one a voxel inside it

const glm::dvec3 kColourA{200.0, 70.0, 60.0};
const glm::dvec3 kCentre{23.4, 24.2, 23.7};  // voxels, off the grid
constexpr double kRadius = 14.0;              // voxels
const Dims kDims{48, 48, 48};

enum class Kind { Colour, Threshold, Mask };
const char* kindName(Kind k) {
    return k == Kind::Colour ? "colour" : k == Kind::Threshold ? "threshold" : "mask";
}

RenderEntry entryOf(Phantom& p, size_t shape, int id, Kind kind, const EntryStyle& style = {}) {
    switch (kind) {
        case Kind::Colour: return p.colourEntry(shape, id, style);
        case Kind::Threshold: return p.thresholdEntry(shape, id, style);
        case Kind::Mask: return p.maskEntry(shape, id, style);
    }
    return {};
}

glm::dvec3 worldOf(const Geometry& g, const glm::dvec3& index) {
    return glm::dvec3(g.worldFromVoxel() * glm::dvec4(index, 1.0));
}

Scene orthoScene(const glm::dvec3& target, const glm::dvec3& forward, const glm::dvec3& up,
                 double heightMm, int width, int height = 0, double back = 60.0) {
    Scene s;
    s.camera.projection = Projection::Orthographic;
    s.camera.view = View::None;
    s.camera.eye = target - back * forward;
    s.camera.lookAt = target;
    s.camera.up = up;
    s.camera.heightMm = heightMm;
    s.image.width = width;
    s.image.height = height > 0 ? height : width;
    return s;
}

Scene perspectiveScene(const glm::dvec3& eye, const glm::dvec3& lookAt, const glm::dvec3& up,
                       double fovDeg, int size) {
    Scene s;
    s.camera.projection = Projection::Perspective;
    s.camera.view = View::None;
    s.camera.eye = eye;
    s.camera.lookAt = lookAt;
    s.camera.up = up;
    s.camera.fovYDeg = fovDeg;
    s.image.width = s.image.height = size;
    return s;
}

double angleDeg(const glm::dvec3& a, const glm::dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / std::numbers::pi;
}

/// Pixels of `img` with a NaN or Inf in rgb, depth or normal.
int nonFinitePixels(const RenderImage& img) {
    int bad = 0;
    for (size_t p = 0; p < img.depth.size(); ++p) {
        bool ok = std::isfinite(img.depth[p]);
        for (int c = 0; c < 3; ++c)
            ok = ok && std::isfinite(img.rgb[3 * p + c]) && std::isfinite(img.normal[3 * p + c]);
        bad += !ok;
    }
    return bad;
}

int countId(const RenderImage& img, uint32_t id) {
    return int(std::count(img.id.begin(), img.id.end(), id));
}

int countCutFaces(const RenderImage& img) {
    return int(std::count(img.cutFace.begin(), img.cutFace.end(), uint8_t(1)));
}

/// The world area of one pixel of an orthographic scene, mm^2.
double pixelArea(const Scene& s) {
    const double px = s.camera.heightMm / s.image.height;
    return px * px;
}

/// How a rendered index-space sphere compares with the analytic one, per pixel (1 ray per pixel,
/// through the pixel centre, which is the ray the renderer traces).
struct SphereFigures {
    int pixels = 0;        ///< pixels with the sphere's id
    int holes = 0;         ///< rays passing kHoleMargin inside the sphere that show another id
    int nonFinite = 0;
    int compared = 0;      ///< sphere pixels whose ray hits the analytic sphere
    double meanDepthErr = 0.0, maxDepthErr = 0.0;  ///< voxels along the ray
    double meanNormalErrDeg = 0.0, maxNormalErrDeg = 0.0;
    double maxSurfaceErr = 0.0;  ///< voxels from the hit point to the sphere (index space)
    std::string firstHole;
};

/// Voxels from world point x to the index-space sphere's surface.
double surfaceDistance(const Geometry& g, const glm::dvec3& centre, double radius, const glm::dvec3& x) {
    const glm::dvec3 q = glm::dvec3(g.voxelFromWorld() * glm::dvec4(x, 1.0));
    return std::abs(glm::length(q - centre) - radius);
}

SphereFigures compareSphere(const RenderResult& r, const Geometry& g, const glm::dvec3& centre,
                            double radius, uint32_t id) {
    SphereFigures f;
    const RenderImage& img = r.image;
    f.nonFinite = nonFinitePixels(img);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const size_t p = size_t(y) * img.width + x;
            const Ray ray = r.camera.ray(x + 0.5, y + 0.5);
            if (img.id[p] != id) {
                if (closestApproach(g, centre, ray) < radius - kHoleMargin) {
                    if (f.holes++ == 0)
                        f.firstHole = "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                      ") shows id " + std::to_string(img.id[p]);
                }
                continue;
            }
            ++f.pixels;
            const auto t = sphereHit(g, centre, radius, ray);
            if (!t || img.cutFace[p]) continue;
            ++f.compared;
            const double err = std::abs(double(img.depth[p]) - *t) * voxelsPerMm(g, ray.dir);
            f.meanDepthErr += err;
            f.maxDepthErr = std::max(f.maxDepthErr, err);
            const glm::dvec3 hitPoint = ray.origin + double(img.depth[p]) * ray.dir;
            f.maxSurfaceErr = std::max(f.maxSurfaceErr, surfaceDistance(g, centre, radius, hitPoint));
            glm::dvec3 n = sphereNormal(g, centre, hitPoint);
            if (glm::dot(n, ray.dir) > 0.0) n = -n;
            const glm::dvec3 got(img.normal[3 * p], img.normal[3 * p + 1], img.normal[3 * p + 2]);
            const double a = angleDeg(got, n);
            f.meanNormalErrDeg += a;
            f.maxNormalErrDeg = std::max(f.maxNormalErrDeg, a);
        }
    if (f.compared > 0) {
        f.meanDepthErr /= f.compared;
        f.meanNormalErrDeg /= f.compared;
    }
    return f;
}

void printFigures(const std::string& what, const SphereFigures& f, double expectedPixels) {
    std::printf("[ figures  ] %s: %d px (analytic %.1f, %+.2f%%), depth err mean %.3f max %.3f "
                "voxel (off the surface at most %.3f), normal err mean %.2f max %.2f deg\n",
                what.c_str(), f.pixels, expectedPixels,
                100.0 * (f.pixels - expectedPixels) / expectedPixels, f.meanDepthErr, f.maxDepthErr,
                f.maxSurfaceErr, f.meanNormalErrDeg, f.maxNormalErrDeg);
}

/// The raw (cut-face) colour the renderer must show at world point x: the trilinear RGB there,
/// sRGB-decoded.
glm::dvec3 rawColourAt(const SourceField& rgb, const glm::dvec3& x) {
    const glm::dvec3 q = glm::dvec3(rgb.voxelFromWorld() * glm::dvec4(x, 1.0));
    const glm::dvec3 c = rgb.colour(q) / 255.0;
    return {srgbToLinear(c.r), srgbToLinear(c.g), srgbToLinear(c.b)};
}

glm::dvec3 linearOf(const glm::dvec3& colour8) {
    return {srgbToLinear(colour8.r / 255.0), srgbToLinear(colour8.g / 255.0),
            srgbToLinear(colour8.b / 255.0)};
}

/// The standard phantom: one sphere of colour A in a 48^3 volume, in the given geometry.
struct SpherePhantom {
    Phantom phantom;
    size_t shape;
    explicit SpherePhantom(const Geometry& g = {}, const glm::dvec3& centre = kCentre,
                           double radius = kRadius, const Dims& dims = kDims)
        : phantom(dims, g), shape(phantom.add(test::sphereSdf(centre, radius), kColourA)) {}
};

SpherePhantom& standardPhantom() {
    static SpherePhantom p;
    return p;
}

// ---------------------------------------------------------------------------------------------
// Analytic expectations

TEST(RayCaster, SphereSilhouetteAreaDepthAndNormals) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            Scene s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 96);
            s.quality.blocky = blocky;
            const RenderResult r = renderScene(s, entries);
            const SphereFigures f = compareSphere(r, g, kCentre, kRadius, 1);
            const double expected = std::numbers::pi * kRadius * kRadius / pixelArea(s);
            printFigures(std::string("sphere r=14 ") + kindName(kind) + (blocky ? " blocky" : " refined"),
                         f, expected);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            EXPECT_NEAR(f.pixels, expected, kAreaTol * expected);
            if (!blocky) {
                EXPECT_LE(f.meanDepthErr, kMeanDepthTol);
                EXPECT_LE(f.meanNormalErrDeg, kMeanNormalTolDeg);
            } else {
                EXPECT_LE(f.meanDepthErr, kBlockyDepthTol);
            }
            EXPECT_LE(f.maxSurfaceErr, blocky ? kBlockyDepthTol : kMaskDepthTol);

            // The central ray and a few parallel ones, traced alone, against the analytic hit.
            const double tol = blocky ? kBlockyDepthTol
                               : kind == Kind::Mask ? kMaskDepthTol
                                                    : kRefinedDepthTol;
            for (const glm::dvec2 off : {glm::dvec2(0, 0), glm::dvec2(3.3, -2.1), glm::dvec2(-6.0, 5.5),
                                         glm::dvec2(9.1, 0.4)}) {
                Ray ray;
                ray.origin = c + glm::dvec3(off.x, -40.0, off.y);
                ray.dir = {0.0, 1.0, 0.0};
                const RayHit hit = traceRay(s, entries, ray);
                const auto t = sphereHit(g, kCentre, kRadius, ray);
                ASSERT_TRUE(t.has_value());
                ASSERT_TRUE(hit.hit) << "offset " << off.x << ", " << off.y;
                EXPECT_EQ(hit.id, 1);
                EXPECT_FALSE(hit.cutFace);
                EXPECT_NEAR(hit.t, *t, tol) << "offset " << off.x << ", " << off.y;
                if (off == glm::dvec2(0, 0))
                    std::printf("[ figures  ]   central ray depth error %.4f voxel\n", std::abs(hit.t - *t));
            }
        }
}

TEST(RayCaster, RefinedSurfacesBeatVoxelFaces) {
    // The point of sub-voxel location: every refined surface lies closer to the truth than the
    // blocky baseline's voxel faces, with better normals.
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    Scene s = orthoScene(worldOf(g, kCentre), {0, 1, 0}, {0, 0, 1}, 36.0, 64);
    const auto run = [&](Kind kind, bool blocky) {
        s.quality.blocky = blocky;
        return compareSphere(renderScene(s, {entryOf(sp.phantom, sp.shape, 1, kind)}), g, kCentre,
                             kRadius, 1);
    };
    const SphereFigures blocky = run(Kind::Colour, true);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask}) {
        SCOPED_TRACE(kindName(kind));
        const SphereFigures refined = run(kind, false);
        EXPECT_LT(refined.meanDepthErr, blocky.meanDepthErr);
        EXPECT_LT(refined.meanNormalErrDeg, blocky.meanNormalErrDeg);
    }
}

TEST(RayCaster, CutPlaneShowsADiskOfRawColours) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    const auto rgb = sp.phantom.rgb();
    for (double d : {0.0, 6.0, -5.0, 11.0})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE("d = " + std::to_string(d) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{sp.phantom.colourEntry(sp.shape, 1)};
            Scene s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 96);
            s.quality.blocky = blocky;
            // Removes y < c.y - d: the part in front of the plane, seen from the camera at -y.
            s.cuts.push_back(CutPlane{c - glm::dvec3(0.0, d, 0.0), {0.0, -1.0, 0.0}});
            const RenderResult r = renderScene(s, entries);
            const RenderImage& img = r.image;
            EXPECT_EQ(nonFinitePixels(img), 0);

            const double diskR2 = kRadius * kRadius - d * d;
            const double expected = std::numbers::pi * diskR2 / pixelArea(s);
            const int cutPixels = countCutFaces(img);
            std::printf("[ figures  ] cut d=%.0f %s: %d cut-face px (analytic %.1f, %+.2f%%)\n", d,
                        blocky ? "blocky" : "refined", cutPixels, expected,
                        100.0 * (cutPixels - expected) / expected);
            // The cut face is where the mask is set on the plane, so the mask's voxel layers
            // decide it: the disk lies between those of planes half a voxel either side (which
            // matters far from the centre, where the radius changes fast with d), within kAreaTol.
            const double a0 = std::abs(d) + kLayer, a1 = std::max(std::abs(d) - kLayer, 0.0);
            EXPECT_GE(cutPixels, (1.0 - kAreaTol) * std::numbers::pi * (kRadius * kRadius - a0 * a0) / pixelArea(s));
            EXPECT_LE(cutPixels, (1.0 + kAreaTol) * std::numbers::pi * (kRadius * kRadius - a1 * a1) / pixelArea(s));

            Scene lit = s;  // another light: cut faces must not change
            lit.light.direction = {1.0, 2.0, -1.0};
            lit.light.ambient = 0.05;
            int holes = 0, wrongColour = 0, notA = 0, wrongDepth = 0, interior = 0;
            double worstColour = 0.0;
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) {
                    const size_t p = size_t(y) * img.width + x;
                    const Ray ray = r.camera.ray(x + 0.5, y + 0.5);
                    const double tPlane = (c.y - d) - ray.origin.y;
                    const glm::dvec3 onPlane = ray.origin + tPlane * ray.dir;
                    const double rho = glm::length(glm::dvec2(onPlane.x - c.x, onPlane.z - c.z));
                    if (rho * rho < diskR2 && std::sqrt(diskR2) - rho > kHoleMargin &&
                        !(img.id[p] == 1 && img.cutFace[p]))
                        ++holes;
                    if (!img.cutFace[p]) continue;
                    EXPECT_EQ(img.id[p], 1u);
                    wrongDepth += std::abs(img.depth[p] - tPlane) > 1e-4;
                    // The pixel is the raw colour where the ray meets the plane, unshaded: the
                    // same ray traced under another light gives the same colour.
                    const glm::dvec3 raw = rawColourAt(*rgb, onPlane);
                    const RayHit h = traceRay(lit, entries, ray);
                    const double e = glm::length(h.colour - raw);
                    worstColour = std::max(worstColour, e);
                    wrongColour += !h.cutFace || e > kColourTol;
                    for (int k = 0; k < 3; ++k)
                        wrongColour += std::abs(img.rgb[3 * p + k] - raw[k]) > kFloatTol;
                    // Far enough inside the sphere every stencil voxel is fully covered (half a
                    // cube diagonal plus a stencil diagonal): colour A.
                    if (kRadius - glm::length(onPlane - c) > 2.75) {
                        ++interior;
                        notA += glm::length(raw - linearOf(kColourA)) > kColourTol;
                    }
                }
            EXPECT_EQ(holes, 0);
            EXPECT_EQ(wrongDepth, 0);
            EXPECT_EQ(wrongColour, 0) << "worst colour difference " << worstColour;
            EXPECT_GT(interior, 0);
            EXPECT_EQ(notA, 0);
        }
}

TEST(RayCaster, CutFaceOfAThresholdEntryWithoutTextureIsCtGrey) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    RenderEntry e = sp.phantom.thresholdEntry(sp.shape, 1);
    e.textureField.reset();
    e.style.window = glm::dvec2(0.0, 2000.0);
    Scene s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 32);
    s.cuts.push_back(CutPlane{c, {0.0, -1.0, 0.0}});
    Ray ray;
    ray.origin = c - glm::dvec3(0.0, 40.0, 0.0);
    ray.dir = {0.0, 1.0, 0.0};
    const RayHit h = traceRay(s, {e}, ray);
    ASSERT_TRUE(h.hit);
    EXPECT_TRUE(h.cutFace);
    EXPECT_NEAR(h.t, 40.0, 1e-9);
    const double grey = srgbToLinear(1000.0 / 2000.0);  // CT 1000 inside, window 0..2000
    EXPECT_NEAR(h.colour.r, grey, kColourTol);
    EXPECT_NEAR(h.colour.g, grey, kColourTol);
    EXPECT_NEAR(h.colour.b, grey, kColourTol);
}

/// Two spheres in one phantom: near (id 1, at smaller y, seen first from -y) and far (id 2).
struct TwoSpheres {
    Phantom phantom{kDims};
    glm::dvec3 nearCentre{21.0, 13.0, 22.5}, farCentre{26.0, 33.0, 25.0};
    double nearR = 8.0, farR = 10.0;
    size_t nearShape, farShape;
    TwoSpheres() {
        nearShape = phantom.add(test::sphereSdf(nearCentre, nearR), {210.0, 190.0, 60.0});
        farShape = phantom.add(test::sphereSdf(farCentre, farR), kColourA);
    }
};

TwoSpheres& twoSpheres() {
    static TwoSpheres t;
    return t;
}

TEST(RayCaster, ExcludedEntryLeavesNoPixel) {
    TwoSpheres& ts = twoSpheres();
    const RenderEntry nearE = ts.phantom.colourEntry(ts.nearShape, 1);
    const RenderEntry farE = ts.phantom.colourEntry(ts.farShape, 2);
    const Scene s = orthoScene(glm::dvec3(24.0, 24.0, 24.0), {0, 1, 0}, {0, 0, 1}, 40.0, 64);
    const RenderResult both = renderScene(s, {nearE, farE});
    EXPECT_GT(countId(both.image, 1), 0);
    EXPECT_GT(countId(both.image, 2), 0);
    for (const auto& [only, gone] : {std::pair{nearE, 2u}, std::pair{farE, 1u}}) {
        const RenderResult r = renderScene(s, {only});
        EXPECT_EQ(nonFinitePixels(r.image), 0);
        EXPECT_EQ(countId(r.image, gone), 0);
        int leftovers = 0;
        for (size_t p = 0; p < r.image.id.size(); ++p)
            if (r.image.id[p] == 0)
                leftovers += r.image.depth[p] != 0.0f || r.image.rgb[3 * p] != 0.0f ||
                             r.image.rgb[3 * p + 1] != 0.0f || r.image.rgb[3 * p + 2] != 0.0f;
        EXPECT_EQ(leftovers, 0) << "background pixels with colour or depth";
    }
}

TEST(RayCaster, NearerEntryOccludes) {
    TwoSpheres& ts = twoSpheres();
    const Geometry g = ts.phantom.geometry();
    for (bool blocky : {false, true}) {
        SCOPED_TRACE(blocky ? "blocky" : "refined");
        Scene s = orthoScene(glm::dvec3(24.0, 24.0, 24.0), {0, 1, 0}, {0, 0, 1}, 40.0, 64);
        s.quality.blocky = blocky;
        // Listed far first, so the order of the list cannot be what decides.
        const RenderResult r = renderScene(
            s, {ts.phantom.colourEntry(ts.farShape, 2), ts.phantom.colourEntry(ts.nearShape, 1)});
        int overlap = 0, wrong = 0, farOnly = 0, wrongFar = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                const Ray ray = r.camera.ray(x + 0.5, y + 0.5);
                const bool inNear = closestApproach(g, ts.nearCentre, ray) < ts.nearR - kHoleMargin;
                const bool inFar = closestApproach(g, ts.farCentre, ray) < ts.farR - kHoleMargin;
                const bool outNear = closestApproach(g, ts.nearCentre, ray) > ts.nearR + kHoleMargin;
                const uint32_t id = r.image.id[size_t(y) * 64 + x];
                if (inNear && inFar) {
                    ++overlap;
                    wrong += id != 1;
                } else if (inFar && outNear) {
                    ++farOnly;
                    wrongFar += id != 2;
                }
            }
        EXPECT_GT(overlap, 50);
        EXPECT_GT(farOnly, 50);
        EXPECT_EQ(wrong, 0);
        EXPECT_EQ(wrongFar, 0);
    }
}

TEST(RayCaster, SemiTransparentEntryInFrontComposites) {
    TwoSpheres& ts = twoSpheres();
    constexpr double kAlpha = 0.5;
    EntryStyle glass;
    glass.opacity = kAlpha;
    const RenderEntry nearE = ts.phantom.colourEntry(ts.nearShape, 1, glass);
    const RenderEntry farE = ts.phantom.colourEntry(ts.farShape, 2);
    const Scene s = orthoScene(glm::dvec3(24.0, 24.0, 24.0), {0, 1, 0}, {0, 0, 1}, 40.0, 64);
    const RenderResult both = renderScene(s, {nearE, farE});
    const RenderResult nearOnly = renderScene(s, {nearE});  // over the black background
    const RenderResult farOnly = renderScene(s, {farE});
    int composited = 0, wrong = 0, outside = 0, wrongId = 0;
    double worst = 0.0;
    for (size_t p = 0; p < both.image.id.size(); ++p) {
        if (nearOnly.image.id[p] != 1 || farOnly.image.id[p] != 2) continue;
        ++composited;
        wrongId += both.image.id[p] != 1;
        for (int k = 0; k < 3; ++k) {
            const double front = nearOnly.image.rgb[3 * p + k] / kAlpha;  // the shaded near colour
            const double back = farOnly.image.rgb[3 * p + k];
            const double got = both.image.rgb[3 * p + k];
            const double want = kAlpha * front + (1.0 - kAlpha) * back;
            worst = std::max(worst, std::abs(got - want));
            wrong += std::abs(got - want) > kFloatTol;
            outside += got < std::min(front, back) - kFloatTol || got > std::max(front, back) + kFloatTol;
        }
    }
    EXPECT_GT(composited, 50);
    EXPECT_EQ(wrongId, 0) << "the front-most (semi-transparent) entry owns the AOVs";
    EXPECT_EQ(wrong, 0) << "worst " << worst;
    EXPECT_EQ(outside, 0);
}

TEST(RayCaster, ProgressivePassesGiveTheWholeFrame) {
    // A coarse pass (every 4th pixel in each direction) and the rest pass after it give the bytes
    // of the whole frame, AOVs included; at a size that is no multiple of 4, 4 rays per pixel, a
    // semi-transparent entry in front, so that every path through a pixel is taken.
    TwoSpheres& ts = twoSpheres();
    EntryStyle glass;
    glass.opacity = 0.5;
    const std::vector<RenderEntry> entries = {ts.phantom.colourEntry(ts.nearShape, 1, glass),
                                              ts.phantom.colourEntry(ts.farShape, 2)};
    Scene s = orthoScene(glm::dvec3(24.0, 24.0, 24.0), {0, 1, 0}, {0, 0, 1}, 40.0, 64);
    s.image.width = 66;
    s.image.height = 50;
    s.quality.raysPerPixel = 4;
    const RenderResult whole = renderScene(s, entries);
    const RenderResult coarse = renderScene(s, entries, true, nullptr, RenderPass::Coarse);
    ASSERT_EQ(coarse.image.width, 17);
    ASSERT_EQ(coarse.image.height, 13);
    int coarseDiffer = 0;
    for (int j = 0; j < 13; ++j)
        for (int i = 0; i < 17; ++i) {
            const size_t c = size_t(j) * 17 + i, p = size_t(4 * j) * 66 + 4 * i;
            coarseDiffer += coarse.image.id[c] != whole.image.id[p] ||
                            coarse.image.depth[c] != whole.image.depth[p] ||
                            coarse.image.rgb[3 * c + 1] != whole.image.rgb[3 * p + 1];
        }
    EXPECT_EQ(coarseDiffer, 0) << "the coarse pass's pixel (i, j) is the frame's (4i, 4j)";
    EXPECT_GT(countId(coarse.image, 1), 10);
    EXPECT_GT(countId(coarse.image, 2), 5);

    const RenderResult rest = renderScene(s, entries, true, nullptr, RenderPass::Rest, &coarse.image);
    EXPECT_EQ(rest.image.width, 66);
    EXPECT_EQ(rest.image.height, 50);
    EXPECT_TRUE(rest.image.rgb == whole.image.rgb);
    EXPECT_TRUE(rest.image.depth == whole.image.depth);
    EXPECT_TRUE(rest.image.id == whole.image.id);
    EXPECT_TRUE(rest.image.normal == whole.image.normal);
    EXPECT_TRUE(rest.image.cutFace == whole.image.cutFace);
    EXPECT_EQ(coarse.stats.rays, 17 * 13 * 4);
    EXPECT_EQ(coarse.stats.rays + rest.stats.rays, whole.stats.rays);
    EXPECT_EQ(coarse.stats.hits + rest.stats.hits, whole.stats.hits);

    // The rest pass needs the coarse pass of a frame of this size.
    EXPECT_THROW(renderScene(s, entries, true, nullptr, RenderPass::Rest), UsageError);
    Scene other = s;
    other.image.width = 70;
    EXPECT_THROW(renderScene(other, entries, true, nullptr, RenderPass::Rest, &coarse.image), UsageError);
    // Either pass stops when cancelled.
    Progress cancelled;
    cancelled.cancel();
    EXPECT_THROW(renderScene(s, entries, true, &cancelled, RenderPass::Coarse), CancelledError);
    EXPECT_THROW(renderScene(s, entries, true, &cancelled, RenderPass::Rest, &coarse.image), CancelledError);
}

// ---------------------------------------------------------------------------------------------
// Numerical stability

TEST(RayCasterStability, RaysParallelToEachAxis) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    const std::vector<std::pair<glm::dvec3, glm::dvec3>> views{
        {{1, 0, 0}, {0, 0, 1}}, {{-1, 0, 0}, {0, 0, 1}}, {{0, 1, 0}, {0, 0, 1}},
        {{0, -1, 0}, {0, 0, 1}}, {{0, 0, 1}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}}};
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            for (const auto& [forward, up] : views) {
                SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined") +
                             " forward " + std::to_string(forward.x) + "," +
                             std::to_string(forward.y) + "," + std::to_string(forward.z));
                Scene s = orthoScene(c, forward, up, 36.0, 48);
                s.quality.blocky = blocky;
                const SphereFigures f = compareSphere(renderScene(s, entries), g, kCentre, kRadius, 1);
                const double expected = std::numbers::pi * kRadius * kRadius / pixelArea(s);
                EXPECT_EQ(f.nonFinite, 0);
                EXPECT_EQ(f.holes, 0) << f.firstHole;
                EXPECT_NEAR(f.pixels, expected, 2.0 * kAreaTol * expected);
                if (!blocky) {
                    EXPECT_LE(f.meanDepthErr, kMeanDepthTol);
                }
            }
        }
}

/// Traces `ray` and checks the result against the analytic sphere: finite values, a hit when the
/// line passes kHoleMargin inside (no further than `tol` voxels from the sphere's surface), no
/// hit when it passes two voxels outside. Returns a description of the first problem, or "".
std::string checkRay(const Scene& s, const std::vector<RenderEntry>& entries, const Geometry& g,
                     const glm::dvec3& centre, double radius, const Ray& ray, double tol) {
    const RayHit h = traceRay(s, entries, ray);
    const auto where = [&] {
        char b[200];
        std::snprintf(b, sizeof b, "ray o=(%.17g, %.17g, %.17g) d=(%.17g, %.17g, %.17g): ",
                      ray.origin.x, ray.origin.y, ray.origin.z, ray.dir.x, ray.dir.y, ray.dir.z);
        return std::string(b);
    };
    if (!std::isfinite(h.t) || !std::isfinite(h.colour.r) || !std::isfinite(h.colour.g) ||
        !std::isfinite(h.colour.b) || !std::isfinite(h.normal.x) || !std::isfinite(h.normal.y) ||
        !std::isfinite(h.normal.z))
        return where() + "non-finite result";
    if (h.hit && std::abs(glm::length(h.normal) - 1.0) > 1e-9) return where() + "normal not unit";
    const double miss = closestApproach(g, centre, ray);
    if (miss < radius - kHoleMargin) {
        if (!h.hit) return where() + "hole (no hit)";
        const double err = surfaceDistance(g, centre, radius, ray.origin + h.t * ray.dir);
        if (err > tol) return where() + "hit " + std::to_string(err) + " voxel off the surface";
    } else if (miss > radius + 2.0 && h.hit) {
        return where() + "hit although the line passes " + std::to_string(miss - radius) +
               " voxel outside";
    }
    return "";
}

TEST(RayCasterStability, RaysThroughVoxelEdgesAndCorners) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();  // unit voxels at the origin: index == world
    const glm::dvec3 c = worldOf(g, kCentre);
    Scene base = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 8);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            Scene s = base;
            s.quality.blocky = blocky;
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            const double tol = blocky ? kBlockyDepthTol : kMaskDepthTol;
            int rays = 0, failures = 0;
            std::string first;
            const auto check = [&](const Ray& ray) {
                ++rays;
                const std::string e = checkRay(s, entries, g, kCentre, kRadius, ray, tol);
                if (!e.empty() && failures++ == 0) first = e;
            };
            for (int i = 8; i <= 40; ++i)
                for (int j = 8; j <= 40; ++j) {
                    const double a = i + 0.5, b = j + 0.5;
                    // Along each axis on voxel edges (x, y at half integers), in both directions,
                    // and through voxel centres (integers), where stencils are degenerate.
                    for (int axis = 0; axis < 3; ++axis)
                        for (double sign : {1.0, -1.0})
                            for (double shift : {0.0, -0.5}) {
                                Ray ray;
                                ray.dir = glm::dvec3(0.0);
                                ray.dir[axis] = sign;
                                ray.origin[(axis + 1) % 3] = a + shift;
                                ray.origin[(axis + 2) % 3] = b + shift;
                                ray.origin[axis] = sign > 0 ? -4.5 : 52.5;  // on a voxel face
                                check(ray);
                            }
                    // Face diagonals through edges, body diagonals through corners.
                    // Each starts on a voxel corner outside the volume, 40 steps before the
                    // corner (a, b, 23.5 or 24.5) it passes through.
                    for (const glm::dvec3 step : {glm::dvec3(1, 1, 0), glm::dvec3(1, 0, 1),
                                                  glm::dvec3(0, 1, -1), glm::dvec3(1, 1, 1),
                                                  glm::dvec3(-1, 1, 1), glm::dvec3(1, -1, -1)}) {
                        const glm::dvec3 through = step.z == 0.0 ? glm::dvec3(a, b, 23.5)
                                                   : step.y == 0.0 ? glm::dvec3(a, 23.5, b)
                                                   : step.x == 0.0 ? glm::dvec3(23.5, a, b)
                                                                   : glm::dvec3(a, b, 24.5);
                        Ray diag;
                        diag.origin = through - 40.0 * step;
                        diag.dir = glm::normalize(step);
                        check(diag);
                    }
                }
            EXPECT_EQ(failures, 0) << failures << " of " << rays << " rays; first: " << first;
        }
}

TEST(RayCasterStability, GrazingRaysTangentToTheSphere) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal;
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            Scene s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 8);
            s.quality.blocky = blocky;
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            int failures = 0, hitsAtTangent = 0;
            std::string first;
            for (int k = 0; k < 200; ++k) {
                const glm::dvec3 u = glm::normalize(glm::dvec3(normal(rng), normal(rng), normal(rng)));
                glm::dvec3 v = glm::cross(u, glm::dvec3(normal(rng), normal(rng), normal(rng)));
                v = glm::normalize(v);
                for (double delta : {-1.5, -1e-3, -1e-9, 0.0, 1e-9, 1e-3, 0.5, 2.5}) {
                    Ray ray;
                    ray.dir = u;
                    ray.origin = c + (kRadius + delta) * v - 40.0 * u;
                    // Wherever a grazing ray hits, it is on the surface, not far inside.
                    const double tol = blocky ? kBlockyDepthTol : kMaskDepthTol;
                    std::string e = checkRay(s, entries, g, kCentre, kRadius, ray, tol);
                    const RayHit h = traceRay(s, entries, ray);
                    if (e.empty() && h.hit) {
                        const double off = surfaceDistance(g, kCentre, kRadius, ray.origin + h.t * ray.dir);
                        if (off > tol) e = "grazing hit " + std::to_string(off) + " voxel off the sphere";
                        hitsAtTangent += std::abs(delta) < 1e-2;
                    }
                    if (!e.empty() && failures++ == 0) first = e + " (delta " + std::to_string(delta) + ")";
                }
            }
            EXPECT_EQ(failures, 0) << first;
            std::printf("[ figures  ] grazing %s %s: %d of 1000 rays within 1e-2 voxel of the "
                        "tangent hit\n", kindName(kind), blocky ? "blocky" : "refined", hitsAtTangent);
            // The rays within 1e-2 voxel of the tangent lie on the true silhouette: a surface
            // without bias hits about half of them. The interpolated mask's 0.5 level alone,
            // bulging at the staircase's corners, hit 875 to 925 of them.
            if (!blocky) {
                EXPECT_GE(hitsAtTangent, 250);
                EXPECT_LE(hitsAtTangent, 750);
            }
        }
}

TEST(RayCasterStability, CameraOnAVoxelFace) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            // The eye on the volume's own face y = -0.5, on a voxel edge in x and z.
            Scene s = perspectiveScene({23.5, -0.5, 24.5}, c, {0, 0, 1}, 40.0, 48);
            s.quality.blocky = blocky;
            const SphereFigures f = compareSphere(renderScene(s, entries), g, kCentre, kRadius, 1);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            // The eye on the face between the first set voxel of the column x = z = 24 (y = 11)
            // and the one before it: exactly on the mask's boundary.
            ASSERT_TRUE(entries[0].mask->voxel(24, 11, 24));
            ASSERT_FALSE(entries[0].mask->voxel(24, 10, 24));
            s = perspectiveScene({24.0, 10.5, 24.0}, {24.0, 30.0, 24.0}, {0, 0, 1}, 40.0, 24);
            s.quality.blocky = blocky;
            const RenderResult r = renderScene(s, entries);
            EXPECT_EQ(nonFinitePixels(r.image), 0);
            const size_t centrePixel = size_t(12) * 24 + 12;
            EXPECT_EQ(r.image.id[centrePixel], 1u);
            EXPECT_LT(r.image.depth[centrePixel], 1.0);
            // Looking back out from the face: nothing but the sphere's own boundary behind.
            s = perspectiveScene({24.0, 10.5, 24.0}, {24.0, 0.0, 24.0}, {0, 0, 1}, 40.0, 24);
            s.quality.blocky = blocky;
            EXPECT_EQ(nonFinitePixels(renderScene(s, entries).image), 0);
        }
}

TEST(RayCasterStability, CameraInsideAnObjectSeesACutFaceAtZero) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    const glm::dvec3 raw = rawColourAt(*sp.phantom.rgb(), c);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            Scene s = perspectiveScene(c, c + glm::dvec3(0.3, 1.0, -0.2), {0, 0, 1}, 90.0, 24);
            s.quality.blocky = blocky;
            const RenderResult r = renderScene(s, entries);
            EXPECT_EQ(nonFinitePixels(r.image), 0);
            EXPECT_EQ(countId(r.image, 1), 24 * 24);
            EXPECT_EQ(countCutFaces(r.image), 24 * 24);
            int wrong = 0;
            for (int y = 0; y < 24; y += 5)
                for (int x = 0; x < 24; x += 5) {
                    const RayHit h = traceRay(s, entries, r.camera.ray(x + 0.5, y + 0.5));
                    wrong += !h.hit || !h.cutFace || h.t != 0.0 || h.id != 1 ||
                             glm::length(h.colour - raw) > kColourTol;
                }
            EXPECT_EQ(wrong, 0);
            EXPECT_NEAR(glm::length(raw - linearOf(kColourA)), 0.0, kColourTol);
        }
}

TEST(RayCasterStability, NearPlaneInsideAnObjectShowsACutFaceThereAndPastItSeesTheFarSide) {
    // The eye 1 mm inside the sphere's surface, looking in: with a near plane the first hit is
    // the cut face on that plane, not at the eye; with the plane past the sphere, nothing.
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    const double r = kRadius * g.spacing.x;
    const glm::dvec3 eye = c - glm::dvec3(0.0, r - 1.0, 0.0);
    const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, Kind::Colour)};
    Scene s = perspectiveScene(eye, c, {0, 0, 1}, 20.0, 16);
    s.camera.nearMm = 4.0;
    const Camera cam(s.camera, entriesBounds(entries), 16, 16);
    const RayHit h = traceRay(s, entries, cam.ray(8.0, 8.0));
    ASSERT_TRUE(h.hit);
    EXPECT_TRUE(h.cutFace);
    EXPECT_NEAR(h.t, 4.0 / glm::dot(cam.ray(8.0, 8.0).dir, cam.forward()), 1e-9);
    s.camera.nearMm = 2.0 * r + 2.0;
    const Camera past(s.camera, entriesBounds(entries), 16, 16);
    EXPECT_FALSE(traceRay(s, entries, past.ray(8.0, 8.0)).hit);
    // Near 0 is the camera at the eye, as before: a cut face at t = 0.
    s.camera.nearMm = 0.0;
    const RayHit atEye = traceRay(s, entries, Camera(s.camera, {}, 16, 16).ray(8.0, 8.0));
    EXPECT_TRUE(atEye.hit && atEye.cutFace);
    EXPECT_EQ(atEye.t, 0.0);
}

TEST(RayCaster, AttenuatedHeadlightDarkensTheFartherSurface) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    EntryStyle flat;
    flat.texture = false;
    const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, Kind::Mask, flat)};
    Scene s = perspectiveScene(c - glm::dvec3(0.0, 40.0, 0.0), c, {0, 0, 1}, 20.0, 16);
    const Camera cam(s.camera, entriesBounds(entries), 16, 16);
    const Ray ray = cam.ray(8.0, 8.0);
    const RayHit plain = traceRay(s, entries, ray);
    ASSERT_TRUE(plain.hit);
    s.light.attenuationMm = 10.0;
    const RayHit dim = traceRay(s, entries, ray);
    ASSERT_TRUE(dim.hit);
    EXPECT_EQ(dim.t, plain.t);
    for (int k = 0; k < 3; ++k) EXPECT_LT(dim.colour[k], plain.colour[k]);
    // Exactly the shading at the hit's distance from the eye.
    EXPECT_EQ(dim.colour, shadePhong(s.light, glm::dvec3(srgbToLinear(0.8)), plain.normal,
                                     ray.dir, plain.t));
    s.light.attenuationMm = -1.0;
    EXPECT_THROW(traceRay(s, entries, ray), InputError);
}

TEST(RayCasterStability, CameraOutsideTheVolumeLookingAwaySeesNothing) {
    SpherePhantom& sp = standardPhantom();
    for (Kind kind : {Kind::Colour, Kind::Mask})
        for (bool blocky : {false, true}) {
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            for (const auto& [eye, at] : {std::pair{glm::dvec3(24, -10, 24), glm::dvec3(24, -20, 24)},
                                          std::pair{glm::dvec3(60, 60, 60), glm::dvec3(70, 71, 72)},
                                          std::pair{glm::dvec3(-0.5, 24, 24), glm::dvec3(-1.5, 24, 24)}}) {
                for (Projection proj : {Projection::Perspective, Projection::Orthographic}) {
                    Scene s = perspectiveScene(eye, at, {0, 0, 1}, 60.0, 32);
                    s.camera.projection = proj;
                    s.camera.heightMm = 30.0;
                    s.quality.blocky = blocky;
                    s.image.background = {0.2, 0.3, 0.4};
                    const RenderResult r = renderScene(s, entries);
                    EXPECT_EQ(nonFinitePixels(r.image), 0);
                    EXPECT_EQ(countId(r.image, 0), 32 * 32);
                    EXPECT_EQ(r.stats.hits, 0);
                    const float bg = float(srgbToLinear(0.2));
                    EXPECT_FLOAT_EQ(r.image.rgb[0], bg);
                    EXPECT_FLOAT_EQ(r.image.rgb[3 * (32 * 32 - 1)], bg);
                }
            }
        }
}

TEST(RayCasterStability, CutPlaneOnAVoxelFace) {
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    const glm::dvec3 c = worldOf(g, kCentre);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true})
            for (double plane : {20.5, 20.0, 29.5}) {  // faces (x.5) and a plane of voxel centres
                SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined") +
                             " plane y = " + std::to_string(plane));
                const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
                Scene s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 36.0, 64);
                s.quality.blocky = blocky;
                s.cuts.push_back(CutPlane{{0.0, plane, 0.0}, {0.0, -1.0, 0.0}});
                const RenderResult r = renderScene(s, entries);
                EXPECT_EQ(nonFinitePixels(r.image), 0);
                const double d = kCentre.y - plane;
                const double diskR2 = kRadius * kRadius - d * d;
                int holes = 0, cuts = 0, wrongDepth = 0;
                for (int y = 0; y < 64; ++y)
                    for (int x = 0; x < 64; ++x) {
                        const size_t p = size_t(y) * 64 + x;
                        const Ray ray = r.camera.ray(x + 0.5, y + 0.5);
                        const double tPlane = plane - ray.origin.y;
                        const glm::dvec3 on = ray.origin + tPlane * ray.dir;
                        const double rho = glm::length(glm::dvec2(on.x - c.x, on.z - c.z));
                        if (rho < std::sqrt(diskR2) - kHoleMargin) holes += !(r.image.id[p] == 1 && r.image.cutFace[p]);
                        if (r.image.cutFace[p]) {
                            ++cuts;
                            wrongDepth += std::abs(r.image.depth[p] - tPlane) > 1e-4;
                        }
                    }
                const double expected = std::numbers::pi * diskR2 / pixelArea(s);
                EXPECT_EQ(holes, 0);
                EXPECT_EQ(wrongDepth, 0);
                const double a0 = std::abs(d) + kLayer, a1 = std::max(std::abs(d) - kLayer, 0.0);
                EXPECT_GE(cuts, (1.0 - kAreaTol) * std::numbers::pi * (kRadius * kRadius - a0 * a0) / pixelArea(s));
                EXPECT_LE(cuts, (1.0 + kAreaTol) * std::numbers::pi * (kRadius * kRadius - a1 * a1) / pixelArea(s));
                std::printf("[ figures  ] cut on y = %.1f %s %s: %d cut-face px (analytic %.1f)\n",
                            plane, kindName(kind), blocky ? "blocky" : "refined", cuts, expected);
                // With the plane in front of the centre, the kept front surface closes the
                // silhouette around the disk.
                if (d > 0.0) {
                    const SphereFigures f = compareSphere(r, g, kCentre, kRadius, 1);
                    EXPECT_EQ(f.holes, 0) << f.firstHole;
                }
            }
}

TEST(RayCasterStability, OneVoxelObjectIsHitThroughItsCentre) {
    const glm::dvec3 v{20.0, 21.0, 22.0};
    Phantom p(Dims{40, 40, 40});
    const size_t shape = p.add(test::boxSdf(v, glm::dvec3(0.5)), kColourA);  // exactly its cube
    ASSERT_EQ(p.mask(shape).count(), 1);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> normal;
    std::vector<glm::dvec3> dirs{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1},
                                 glm::normalize(glm::dvec3(1, 1, 0)), glm::normalize(glm::dvec3(1, 1, 1)),
                                 glm::normalize(glm::dvec3(-1, 1, -1))};
    for (int k = 0; k < 60; ++k)
        dirs.push_back(glm::normalize(glm::dvec3(normal(rng), normal(rng), normal(rng))));
    for (Kind kind : {Kind::Colour, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{entryOf(p, shape, 1, kind)};
            Scene s = orthoScene(v, {0, 1, 0}, {0, 0, 1}, 4.0, 8);
            s.quality.blocky = blocky;
            int misses = 0;
            std::string first;
            for (const glm::dvec3& d : dirs)
                for (double dist : {15.0, 15.37, 3.0}) {
                    Ray ray;
                    ray.dir = d;
                    ray.origin = v - dist * d;
                    const RayHit h = traceRay(s, entries, ray);
                    // Refined: the filtered mask reaches 0.5 within half a voxel of the centre
                    // (0.36 along a diagonal); blocky: the cube's entry face.
                    const double lo = dist - (blocky ? std::sqrt(3.0) / 2.0 : 0.5) - 1e-9;
                    const double hi = dist - (blocky ? 0.5 : 0.0) + 1e-9;
                    const bool ok = h.hit && h.id == 1 && std::isfinite(h.t) && h.t >= lo &&
                                    h.t <= hi && !h.cutFace;
                    if (!ok && misses++ == 0)
                        first = "dir (" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " +
                                std::to_string(d.z) + ") dist " + std::to_string(dist) +
                                (h.hit ? " t=" + std::to_string(h.t) : " no hit");
                }
            EXPECT_EQ(misses, 0) << first;
            // And a small image of it: no NaN, the centre pixel hits.
            const RenderResult r = renderScene(s, entries);
            EXPECT_EQ(nonFinitePixels(r.image), 0);
            EXPECT_GT(countId(r.image, 1), 0);
        }
}

TEST(RayCasterStability, ColourLineTangentToTheEllipsoid) {
    // Background B and shape colour A differ in red only; the quadric touches the line B-A at A
    // (discriminant exactly 0 for every interpolated colour), or lies just across it
    // (discriminant barely positive), for a sphere and an elongated ellipsoid. Only colours at
    // A itself are inside, so the colour crossing is at best found on the inner voxels and the
    // mask's crossing takes over elsewhere: no NaN, no hole, depth within the mask's reach.
    const glm::dvec3 a{150.0, 100.0, 100.0}, b{50.0, 100.0, 100.0};
    Phantom p(kDims, {}, b);
    const size_t shape = p.add(test::sphereSdf(kCentre, kRadius), a);
    const Geometry g = p.geometry();
    std::vector<std::pair<std::string, Quadric>> quadrics;
    {
        Quadric q;
        q.centre = a + glm::dvec3(0.0, 40.0, 0.0);
        q.scale2 = 1600.0;
        quadrics.emplace_back("sphere tangent at A", q);
        q.centre = a + glm::dvec3(0.0, 39.999, 0.0);
        quadrics.emplace_back("sphere just across A", q);
        q.centre = a + glm::dvec3(0.0, 0.0, -40.0);
        q.inverse = glm::dmat3(1.0 / 400.0, 0, 0, 0, 1.0 / 100.0, 0, 0, 0, 1.0 / 1600.0);
        q.scale2 = 1.0;
        quadrics.emplace_back("ellipsoid tangent at A", q);
        q.scale2 = 1.0 + 1e-12;
        quadrics.emplace_back("ellipsoid just across A", q);
    }
    for (const auto& [name, q] : quadrics) {
        SCOPED_TRACE(name);
        RenderEntry e = p.colourEntry(shape, 1);
        e.ellipsoids = {q};
        ASSERT_TRUE(q.contains(a));
        ASSERT_FALSE(q.contains(glm::mix(b, a, 0.99)));
        const Scene s = orthoScene(worldOf(g, kCentre), {0, 1, 0}, {0, 0, 1}, 36.0, 64);
        const RenderResult r = renderScene(s, {e});
        const SphereFigures f = compareSphere(r, g, kCentre, kRadius, 1);
        EXPECT_EQ(f.nonFinite, 0);
        EXPECT_EQ(f.holes, 0) << f.firstHole;
        EXPECT_LE(f.maxSurfaceErr, kDegenerateSurfaceTol);
        std::printf("[ figures  ] %s: depth err mean %.3f, off the surface at most %.3f voxel, "
                    "%lld refined by colour, %lld by mask\n", name.c_str(), f.meanDepthErr, f.maxSurfaceErr,
                    (long long)r.stats.refinedByColour, (long long)r.stats.refinedByMask);
    }
}

TEST(RayCasterStability, EllipsoidReachingPastTheRgbCube) {
    // A quadric that holds every 8-bit colour: the classifier never changes inside the bracket,
    // so the mask locates the surface; nothing may overflow into NaN.
    SpherePhantom& sp = standardPhantom();
    const Geometry g = sp.phantom.geometry();
    RenderEntry e = sp.phantom.colourEntry(sp.shape, 1);
    Quadric q;
    q.centre = {128.0, 128.0, 128.0};
    q.inverse = glm::dmat3(1e-300);
    q.scale2 = 1e300;
    e.ellipsoids = {q};
    const Scene s = orthoScene(worldOf(g, kCentre), {0, 1, 0}, {0, 0, 1}, 36.0, 48);
    const SphereFigures f = compareSphere(renderScene(s, {e}), g, kCentre, kRadius, 1);
    EXPECT_EQ(f.nonFinite, 0);
    EXPECT_EQ(f.holes, 0) << f.firstHole;
    EXPECT_LE(f.maxSurfaceErr, kMaskDepthTol);
}

TEST(RayCasterStability, ExtremelyAnisotropicVoxels) {
    // 0.01 x 0.01 x 10 mm: the index-space sphere is a world ellipsoid 0.18 mm wide and 180 mm
    // tall.
    Geometry g;
    g.spacing = {0.01, 0.01, 10.0};
    const glm::dvec3 centre{19.6, 20.3, 11.8};
    constexpr double r = 9.0;
    SpherePhantom sp(g, centre, r, Dims{40, 40, 24});
    const glm::dvec3 c = worldOf(g, centre);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            // Down the 10 mm axis: a disk of radius 0.09 mm.
            Scene s = orthoScene(c, {0, 0, -1}, {0, 1, 0}, 0.25, 64, 64, 400.0);
            s.quality.blocky = blocky;
            SphereFigures f = compareSphere(renderScene(s, entries), g, centre, r, 1);
            const double expected = std::numbers::pi * 0.09 * 0.09 / pixelArea(s);
            printFigures(std::string("anisotropic, along z, ") + kindName(kind) +
                             (blocky ? " blocky" : " refined"), f, expected);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            EXPECT_NEAR(f.pixels, expected, kAreaTol * expected);
            if (!blocky) {
                EXPECT_LE(f.meanDepthErr, kMeanDepthTol);
            }
            if (!blocky) {
                EXPECT_LE(f.meanNormalErrDeg, kMeanNormalTolDeg);
            }
            // Across the 0.01 mm voxels: a 5-pixel wide strip whose middle column crosses the
            // ellipsoid's axis.
            s = orthoScene(c, {0, 1, 0}, {0, 0, 1}, 220.0, 5, 96);
            s.quality.blocky = blocky;
            f = compareSphere(renderScene(s, entries), g, centre, r, 1);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            EXPECT_GT(f.pixels, 60);
            if (!blocky) {
                EXPECT_LE(f.meanDepthErr, kMeanDepthTol);
            }
            // Obliquely, in perspective.
            s = perspectiveScene(c + glm::dvec3(3.0, -2.0, 40.0), c, {0, 1, 0}, 10.0, 33);
            s.quality.blocky = blocky;
            f = compareSphere(renderScene(s, entries), g, centre, r, 1);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            EXPECT_GT(f.pixels, 0);
        }
}

TEST(RayCasterStability, OriginAtAMillionMillimetres) {
    Geometry far;
    far.origin = {1e6, -1e6, 1e6};
    SpherePhantom sp(far);
    SpherePhantom& near0 = standardPhantom();
    const glm::dvec3 cFar = worldOf(far, kCentre), c0 = worldOf(Geometry{}, kCentre);
    for (Kind kind : {Kind::Colour, Kind::Threshold, Kind::Mask})
        for (bool blocky : {false, true}) {
            SCOPED_TRACE(std::string(kindName(kind)) + (blocky ? " blocky" : " refined"));
            Scene s = orthoScene(cFar, {0, 1, 0}, {0, 0, 1}, 36.0, 64);
            s.quality.blocky = blocky;
            const std::vector<RenderEntry> entries{entryOf(sp.phantom, sp.shape, 1, kind)};
            const SphereFigures f = compareSphere(renderScene(s, entries), far, kCentre, kRadius, 1);
            EXPECT_EQ(f.nonFinite, 0);
            EXPECT_EQ(f.holes, 0) << f.firstHole;
            if (!blocky) {
                EXPECT_LE(f.meanDepthErr, kMeanDepthTol);
            }
            // With an oblique cut, the same picture as at the origin, up to rounding at 1e6 mm.
            s.cuts.push_back(CutPlane{cFar + glm::dvec3(0, 0, 6.5), {0, -0.6, 0.8}});
            const RenderResult r = renderScene(s, entries);
            Scene s0 = orthoScene(c0, {0, 1, 0}, {0, 0, 1}, 36.0, 64);
            s0.quality.blocky = blocky;
            s0.cuts.push_back(CutPlane{c0 + glm::dvec3(0, 0, 6.5), {0, -0.6, 0.8}});
            const RenderResult r0 = renderScene(s0, {entryOf(near0.phantom, near0.shape, 1, kind)});
            EXPECT_EQ(nonFinitePixels(r.image), 0);
            EXPECT_GT(countCutFaces(r.image), 100);
            int differentId = 0, differentDepth = 0;
            double worstColour = 0.0;
            for (size_t p = 0; p < r.image.id.size(); ++p) {
                if (r.image.id[p] != r0.image.id[p]) {
                    ++differentId;
                    continue;
                }
                differentDepth += std::abs(r.image.depth[p] - r0.image.depth[p]) > 1e-3;
                for (int k = 0; k < 3; ++k)
                    worstColour = std::max(worstColour, double(std::abs(r.image.rgb[3 * p + k] -
                                                                        r0.image.rgb[3 * p + k])));
            }
            EXPECT_LE(differentId, 2);
            EXPECT_EQ(differentDepth, 0);
            EXPECT_LE(worstColour, 1e-3);
        }
}

TEST(RayCaster, ResultDoesNotDependOnThreads) {
    Phantom p(kDims);
    const size_t ball = p.add(test::sphereSdf({17.0, 24.0, 26.0}, 9.0), kColourA, 1200.0);
    const size_t ring = p.add(test::torusSdf({28.0, 24.0, 20.0}, 10.0, 4.0), {230.0, 200.0, 120.0}, 900.0);
    const size_t dot = p.add(test::sphereSdf({30.0, 12.0, 36.0}, 3.0), {90.0, 200.0, 90.0}, 2000.0);
    EntryStyle glass;
    glass.opacity = 0.6;
    EntryStyle plain;
    plain.texture = false;
    plain.colour = {0.2, 0.7, 0.9};
    const std::vector<RenderEntry> entries{p.colourEntry(ball, 3, glass), p.thresholdEntry(ring, 5),
                                           p.maskEntry(dot, 9, plain)};
    for (bool blocky : {false, true}) {
        Scene s = perspectiveScene({-20.0, -40.0, 60.0}, {24.0, 24.0, 24.0}, {0, 0, 1}, 35.0, 80);
        s.image.height = 72;
        s.quality.raysPerPixel = 4;
        s.quality.blocky = blocky;
        s.cuts.push_back(CutPlane{{0.0, 0.0, 27.0}, glm::normalize(glm::dvec3(0.1, -0.2, 1.0))});
        const RenderResult a = renderScene(s, entries, true), b = renderScene(s, entries, false),
                           c = renderScene(s, entries, true);
        EXPECT_GT(countId(a.image, 3) + countId(a.image, 5) + countId(a.image, 9), 500);
        EXPECT_GT(countCutFaces(a.image), 0);
        for (const RenderImage* other : {&b.image, &c.image}) {
            EXPECT_EQ(0, std::memcmp(a.image.rgb.data(), other->rgb.data(), a.image.rgb.size() * 4));
            EXPECT_EQ(0, std::memcmp(a.image.depth.data(), other->depth.data(), a.image.depth.size() * 4));
            EXPECT_EQ(0, std::memcmp(a.image.normal.data(), other->normal.data(), a.image.normal.size() * 4));
            EXPECT_EQ(a.image.id, other->id);
            EXPECT_EQ(a.image.cutFace, other->cutFace);
        }
        EXPECT_EQ(a.stats.samples, b.stats.samples);
        EXPECT_EQ(a.stats.hits, b.stats.hits);
    }
}

}  // namespace
}  // namespace cryoatlas::render
