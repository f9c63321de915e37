// The scene that the renderer's peer benchmarks share (bench_render_peer: OpenVDB's level-set ray
// intersector; bench_render_mesh_peer: OpenVDB meshes in Embree), so that every peer is judged on
// the same masks, rays, shading and truth.
//   - The phantom at 192x192x144 voxels: its 160x160x120 mm field of view then has 0.8333 mm
//     voxels on every axis (OpenVDB's intersector and topologyToLevelSet refuse others).
//   - Nine organs that are not nested in one another (liver, stomach, heart, both kidneys, aorta,
//     vertebra, both back muscles), each with its exact phantom label mask (Phantom::labels == its
//     label, so a nested object such as the medulla or the marrow is a cavity inside it), kept as
//     the Mask and as the MaskGrid (gridFromMask, the atlas's stored form).
//   - Our colour ellipsoids: each organ's example recipe (examples/phantom/<organ>.recipe.json)
//     refitted on this phantom: the samples inside its outlines (collectSamples), with the
//     recipe's f (fitEllipsoid). The outlines were drawn on the default 128-slice phantom; x and y
//     are the same 192-voxel grid here, and slice z maps to the slice at the same world z
//     (rounded). The recipes' morphology and components are not run.
//   - Our preparation (ourEntries): render::EntryGrid per entry from its MaskGrid, the artificial
//     colour, resolveSources of the default style.
//   - Truth: per pixel the nearest analytic surface (ingest::firstHit and ingest::normal over the
//     scene's objects) of the pixel-centre ray Camera::ray(x + 0.5, y + 0.5); measureErrors
//     compares a Frame with it (depth in voxels, normal in degrees, wrong-object fraction split
//     into missed, extra and other object, and holes: misses where the truth shows one object over
//     every pixel within two voxels' projected width).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <openvdb/openvdb.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "atlas/core/error.h"
#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "bench_arguments.h"
#include "ingest/phantom.h"
#include "render/camera.h"
#include "render/entry_grid.h"
#include "render/image_output.h"
#include "render/ray_caster.h"
#include "render/render_entry.h"
#include "render/shading.h"
#include "render/source_field.h"
#include "segment/ellipsoid.h"
#include "segment/recipe.h"
#include "segment/samples.h"

