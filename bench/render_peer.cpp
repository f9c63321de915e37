// Renderer against a peer: our surface ray caster (render/ray_caster.h) beside OpenVDB's
// tools::LevelSetRayIntersector, on the same scene, camera, rays and shading, in the same run.
//
// Data: the phantom built in memory at 192x192x144 voxels (its 160x160x120 mm field of view then
// has 0.8333 mm voxels on every axis, which the peer needs: its intersector and
// topologyToLevelSet refuse non-uniform voxels). The scene holds nine organs that are not nested
// in one another: liver, stomach, heart, both kidneys, aorta, vertebra, both back muscles.
//   - Masks: the exact phantom labels of each organ (Phantom::labels == its label, so a nested
//     object such as the medulla or the marrow is a cavity inside it), as MaskGrids (gridFromMask,
//     the atlas's stored form, so not part of either side's preparation).
//   - Our colour ellipsoids: each organ's example recipe (examples/phantom/<organ>.recipe.json)
//     refitted on this phantom: the samples inside its outlines (collectSamples), with the recipe's
//     f (fitEllipsoid). The outlines were drawn on the default 128-slice phantom; x and y are the
//     same 192-voxel grid here, and slice z maps to the slice at the same world z (rounded).
//     The recipes' morphology and components are not run: the masks are the labels themselves.
//   - The peer: tools::topologyToLevelSet(mask) with its documented defaults (half width 3
//     voxels, 1 closing step, no dilation, no smoothing), and one
//     tools::LevelSetRayIntersector<FloatGrid> per entry with its defaults (LinearSearchImpl with
//     0 extra iterations, HDDA from the root's child level, iso value 0).
//   - Camera: render::Camera, anterior perspective view (30 degrees vertical), framed on the
//     entries' bounds as renderScene frames it; 1024x1024, 1 ray per pixel through each pixel's
//     centre. Both sides trace exactly Camera::ray(x + 0.5, y + 0.5).
//   - Shading: both sides use the same artificial colour per entry (no texture) and the same
//     Phong headlight (render::Light defaults: ambient 0.25, diffuse 0.75, specular 0.2,
//     shininess 24) on the sRGB-decoded colour, with the normal turned towards the viewer. Ours
//     takes its surface and normal from whatever resolveSources makes of the default style
//     (printed), the peer from its level set (intersectsWS's hit and gradient normal).
//   - The peer's traversal gets what ours does: per ray the entries are visited nearest box first,
//     each only up to the nearest hit so far (the ray's t1), and rows are threaded with TBB in
//     chunks of 4 like renderScene's; each chunk copies the intersectors, as their header asks.
// Figures, medians over --runs repetitions (>= 5):
//   (a) preparation: ours = render::EntryGrid for every entry from its MaskGrid (plus
//       resolveSources); peer = topologyToLevelSet per entry plus constructing the intersectors.
//       Goal: ours >= 50x faster.
//   (b) frame: renderScene (threaded, default quality: refined, 2 steps per voxel) against the
//       peer's frame. Goal: ours >= 4x faster.
//   (c) error against the analytic phantom (ingest::phantomObjects, firstHit and normal, nearest
//       over the scene's objects), per pixel: mean and 95th percentile depth error in voxels
//       (0.8333 mm) and mean normal error in degrees over the pixels where both the truth and the
//       renderer hit the same object; the wrong-object fraction over the pixels where either hits
//       (split into missed, extra and other object); holes: misses where the truth shows one
//       object over every pixel within two voxels' projected width (a miss that is no silhouette
//       effect). Goal: ours no worse.
// Ours and the peer alternate run by run, so that a shared machine's changing load falls on
// both alike. Diagnostics, ours only, timed in the same rotation: the same scene with each other
// explicit choice of surface (ellipsoid crossing or mask 0.5 crossing) and normal (colour or
// mask gradients), showing what each source costs and buys.
// Writes DIR/render_peer.csv (one row per figure) and DIR/render_peer_{ours,peer}.png.
//   bench_render_peer [--runs R] [--size WxH] [--out DIR]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/RayIntersector.h>
#include <openvdb/tools/TopologyToLevelSet.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "bench_support.h"
#include "ingest/phantom.h"
#include "render/camera.h"
#include "render/entry_grid.h"
#include "render/image_output.h"
#include "render/ray_caster.h"
#include "render/shading.h"
#include "render/render_entry.h"
#include "render/source_field.h"
#include "segment/ellipsoid.h"
#include "segment/recipe.h"
#include "segment/samples.h"

