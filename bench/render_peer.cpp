// Renderer against a peer: our surface ray caster (render/ray_caster.h) beside OpenVDB's
// tools::LevelSetRayIntersector, on the same scene, camera, rays and shading, in the same run.
//
// Data (bench/render_peer_scene.h, shared with bench_render_mesh_peer): the phantom at
// 192x192x144 voxels, 0.8333 mm on every axis (the peer's intersector and topologyToLevelSet
// refuse non-uniform voxels); nine organs that are not nested in one another, each with its exact
// label mask as a MaskGrid (the atlas's stored form, so not part of either side's preparation)
// and its example recipe's colour ellipsoids refitted on this phantom.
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
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/RayIntersector.h>
#include <openvdb/tools/TopologyToLevelSet.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "bench_support.h"
#include "render/camera.h"
#include "render/ray_caster.h"
#include "render/shading.h"
#include "render_peer_scene.h"

using namespace cryoatlas;
namespace fs = std::filesystem;
using namespace cryoatlas::bench;

namespace {

using Intersector = openvdb::tools::LevelSetRayIntersector<openvdb::FloatGrid>;
using VdbRay = Intersector::RayType;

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
    Frame f = blankFrame(w, h);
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
                storeHit(f, size_t(y) * w + x, ray, best, bestEntry,
                         {bestNormal.x(), bestNormal.y(), bestNormal.z()}, peer[bestEntry].albedo,
                         light);
            }
    });
    return f;
}

}  // namespace

int main(int argc, char** argv) {
    const bench::PeerArgs args = bench::parsePeerArgs(
        argc, argv, fs::temp_directory_path() / "cryoatlas_bench_render_peer");
    const int runs = args.runs, width = args.width, height = args.height;
    const fs::path out = args.out;
    initializeOpenVdb();
    const bench::PeerScene ps = bench::makePeerScene();
    const ingest::PhantomOptions& options = ps.options;
    const double voxelMm = ps.voxelMm;
    const auto& objects = ps.objects;
    const auto& sceneObjects = ps.sceneObjects;
    const auto& grids = ps.grids;
    const auto& colours = ps.colours;

    // (a) Preparation.
    std::vector<render::RenderEntry> entries;
    std::vector<PeerEntry> peer;
    std::vector<double> oursTimes, peerTimes;
    for (int r = 0; r <= runs; ++r) {  // run 0 warms up
        const double to = bench::timeBuild(entries, [&] { return bench::ourEntries(ps); });
        const double tp = bench::timeBuild(peer, [&] { return preparePeer(grids, colours); });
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
    const auto holeRadius = bench::holeRadiusFor(scene.camera, voxelMm, height);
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
    for (int64_t v : ps.voxels) maskVoxels += v;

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
    printPixelCounts(eo, ep);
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
        writeErrorCsv(csv, eo, ep);
    }
    writePng(oursFrame, out / "render_peer_ours.png");
    writePng(peerFrame, out / "render_peer_peer.png");
    std::printf("wrote %s, render_peer_ours.png and render_peer_peer.png there\n",
                (out / "render_peer.csv").c_str());
    return 0;
}