namespace cryoatlas::bench {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Organ {
    const char* name;
    glm::dvec3 colour;  // sRGB
};

inline const Organ kOrgans[] = {
    {"liver", {0.55, 0.22, 0.18}},
    {"stomach", {0.85, 0.62, 0.55}},
    {"heart", {0.75, 0.15, 0.15}},
    {"kidney_left", {0.60, 0.35, 0.20}},
    {"kidney_right", {0.60, 0.40, 0.25}},
    {"aorta", {0.85, 0.10, 0.10}},
    {"vertebra", {0.92, 0.90, 0.82}},
    {"muscle_back_left", {0.70, 0.30, 0.30}},
    {"muscle_back_right", {0.65, 0.28, 0.32}},
};

/// A frame as both sides leave it: per pixel depth (mm from the eye, 0 = none), entry id
/// (0 = none), world unit normal facing the viewer, linear RGB.
struct Frame {
    int width = 0, height = 0;
    std::vector<float> depth, normal, rgb;
    std::vector<uint32_t> id;
};

inline Frame fromRender(const render::RenderImage& img) {
    return {img.width, img.height, img.depth, img.normal, img.rgb, img.id};
}

/// CPU seconds used by the process so far, all threads.
inline double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline glm::dvec3 decodeSrgb(const glm::dvec3& c) {
    return {render::srgbToLinear(std::clamp(c.r, 0.0, 1.0)),
            render::srgbToLinear(std::clamp(c.g, 0.0, 1.0)),
            render::srgbToLinear(std::clamp(c.b, 0.0, 1.0))};
}

/// Entry and exit of the ray through an axis-aligned box; false when it misses.
inline bool slab(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi,
          double& t0, double& t1) {
    t0 = 0.0;
    t1 = kInf;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            continue;
        }
        double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

/// A frame of w x h pixels that nothing has hit.
inline Frame blankFrame(int w, int h) {
    Frame f;
    f.width = w;
    f.height = h;
    f.depth.assign(size_t(w) * h, 0.0f);
    f.id.assign(size_t(w) * h, 0u);
    f.normal.assign(size_t(w) * h * 3, 0.0f);
    f.rgb.assign(size_t(w) * h * 3, 0.0f);
    return f;
}

/// Stores pixel p of a peer's frame: the hit of entry index `entry` (id entry + 1) at t mm along
/// the ray, with normal n of any length (normalised and turned towards the viewer; the ray's
/// reverse where it is degenerate), shaded by render::shadePhong with the linear albedo.
inline void storeHit(Frame& f, size_t p, const render::Ray& ray, double t, size_t entry,
                     glm::dvec3 n, const glm::dvec3& albedo, const render::Light& light) {
    const double len = glm::length(n);
    n = len > 1e-12 && std::isfinite(len) ? n / len : -ray.dir;
    if (glm::dot(n, ray.dir) > 0.0) n = -n;
    const glm::dvec3 c = render::shadePhong(light, albedo, n, ray.dir);
    f.depth[p] = float(t);
    f.id[p] = uint32_t(entry + 1);
    for (int k = 0; k < 3; ++k) {
        f.normal[3 * p + k] = float(n[k]);
        f.rgb[3 * p + k] = float(c[k]);
    }
}

/// The analytic truth per pixel: nearest surface over the scene's objects.
struct Truth {
    std::vector<double> depth;       // mm, 0 = none
    std::vector<uint32_t> id;        // entry id
    std::vector<glm::dvec3> normal;  // facing the viewer
    int64_t overpainted = 0;         // hits whose point just inside belongs to another label
};

inline Truth groundTruth(const std::vector<ingest::PhantomObject>& all,
                  const std::vector<const ingest::PhantomObject*>& scene,
                  const render::Camera& camera, int w, int h) {
    Truth t;
    t.depth.assign(size_t(w) * h, 0.0);
    t.id.assign(size_t(w) * h, 0u);
    t.normal.assign(size_t(w) * h, glm::dvec3(0.0));
    std::vector<ingest::BoundsMm> boxes;
    for (const auto* o : scene) boxes.push_back(ingest::shapeBounds(o->shape));
    std::vector<int64_t> overRows(size_t(h), 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y)
            for (int x = 0; x < w; ++x) {
                const render::Ray ray = camera.ray(x + 0.5, y + 0.5);
                double best = kInf;
                size_t bi = 0;
                for (size_t i = 0; i < scene.size(); ++i) {
                    double t0, t1;
                    if (!slab(ray.origin, ray.dir, boxes[i].lo - 1.0, boxes[i].hi + 1.0, t0, t1) ||
                        t0 > best)
                        continue;
                    const auto hit = ingest::firstHit(scene[i]->shape, ray.origin, ray.dir, t0,
                                                      std::min(t1, best));
                    if (hit && *hit < best) {
                        best = *hit;
                        bi = i;
                    }
                }
                if (!std::isfinite(best)) continue;
                const size_t p = size_t(y) * w + x;
                t.depth[p] = best;
                t.id[p] = uint32_t(bi + 1);
                const glm::dvec3 q = ray.origin + best * ray.dir;
                glm::dvec3 n = ingest::normal(scene[bi]->shape, q);
                if (glm::dot(n, ray.dir) > 0.0) n = -n;
                t.normal[p] = n;
                if (ingest::labelAt(all, q + 1e-3 * ray.dir) != scene[bi]->label)
                    ++overRows[size_t(y)];
            }
    });
    for (int64_t c : overRows) t.overpainted += c;
    return t;
}

struct Errors {
    int64_t compared = 0, union_ = 0, missed = 0, extra = 0, other = 0, holes = 0, nonFinite = 0;
    double meanDepthVox = 0, signedDepthVox = 0, p95DepthVox = 0, maxDepthVox = 0,
           meanNormalDeg = 0, p95NormalDeg = 0, wrongFraction = 0;
};