using namespace cryoatlas;
namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Intersector = openvdb::tools::LevelSetRayIntersector<openvdb::FloatGrid>;
using VdbRay = Intersector::RayType;

struct Organ {
    const char* name;
    glm::dvec3 colour;  // sRGB
};

const Organ kOrgans[] = {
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

Frame fromRender(const render::RenderImage& img) {
    return {img.width, img.height, img.depth, img.normal, img.rgb, img.id};
}

/// CPU seconds used by the process so far, all threads.
double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}



glm::dvec3 decodeSrgb(const glm::dvec3& c) {
    return {render::srgbToLinear(std::clamp(c.r, 0.0, 1.0)),
            render::srgbToLinear(std::clamp(c.g, 0.0, 1.0)),
            render::srgbToLinear(std::clamp(c.b, 0.0, 1.0))};
}

/// Entry and exit of the ray through an axis-aligned box; false when it misses.
bool slab(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi,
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

struct PeerEntry {
    openvdb::FloatGrid::Ptr levelSet;
    std::unique_ptr<Intersector> intersector;
    glm::dvec3 worldLo{0.0}, worldHi{0.0};  // the level set's active box, world mm
    glm::dvec3 albedo{0.0};                 // linear
};

/// The peer's preparation: level sets and intersectors for every mask.
std::vector<PeerEntry> preparePeer(const std::vector<openvdb::MaskGrid::Ptr>& grids,
                                   const std::vector<glm::dvec3>& colours) {
    std::vector<PeerEntry> out(grids.size());
    for (size_t i = 0; i < grids.size(); ++i) {
        out[i].levelSet = openvdb::tools::topologyToLevelSet(*grids[i]);
        out[i].intersector = std::make_unique<Intersector>(*out[i].levelSet);
        out[i].albedo = decodeSrgb(colours[i]);
    }
    return out;
}

/// World boxes of the level sets' active voxels (for the per-ray nearest-first order; not part of
/// the timed preparation, like ours, whose boxes come with the EntryGrid).
void peerBoxes(std::vector<PeerEntry>& peer) {
    for (PeerEntry& e : peer) {
        const openvdb::CoordBBox b = e.levelSet->evalActiveVoxelBoundingBox();
        glm::dvec3 lo(kInf), hi(-kInf);
        for (int c = 0; c < 8; ++c) {
            const openvdb::Vec3d ijk((c & 1) ? b.max().x() + 1.0 : b.min().x() - 1.0,
                                     (c & 2) ? b.max().y() + 1.0 : b.min().y() - 1.0,
                                     (c & 4) ? b.max().z() + 1.0 : b.min().z() - 1.0);
            const openvdb::Vec3d w = e.levelSet->indexToWorld(ijk);
            lo = glm::min(lo, glm::dvec3(w.x(), w.y(), w.z()));
            hi = glm::max(hi, glm::dvec3(w.x(), w.y(), w.z()));
        }
        e.worldLo = lo;
        e.worldHi = hi;
    }
}

/// The peer's frame: per pixel the nearest intersectsWS over the entries, shaded like ours.
Frame renderPeer(const std::vector<PeerEntry>& peer, const render::Camera& camera,
                 const render::Light& light, int w, int h) {
    Frame f;
    f.width = w;
    f.height = h;
    f.depth.assign(size_t(w) * h, 0.0f);
    f.id.assign(size_t(w) * h, 0u);
    f.normal.assign(size_t(w) * h * 3, 0.0f);
    f.rgb.assign(size_t(w) * h * 3, 0.0f);
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& r) {
        std::vector<Intersector> local;
        local.reserve(peer.size());
        for (const PeerEntry& e : peer) local.push_back(*e.intersector);
        std::vector<std::pair<double, size_t>> order;
        for (int y = r.begin(); y < r.end(); ++y)
            for (int x = 0; x < w; ++x) {
                const render::Ray ray = camera.ray(x + 0.5, y + 0.5);
                order.clear();
                for (size_t i = 0; i < peer.size(); ++i) {
                    double t0, t1;
                    if (slab(ray.origin, ray.dir, peer[i].worldLo, peer[i].worldHi, t0, t1))
                        order.emplace_back(t0, i);
                }
                std::sort(order.begin(), order.end());
                double best = kInf;
                size_t bestEntry = 0;
                openvdb::Vec3d bestNormal(0.0);
                const openvdb::Vec3d eye(ray.origin.x, ray.origin.y, ray.origin.z);
                const openvdb::Vec3d dir(ray.dir.x, ray.dir.y, ray.dir.z);
                for (const auto& [tEnter, i] : order) {
                    if (tEnter > best) break;
                    const VdbRay wRay(
                        eye, dir, openvdb::math::Delta<double>::value(),
                        std::isfinite(best) ? best : std::numeric_limits<double>::max());
                    openvdb::Vec3d xyz, n;
                    double t;
                    if (local[i].intersectsWS(wRay, xyz, n, t) && t < best) {
                        best = t;
                        bestEntry = i;
                        bestNormal = n;
                    }
                }
                if (!std::isfinite(best)) continue;
                const size_t p = size_t(y) * w + x;
                glm::dvec3 n(bestNormal.x(), bestNormal.y(), bestNormal.z());
                const double len = glm::length(n);
                n = len > 1e-12 && std::isfinite(len) ? n / len : -ray.dir;
                if (glm::dot(n, ray.dir) > 0.0) n = -n;
                const glm::dvec3 c = render::shadePhong(light, peer[bestEntry].albedo, n, ray.dir);
                f.depth[p] = float(best);
                f.id[p] = uint32_t(bestEntry + 1);
                for (int k = 0; k < 3; ++k) {
                    f.normal[3 * p + k] = float(n[k]);
                    f.rgb[3 * p + k] = float(c[k]);
                }
            }
    });
    return f;
}