/// holeRadius(t): pixels spanned by two voxels at depth t mm (the neighbourhood that must be
/// covered by one object in the truth for a miss to count as a hole rather than an edge).
template <typename HoleRadius>
Errors measureErrors(const Frame& f, const Truth& t, double voxelMm, HoleRadius&& holeRadius) {
    Errors e;
    std::vector<double> depth, angle;
    double signedSum = 0;
    const int w = f.width, h = f.height;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t p = size_t(y) * w + x;
            const float* n = &f.normal[3 * p];
            const float* c = &f.rgb[3 * p];
            if (!std::isfinite(f.depth[p]) || !std::isfinite(n[0]) || !std::isfinite(n[1]) ||
                !std::isfinite(n[2]) || !std::isfinite(c[0]) || !std::isfinite(c[1]) ||
                !std::isfinite(c[2]))
                ++e.nonFinite;
            const uint32_t got = f.id[p], want = t.id[p];
            if (got == 0 && want == 0) continue;
            ++e.union_;
            if (got != want) {
                if (got == 0) {
                    ++e.missed;
                    const int r = holeRadius(t.depth[p]);
                    bool interior = x >= r && y >= r && x + r < w && y + r < h;
                    for (int dy = -r; interior && dy <= r; ++dy)
                        for (int dx = -r; dx <= r; ++dx)
                            if (t.id[size_t(y + dy) * w + x + dx] != want) interior = false;
                    e.holes += interior;
                } else if (want == 0) {
                    ++e.extra;
                } else {
                    ++e.other;
                }
                continue;
            }
            ++e.compared;
            const double d = (double(f.depth[p]) - t.depth[p]) / voxelMm;
            depth.push_back(std::abs(d));
            signedSum += d;
            const glm::dvec3 nn(n[0], n[1], n[2]);
            const double cosA = std::clamp(glm::dot(glm::normalize(nn), t.normal[p]), -1.0, 1.0);
            angle.push_back(std::acos(cosA) * 180.0 / std::numbers::pi);
        }
    const auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v) s += x;
        return v.empty() ? 0.0 : s / double(v.size());
    };
    const auto pct = [](std::vector<double> v, double q) {
        if (v.empty()) return 0.0;
        const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
        std::nth_element(v.begin(), v.begin() + long(k), v.end());
        return v[k];
    };
    e.meanDepthVox = mean(depth);
    e.signedDepthVox = depth.empty() ? 0.0 : signedSum / double(depth.size());
    e.p95DepthVox = pct(depth, 0.95);
    e.maxDepthVox = depth.empty() ? 0.0 : *std::max_element(depth.begin(), depth.end());
    e.meanNormalDeg = mean(angle);
    e.p95NormalDeg = pct(angle, 0.95);
    e.wrongFraction = e.union_ ? double(e.missed + e.extra + e.other) / double(e.union_) : 0.0;
    return e;
}

inline double imageDifference(const Frame& a, const Frame& b) {
    double s = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) s += std::abs(double(a.rgb[i]) - double(b.rgb[i]));
    return a.rgb.empty() ? 0.0 : s / double(a.rgb.size());
}

inline void writePng(const Frame& f, const std::filesystem::path& file) {
    render::RenderImage img;
    img.width = f.width;
    img.height = f.height;
    img.rgb = f.rgb;
    img.depth = f.depth;
    img.id = f.id;
    img.normal = f.normal;
    img.cutFace.assign(f.id.size(), 0u);
    render::writeRender(img, file, {});
}


/// The pixel counts behind two frames' errors, as a table of ours beside the peer's.
inline void printPixelCounts(const Errors& eo, const Errors& ep) {
    std::printf("\n%-34s %12s %12s\n", "pixels", "ours", "peer");
    const auto count = [](const char* name, int64_t a, int64_t b) {
        std::printf("%-34s %12lld %12lld\n", name, static_cast<long long>(a),
                    static_cast<long long>(b));
    };
    count("compared (same object as truth)", eo.compared, ep.compared);
    count("either hits (wrong-object base)", eo.union_, ep.union_);
    count("missed (truth hits, none)", eo.missed, ep.missed);
    count("extra (truth none, hit)", eo.extra, ep.extra);
    count("other object", eo.other, ep.other);
    count("holes (missed, >= 2 voxels inside)", eo.holes, ep.holes);
    count("non-finite depth/normal/colour", eo.nonFinite, ep.nonFinite);
}

/// The rows of two frames' errors in a CSV of "figure,ours,peer".
inline void writeErrorCsv(std::ostream& csv, const Errors& eo, const Errors& ep) {
    csv << "mean_depth_error_voxels," << eo.meanDepthVox << "," << ep.meanDepthVox << "\n";
    csv << "mean_signed_depth_error_voxels," << eo.signedDepthVox << "," << ep.signedDepthVox
        << "\n";
    csv << "p95_depth_error_voxels," << eo.p95DepthVox << "," << ep.p95DepthVox << "\n";
    csv << "max_depth_error_voxels," << eo.maxDepthVox << "," << ep.maxDepthVox << "\n";
    csv << "mean_normal_error_deg," << eo.meanNormalDeg << "," << ep.meanNormalDeg << "\n";
    csv << "p95_normal_error_deg," << eo.p95NormalDeg << "," << ep.p95NormalDeg << "\n";
    csv << "wrong_object_fraction," << eo.wrongFraction << "," << ep.wrongFraction << "\n";
    csv << "missed_pixels," << eo.missed << "," << ep.missed << "\n";
    csv << "extra_pixels," << eo.extra << "," << ep.extra << "\n";
    csv << "other_object_pixels," << eo.other << "," << ep.other << "\n";
    csv << "interior_misses," << eo.holes << "," << ep.holes << "\n";
    csv << "non_finite_pixels," << eo.nonFinite << "," << ep.nonFinite << "\n";
}

/// Command line of the peer benchmarks: [--runs R] [--size WxH] [--out DIR]. False (after one
/// error line) on a malformed size.
struct PeerArgs {
    int runs = 5, width = 1024, height = 1024;
    std::filesystem::path out;
};

/// The peer benchmarks' command line (bench_arguments.h: --help, one error line and exit 2);
/// --out defaults to `out`.
inline PeerArgs parsePeerArgs(int argc, char** argv, const std::filesystem::path& out) {
    Arguments args(argc, argv, "[--runs R (at least 5)] [--size WxH] [--out DIR]");
    PeerArgs a;
    a.out = out;
    a.runs = int(args.integer("--runs", a.runs, 5, 1000));
    if (const auto size = args.text("--size")) {
        const size_t x = size->find('x');
        if (x == std::string::npos) args.fail("--size " + *size + ": expected WxH");
        a.width = int(args.integerFrom("--size width", size->substr(0, x), 1, 16384));
        a.height = int(args.integerFrom("--size height", size->substr(x + 1), 1, 16384));
    }
    if (const auto out = args.text("--out")) a.out = *out;
    args.finish();
    return a;
}

/// The phantom's nine organs, as both sides of every peer benchmark get them.
struct PeerScene {
    ingest::PhantomOptions options;
    Dims dims{};
    Geometry geometry;
    double voxelMm = 0.0;
    std::vector<ingest::PhantomObject> objects;             ///< all of the phantom's
    std::vector<const ingest::PhantomObject*> sceneObjects;  ///< per entry, into objects
    std::vector<Mask> masks;
    std::vector<openvdb::MaskGrid::Ptr> grids;
    std::vector<glm::dvec3> colours;  ///< sRGB
    std::vector<std::vector<render::Quadric>> quadrics;
    std::vector<int64_t> voxels;
    std::shared_ptr<render::SourceField> field;  ///< the phantom's RGB
};