/// The analytic truth per pixel: nearest surface over the scene's objects.
struct Truth {
    std::vector<double> depth;       // mm, 0 = none
    std::vector<uint32_t> id;        // entry id
    std::vector<glm::dvec3> normal;  // facing the viewer
    int64_t overpainted = 0;         // hits whose point just inside belongs to another label
};

Truth groundTruth(const std::vector<ingest::PhantomObject>& all,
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

double imageDifference(const Frame& a, const Frame& b) {
    double s = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) s += std::abs(double(a.rgb[i]) - double(b.rgb[i]));
    return a.rgb.empty() ? 0.0 : s / double(a.rgb.size());
}

void writePng(const Frame& f, const fs::path& file) {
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

}  // namespace

int main(int argc, char** argv) {
    int runs = 5, width = 1024, height = 1024;
    fs::path out = fs::temp_directory_path() / "cryoatlas_bench_render_peer";
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--runs")) runs = std::max(5, std::atoi(argv[i + 1]));
        if (!std::strcmp(argv[i], "--size") &&
            (std::sscanf(argv[i + 1], "%dx%d", &width, &height) != 2 || width < 1 || height < 1)) {
            std::fprintf(stderr, "--size: expected WxH, got %s\n", argv[i + 1]);
            return 2;
        }
        if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    }
    initializeOpenVdb();

    // The phantom, isotropic: 160 / 192 = 120 / 144 mm.
    ingest::PhantomOptions options;
    options.size = {192, 192, 144};
    ingest::Phantom phantom = ingest::makePhantom(options);
    const Geometry geometry = phantom.labels.geometry();
    const double voxelMm = geometry.spacing.x;
    const auto objects = ingest::phantomObjects(options.seed);
    const double z128 = 120.0 / 128.0, z144 = geometry.spacing.z;

    // Per organ: the label mask as a MaskGrid, and the recipe's ellipsoids refitted here.
    std::vector<const ingest::PhantomObject*> sceneObjects;
    std::vector<openvdb::MaskGrid::Ptr> grids;
    std::vector<glm::dvec3> colours;
    std::vector<std::vector<render::Quadric>> quadrics;
    std::vector<int64_t> voxels;
    for (const Organ& organ : kOrgans) {
        const auto it = std::find_if(objects.begin(), objects.end(),
                                     [&](const auto& o) { return o.name == organ.name; });
        if (it == objects.end()) {
            std::fprintf(stderr, "phantom has no object %s\n", organ.name);
            return 1;
        }
        Volume<uint8_t> bytes(phantom.labels.dims(), 0, geometry);
        for (int64_t i = 0; i < phantom.labels.size(); ++i)
            bytes.data()[i] = phantom.labels.data()[i] == it->label;
        const Mask mask = Mask::fromBytes(bytes);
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
                        options.size[2] - 1);
                const auto fit =
                    segment::fitEllipsoid(segment::collectSamples(phantom.rgb, cls.outlines), cls.f);
                const segment::Ellipsoid& e = fit.ellipsoid;
                qs.push_back({e.centre(), e.inverseCovariance(), e.scale() * e.scale()});
            }
        }
        sceneObjects.push_back(&*it);
        grids.push_back(gridFromMask(mask));
        colours.push_back(organ.colour);
        quadrics.push_back(std::move(qs));
        voxels.push_back(mask.count());
    }
    const auto field = render::SourceField::fromVolume("rgb", AnyVolume(std::move(phantom.rgb)));

    // (a) Preparation.
    std::vector<render::RenderEntry> entries;
    const auto prepareOurs = [&] {
        std::vector<render::RenderEntry> es;
        for (size_t i = 0; i < grids.size(); ++i) {
            render::RenderEntry e;
            e.id = int(i + 1);
            e.name = sceneObjects[i]->name;
            e.version = 1;
            e.mask =
                std::make_shared<render::EntryGrid>(*grids[i], phantom.labels.dims(), geometry);
            e.ellipsoids = quadrics[i];
            e.surfaceField = field;
            e.textureField = field;
            e.style.texture = false;
            e.style.colour = colours[i];
            render::resolveSources(e);
            es.push_back(std::move(e));
        }
        return es;
    };
    // Only the building is timed: the previous run's result is released outside the clock.
    std::vector<PeerEntry> peer;
    std::vector<double> oursTimes, peerTimes;
    for (int r = 0; r <= runs; ++r) {  // run 0 warms up
        entries.clear();
        auto a = std::chrono::steady_clock::now();
        entries = prepareOurs();
        const double to =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
        peer.clear();
        a = std::chrono::steady_clock::now();
        peer = preparePeer(grids, colours);
        const double tp =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
        if (r > 0) {
            oursTimes.push_back(to);
            peerTimes.push_back(tp);
        }
    }
    const double oursPrep = bench::median(oursTimes), peerPrep = bench::median(peerTimes);
    peerBoxes(peer);

    // (b) Frames: the first of each is also the one measured for error.
    render::Scene scene;
    scene.image.width = width;
    scene.image.height = height;
    const render::Camera camera(scene.camera, render::entriesBounds(entries), width, height);
    render::RenderResult ours = render::renderScene(scene, entries);
    if (glm::length(ours.camera.eye() - camera.eye()) > 1e-9) {
        std::fprintf(stderr, "renderScene placed its camera elsewhere than render::Camera\n");
        return 1;
    }
    const Frame oursFrame = fromRender(ours.image);
    const Frame peerFrame = renderPeer(peer, camera, scene.light, width, height);

    // Diagnostics, ours only: the same scene with each explicit choice of surface and normal
    // source that the default does not already make.
    struct Variant {
        std::string name;
        std::vector<render::RenderEntry> entries;
        Frame frame;
        std::vector<double> times;
    };
    std::vector<Variant> variants;
    const std::pair<render::SurfaceSource, render::NormalSource> choices[] = {
        {render::SurfaceSource::Ellipsoids, render::NormalSource::Colour},
        {render::SurfaceSource::Ellipsoids, render::NormalSource::Mask},
        {render::SurfaceSource::Mask, render::NormalSource::Mask},
    };
    for (const auto& [surface, normal] : choices) {
        if (surface == entries.front().surface && normal == entries.front().normal) continue;
        Variant v;
        v.name = std::string("ours, ") + render::surfaceSourceName(surface) + " surface, " + render::normalSourceName(normal) +
                 " normal";
        v.entries = entries;
        for (render::RenderEntry& e : v.entries) {
            e.style.surface = surface;
            e.style.normal = normal;
            render::resolveSources(e);
        }
        v.frame = fromRender(render::renderScene(scene, v.entries).image);
        variants.push_back(std::move(v));
    }

    // Run by run in turn, so that a shared machine's changing load falls on every side alike.
    // CPU time (all threads) beside wall time: on a loaded machine it shows the work itself.
    std::vector<double> oursFrames, peerFrames, oursCpu, peerCpu;
    for (int r = 0; r < runs; ++r) {
        double c = cpuSeconds();
        oursFrames.push_back(
            bench::medianSeconds(1, [&] { ours = render::renderScene(scene, entries); }));
        oursCpu.push_back(cpuSeconds() - c);
        c = cpuSeconds();
        peerFrames.push_back(bench::medianSeconds(
            1, [&] { (void)renderPeer(peer, camera, scene.light, width, height); }));
        peerCpu.push_back(cpuSeconds() - c);
        for (Variant& v : variants)
            v.times.push_back(
                bench::medianSeconds(1, [&] { (void)render::renderScene(scene, v.entries); }));
    }
    const double oursFrameS = bench::median(oursFrames), peerFrameS = bench::median(peerFrames);
    const double oursCpuS = bench::median(oursCpu), peerCpuS = bench::median(peerCpu);

    // (c) Error against the analytic phantom.
    const Truth truth = groundTruth(objects, sceneObjects, camera, width, height);
    const double tanHalf = std::tan(scene.camera.fovYDeg * std::numbers::pi / 360.0);
    const auto holeRadius = [&](double t) {
        return std::max(1, int(std::ceil(2.0 * voxelMm * height / (2.0 * t * tanHalf))));
    };
    const Errors eo = measureErrors(oursFrame, truth, voxelMm, holeRadius);
    const Errors ep = measureErrors(peerFrame, truth, voxelMm, holeRadius);

    int64_t leaves = 0, lsVoxels = 0, ourBytes = 0, lsBytes = 0;
    for (const auto& e : entries) {
        leaves += e.mask->leafCount();
        ourBytes += e.mask->memoryBytes();
    }
    for (const auto& p : peer) {
        lsVoxels += int64_t(p.levelSet->activeVoxelCount());
        lsBytes += int64_t(p.levelSet->memUsage());
    }
    int64_t maskVoxels = 0;
    for (int64_t v : voxels) maskVoxels += v;

    std::printf(
        "render against OpenVDB LevelSetRayIntersector: phantom %lldx%lldx%lld, %.4f mm "
        "isotropic voxels, %zu entries (%lld mask voxels), %dx%d, 1 ray per pixel, "
        "anterior perspective 30 deg\n",
        static_cast<long long>(options.size[0]), static_cast<long long>(options.size[1]),
        static_cast<long long>(options.size[2]), voxelMm, entries.size(),
        static_cast<long long>(maskVoxels), width, height);
    std::printf(
        "ours: EntryGrid (%lld leaves, %.1f MiB), refined, 2 steps per voxel, default sources "
        "(%s surface, %s normal); peer: topologyToLevelSet(half width 3, closing 1, dilation 0, "
        "smoothing 0), %lld level-set voxels, %.1f MiB; LinearSearchImpl, iso 0\n",
        static_cast<long long>(leaves), double(ourBytes) / 1048576.0,
        render::surfaceSourceName(entries.front().surface), render::normalSourceName(entries.front().normal),
        static_cast<long long>(lsVoxels), double(lsBytes) / 1048576.0);
    std::printf(
        "shading: the same artificial colour per entry and Phong headlight on both; "
        "medians of %d runs, %d threads\n\n",
        runs, tbb::this_task_arena::max_concurrency());

    std::printf("%-34s %12s %12s %10s %s\n", "figure", "ours", "peer", "ratio", "goal");
    const auto row = [](const char* name, double a, double b, double ratio, const char* goal) {
        std::printf("%-34s %12.4f %12.4f %10.2f %s\n", name, a, b, ratio, goal);
    };
    row("preparation ms", 1e3 * oursPrep, 1e3 * peerPrep, peerPrep / oursPrep,
        peerPrep / oursPrep >= 50.0 ? "peer/ours >= 50: met" : "peer/ours >= 50: NOT met");
    row("frame ms", 1e3 * oursFrameS, 1e3 * peerFrameS, peerFrameS / oursFrameS,
        peerFrameS / oursFrameS >= 4.0 ? "peer/ours >= 4: met" : "peer/ours >= 4: NOT met");
    row("frame CPU ms, all threads", 1e3 * oursCpuS, 1e3 * peerCpuS, peerCpuS / oursCpuS, "");
    const auto errRow = [&](const char* name, double a, double b) {
        row(name, a, b, b > 0 ? a / b : 0.0,
            a <= b ? "ours/peer <= 1: met" : "ours/peer <= 1: NOT met");
    };
    errRow("mean depth error, voxels", eo.meanDepthVox, ep.meanDepthVox);
    row("mean signed depth error, voxels", eo.signedDepthVox, ep.signedDepthVox,
        ep.signedDepthVox != 0 ? eo.signedDepthVox / ep.signedDepthVox : 0.0,
        "(> 0: behind the true surface)");
    errRow("p95 depth error, voxels", eo.p95DepthVox, ep.p95DepthVox);
    row("max depth error, voxels", eo.maxDepthVox, ep.maxDepthVox,
        ep.maxDepthVox > 0 ? eo.maxDepthVox / ep.maxDepthVox : 0.0, "");
    errRow("mean normal error, degrees", eo.meanNormalDeg, ep.meanNormalDeg);
    row("p95 normal error, degrees", eo.p95NormalDeg, ep.p95NormalDeg,
        ep.p95NormalDeg > 0 ? eo.p95NormalDeg / ep.p95NormalDeg : 0.0, "");
    errRow("wrong-object fraction", eo.wrongFraction, ep.wrongFraction);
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
    std::printf("\n%-44s %9s %9s %9s %9s %9s %9s %7s\n", "diagnostic (ours only)", "ms/frame",
                "depth", "signed", "p95", "normal", "wrong", "holes");
    const auto diag = [](const char* name, double seconds, const Errors& e) {
        std::printf("%-44s %9.1f %9.4f %9.4f %9.4f %9.3f %9.4f %7lld\n", name, 1e3 * seconds,
                    e.meanDepthVox, e.signedDepthVox, e.p95DepthVox, e.meanNormalDeg,
                    e.wrongFraction, static_cast<long long>(e.holes));
    };
    diag("ours (the default)", oursFrameS, eo);
    for (const Variant& v : variants)
        diag(v.name.c_str(), bench::median(v.times),
             measureErrors(v.frame, truth, voxelMm, holeRadius));
    diag("peer", peerFrameS, ep);

    std::printf(
        "\nours: %lld samples, refined by colour %lld, by mask %lld; truth hits painted "
        "by another label: %lld; mean |ours - peer| linear RGB %.4f\n",
        static_cast<long long>(ours.stats.samples),
        static_cast<long long>(ours.stats.refinedByColour),
        static_cast<long long>(ours.stats.refinedByMask), static_cast<long long>(truth.overpainted),
        imageDifference(oursFrame, peerFrame));

    fs::create_directories(out);
    {
        std::ofstream csv(out / "render_peer.csv");
        csv << "figure,ours,peer\n";
        csv << "preparation_s," << oursPrep << "," << peerPrep << "\n";
        csv << "frame_s," << oursFrameS << "," << peerFrameS << "\n";
        csv << "frame_cpu_s," << oursCpuS << "," << peerCpuS << "\n";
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
    writePng(oursFrame, out / "render_peer_ours.png");
    writePng(peerFrame, out / "render_peer_peer.png");
    std::printf("wrote %s, render_peer_ours.png and render_peer_peer.png there\n",
                (out / "render_peer.csv").c_str());
    return 0;
}