/// Builds the phantom and its entries' masks and ellipsoids. Throws cryoatlas::Error when the
/// phantom lacks an organ or a recipe cannot be read.
inline PeerScene makePeerScene() {
    PeerScene s;
    // The phantom, isotropic: 160 / 192 = 120 / 144 mm.
    s.options.size = {192, 192, 144};
    ingest::Phantom phantom = ingest::makePhantom(s.options);
    s.dims = phantom.labels.dims();
    s.geometry = phantom.labels.geometry();
    s.voxelMm = s.geometry.spacing.x;
    s.objects = ingest::phantomObjects(s.options.seed);
    const double z128 = 120.0 / 128.0, z144 = s.geometry.spacing.z;
    for (const Organ& organ : kOrgans) {
        const auto it = std::find_if(s.objects.begin(), s.objects.end(),
                                     [&](const auto& o) { return o.name == organ.name; });
        if (it == s.objects.end()) throw Error(std::string("phantom has no object ") + organ.name);
        Volume<uint8_t> bytes(phantom.labels.dims(), 0, s.geometry);
        for (int64_t i = 0; i < phantom.labels.size(); ++i)
            bytes.data()[i] = phantom.labels.data()[i] == it->label;
        Mask mask = Mask::fromBytes(bytes);
        segment::Recipe recipe = segment::readRecipe(
            std::string(CRYOATLAS_SOURCE_DIR) + "/examples/phantom/" + organ.name + ".recipe.json");
        std::vector<render::Quadric> qs;
        for (segment::RecipeStep& step : recipe.steps) {
            auto* classify = std::get_if<segment::ClassifyStep>(&step);
            if (!classify) continue;
            for (segment::ColourClassSpec& cls : classify->classes) {
                for (segment::Outline& o : cls.outlines)  // z outlines, rescaled to this grid
                    o.plane.index = std::clamp<int64_t>(
                        std::llround((double(o.plane.index) + 0.5) * z128 / z144 - 0.5), 0,
                        s.options.size[2] - 1);
                const auto fit =
                    segment::fitEllipsoid(segment::collectSamples(phantom.rgb, cls.outlines), cls.f);
                const segment::Ellipsoid& e = fit.ellipsoid;
                qs.push_back({e.centre(), e.inverseCovariance(), e.scale() * e.scale()});
            }
        }
        s.sceneObjects.push_back(&*it);
        s.grids.push_back(gridFromMask(mask));
        s.colours.push_back(organ.colour);
        s.quadrics.push_back(std::move(qs));
        s.voxels.push_back(mask.count());
        s.masks.push_back(std::move(mask));
    }
    s.field = render::SourceField::fromVolume("rgb", AnyVolume(std::move(phantom.rgb)));
    return s;
}

/// Our preparation: render::EntryGrid per entry from its MaskGrid, the artificial colour, the
/// default style's sources resolved. Threading as EntryGrid's.
inline std::vector<render::RenderEntry> ourEntries(const PeerScene& s) {
    std::vector<render::RenderEntry> es;
    for (size_t i = 0; i < s.grids.size(); ++i) {
        render::RenderEntry e;
        e.id = int(i + 1);
        e.name = s.sceneObjects[i]->name;
        e.version = 1;
        e.mask = std::make_shared<render::EntryGrid>(*s.grids[i], s.dims, s.geometry);
        e.ellipsoids = s.quadrics[i];
        e.surfaceField = s.field;
        e.textureField = s.field;
        e.style.texture = false;
        e.style.colour = s.colours[i];
        render::resolveSources(e);
        es.push_back(std::move(e));
    }
    return es;
}

/// Seconds that `slot = make()` takes; the slot's previous content is released first, outside
/// the clock, so that only the building is timed.
template <typename T, typename Make>
double timeBuild(T& slot, Make&& make) {
    slot = T{};
    const auto a = std::chrono::steady_clock::now();
    slot = make();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

/// holeRadius(t) for measureErrors: the pixels that two voxels span at depth t mm.
inline auto holeRadiusFor(const render::CameraSpec& camera, double voxelMm, int height) {
    const double tanHalf = std::tan(camera.fovYDeg * std::numbers::pi / 360.0);
    return [=](double t) {
        return std::max(1, int(std::ceil(2.0 * voxelMm * height / (2.0 * t * tanHalf))));
    };
}

}  // namespace cryoatlas::bench
