// Renderer against the mesh route (issue 14): what a user would do instead of ray casting the
// volume: mesh each mask as `cryoatlas export` does, then trace the triangles with Embree 3.
//
// Data, camera, rays and truth: bench/render_peer_scene.h, as bench_render_peer has them (the
// phantom at 192x192x144 with 0.8333 mm voxels, nine organs with their exact label masks,
// 1024x1024, 1 ray per pixel through each pixel's centre, Camera::ray(x + 0.5, y + 0.5)).
//   - Ours: render::EntryGrid per entry from its MaskGrid, then renderScene (threaded, default
//     quality: refined, 2 steps per voxel; default surface and normal sources, printed).
//   - The mesh route, per entry: interop::meshFromMask with export's defaults (1 Gaussian
//     smoothing pass, volumeToMesh at the iso-value that keeps the mask's voxel count, threaded)
//     and interop::vertexNormals (the area-weighted normals the glTF export writes): "mesh
//     extraction". Then one Embree device (made once, outside the clock, like OpenVDB's
//     initialisation), one scene with one triangle geometry per entry (geomID = entry index,
//     vertex and index buffers copied in) and rtcCommitScene with the defaults (medium build
//     quality, static scene): "BVH build", the buffers' copy included. Then one rtcIntersect1 per
//     pixel (single rays, no packets), rows threaded with TBB in chunks of 4 like renderScene's;
//     tnear is the camera's near plane as for ours.
//   - Shading: the same artificial colour per entry and render::shadePhong headlight on both. The
//     mesh's normal is the vertex normals interpolated with the hit's barycentrics (u, v); a
//     diagnostic row shows the geometric (facet) normal instead.
//   - Threads: both sides run under one tbb::global_control of 2 threads, Embree's BVH build
//     included (Debian builds Embree on TBB).
// Figures: each run prepares both sides from nothing and renders one frame (the time to first
// image is the preparation plus that frame; the frame's error is measured on the last run's);
// then frames alone, ours and the mesh route alternating, so that a shared machine's load falls
// on both alike; medians over --runs (>= 5), after one warm-up run. Goals: time to first image
// ours <= 1/5 of the mesh route's; frame ours <= 2x Embree's; every error ours lower.
// Writes DIR/render_mesh_peer.csv and DIR/render_mesh_peer_{ours,peer}.png.
//   bench_render_mesh_peer [--runs R] [--size WxH] [--out DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <embree3/rtcore.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "bench_support.h"
#include "interop/mesh.h"
#include "render/camera.h"
#include "render/ray_caster.h"
#include "render_peer_scene.h"

using namespace cryoatlas;
using namespace cryoatlas::bench;
namespace fs = std::filesystem;

namespace {

constexpr int kThreads = 2;

/// One entry's surface as the export makes it, with the glTF export's vertex normals.
struct MeshEntry {
    interop::TriangleMesh mesh;
    std::vector<glm::vec3> normals;
    glm::dvec3 albedo{0.0};  // linear
};

std::vector<MeshEntry> extractMeshes(const PeerScene& s) {
    std::vector<MeshEntry> out(s.masks.size());
    for (size_t i = 0; i < s.masks.size(); ++i) {
        out[i].mesh = interop::meshFromMask(s.masks[i], interop::MeshOptions{});
        out[i].normals = interop::vertexNormals(out[i].mesh);
        out[i].albedo = decodeSrgb(s.colours[i]);
    }
    return out;
}

/// An Embree scene, released with its owner.
class EmbreeScene {
public:
    EmbreeScene() = default;
    explicit EmbreeScene(RTCScene scene) : mScene(scene) {}
    EmbreeScene(EmbreeScene&& o) noexcept : mScene(std::exchange(o.mScene, nullptr)) {}
    EmbreeScene& operator=(EmbreeScene&& o) noexcept {
        if (this != &o) {
            if (mScene) rtcReleaseScene(mScene);
            mScene = std::exchange(o.mScene, nullptr);
        }
        return *this;
    }
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
    ~EmbreeScene() {
        if (mScene) rtcReleaseScene(mScene);
    }
    RTCScene get() const { return mScene; }

private:
    RTCScene mScene = nullptr;
};

/// The BVH build: one triangle geometry per mesh (geomID = its index), then rtcCommitScene.
/// commitSeconds gets the commit's own time.
EmbreeScene buildScene(RTCDevice device, const std::vector<MeshEntry>& meshes,
                       double& commitSeconds) {
    RTCScene scene = rtcNewScene(device);
    for (size_t i = 0; i < meshes.size(); ++i) {
        const interop::TriangleMesh& m = meshes[i].mesh;
        RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.points.size()));
        for (size_t k = 0; k < m.points.size(); ++k)
            for (int a = 0; a < 3; ++a) v[3 * k + size_t(a)] = m.points[k][a];
        auto* t = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(unsigned), m.triangles.size()));
        for (size_t k = 0; k < m.triangles.size(); ++k)
            for (size_t a = 0; a < 3; ++a) t[3 * k + a] = m.triangles[k][a];
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(scene, g, unsigned(i));
        rtcReleaseGeometry(g);
    }
    const auto a = std::chrono::steady_clock::now();
    rtcCommitScene(scene);
    commitSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    return EmbreeScene(scene);
}

/// The mesh route's frame: rtcIntersect1 per pixel-centre ray, shaded like ours with the
/// interpolated vertex normal (or the geometric one).
Frame renderEmbree(const std::vector<MeshEntry>& meshes, const EmbreeScene& scene,
                   const render::Camera& camera, const render::Light& light, int w, int h,
                   bool interpolated) {
    Frame f = blankFrame(w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& r) {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        for (int y = r.begin(); y < r.end(); ++y)
            for (int x = 0; x < w; ++x) {
                const render::Ray ray = camera.ray(x + 0.5, y + 0.5);
                RTCRayHit rh{};
                rh.ray.org_x = float(ray.origin.x);
                rh.ray.org_y = float(ray.origin.y);
                rh.ray.org_z = float(ray.origin.z);
                rh.ray.dir_x = float(ray.dir.x);
                rh.ray.dir_y = float(ray.dir.y);
                rh.ray.dir_z = float(ray.dir.z);
                rh.ray.tnear = float(ray.tMin);
                rh.ray.tfar = std::numeric_limits<float>::infinity();
                rh.ray.mask = ~0u;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene.get(), &context, &rh);
                if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
                const MeshEntry& e = meshes[rh.hit.geomID];
                glm::dvec3 n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
                if (interpolated) {
                    const auto& tri = e.mesh.triangles[rh.hit.primID];
                    const double u = rh.hit.u, v = rh.hit.v;
                    n = (1.0 - u - v) * glm::dvec3(e.normals[tri[0]]) +
                        u * glm::dvec3(e.normals[tri[1]]) + v * glm::dvec3(e.normals[tri[2]]);
                }
                storeHit(f, size_t(y) * w + x, ray, rh.ray.tfar, rh.hit.geomID, n, e.albedo,
                         light);
            }
    });
    return f;
}

double secondsOf(const std::function<void()>& fn) { return medianSeconds(1, fn); }

}  // namespace

int main(int argc, char** argv) {
    const PeerArgs args = parsePeerArgs(
        argc, argv, fs::temp_directory_path() / "cryoatlas_bench_render_mesh_peer");
    const int runs = args.runs, width = args.width, height = args.height;
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, kThreads);
    initializeOpenVdb();
    const PeerScene ps = makePeerScene();

    RTCDevice device = rtcNewDevice(nullptr);
    if (!device) {
        std::fprintf(stderr, "Embree: rtcNewDevice failed (error %d)\n",
                     int(rtcGetDeviceError(nullptr)));
        return 1;
    }
    rtcSetDeviceErrorFunction(
        device,
        [](void*, RTCError code, const char* message) {
            std::fprintf(stderr, "Embree error %d: %s\n", int(code), message ? message : "");
        },
        nullptr);

    render::Scene scene;
    scene.image.width = width;
    scene.image.height = height;

    // Time to first image: each run prepares both sides from nothing and renders one frame.
    std::vector<render::RenderEntry> entries;
    std::vector<MeshEntry> meshes;
    EmbreeScene bvh;
    std::optional<render::RenderResult> ours;
    Frame oursFrame, peerFrame;
    std::vector<double> oursPrep, oursFirst, oursTtfi, meshT, bvhT, commitT, peerFirst, peerTtfi;
    for (int r = 0; r <= runs; ++r) {  // run 0 warms up
        const double prep = timeBuild(entries, [&] { return ourEntries(ps); });
        const double first = secondsOf([&] { ours.emplace(render::renderScene(scene, entries)); });
        const render::Camera camera(scene.camera, render::entriesBounds(entries), width, height);
        if (glm::length(ours->camera.eye() - camera.eye()) > 1e-9) {
            std::fprintf(stderr, "renderScene placed its camera elsewhere than render::Camera\n");
            return 1;
        }
        double commit = 0.0;
        const double mesh = timeBuild(meshes, [&] { return extractMeshes(ps); });
        const double build = timeBuild(bvh, [&] { return buildScene(device, meshes, commit); });
        const double pFirst = secondsOf([&] {
            peerFrame = renderEmbree(meshes, bvh, camera, scene.light, width, height, true);
        });
        if (r == 0) continue;
        oursPrep.push_back(prep);
        oursFirst.push_back(first);
        oursTtfi.push_back(prep + first);
        meshT.push_back(mesh);
        bvhT.push_back(build);
        commitT.push_back(commit);
        peerFirst.push_back(pFirst);
        peerTtfi.push_back(mesh + build + pFirst);
    }
    oursFrame = fromRender(ours->image);
    const render::Camera camera(scene.camera, render::entriesBounds(entries), width, height);
    const Frame facetFrame =
        renderEmbree(meshes, bvh, camera, scene.light, width, height, false);

    // Frames alone, alternating; CPU time (all threads) beside wall time.
    std::vector<double> oursFrames, peerFrames, facetFrames, oursCpu, peerCpu;
    for (int r = 0; r < runs; ++r) {
        double c = cpuSeconds();
        oursFrames.push_back(secondsOf([&] { (void)render::renderScene(scene, entries); }));
        oursCpu.push_back(cpuSeconds() - c);
        c = cpuSeconds();
        peerFrames.push_back(secondsOf([&] {
            (void)renderEmbree(meshes, bvh, camera, scene.light, width, height, true);
        }));
        peerCpu.push_back(cpuSeconds() - c);
        facetFrames.push_back(secondsOf([&] {
            (void)renderEmbree(meshes, bvh, camera, scene.light, width, height, false);
        }));
    }

    // Errors against the analytic phantom.
    const Truth truth = groundTruth(ps.objects, ps.sceneObjects, camera, width, height);
    const auto holeRadius = holeRadiusFor(scene.camera, ps.voxelMm, height);
    const Errors eo = measureErrors(oursFrame, truth, ps.voxelMm, holeRadius);
    const Errors ep = measureErrors(peerFrame, truth, ps.voxelMm, holeRadius);
    const Errors ef = measureErrors(facetFrame, truth, ps.voxelMm, holeRadius);

    int64_t triangles = 0, vertices = 0, maskVoxels = 0, leaves = 0;
    for (const MeshEntry& m : meshes) {
        triangles += int64_t(m.mesh.triangles.size());
        vertices += int64_t(m.mesh.points.size());
    }
    for (int64_t v : ps.voxels) maskVoxels += v;
    for (const auto& e : entries) leaves += e.mask->leafCount();

    std::printf(
        "render against the mesh route (OpenVDB volumeToMesh as export, Embree %d.%d.%d): "
        "phantom %lldx%lldx%lld, %.4f mm isotropic voxels, %zu entries (%lld mask voxels), "
        "%dx%d, 1 ray per pixel, anterior perspective 30 deg\n",
        RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH,
        static_cast<long long>(ps.options.size[0]), static_cast<long long>(ps.options.size[1]),
        static_cast<long long>(ps.options.size[2]), ps.voxelMm, entries.size(),
        static_cast<long long>(maskVoxels), width, height);
    std::printf(
        "ours: EntryGrid (%lld leaves), refined, 2 steps per voxel, %s surface, %s normal; "
        "mesh route: meshFromMask (smoothing 1), %lld triangles, %lld vertices; one triangle "
        "geometry per entry, rtcCommitScene defaults; rtcIntersect1 per ray; interpolated vertex "
        "normals\n",
        static_cast<long long>(leaves), render::surfaceSourceName(entries.front().surface),
        render::normalSourceName(entries.front().normal), static_cast<long long>(triangles),
        static_cast<long long>(vertices));
    std::printf("shading: same colour per entry and Phong headlight; medians of %d runs, %d threads"
                " (ratio: ours / peer)\n\n",
                runs, kThreads);

    std::printf("%-36s %12s %12s %10s %s\n", "figure", "ours", "peer", "ratio", "goal");
    const auto row = [](const char* name, double a, double b, const char* goal, bool met) {
        std::printf("%-36s %12.4f %12.4f %10.3f %s%s\n", name, a, b, b != 0.0 ? a / b : 0.0, goal,
                    !*goal ? "" : met ? " (met)" : " (**missed**)");
    };
    const auto info = [](const char* name, double b) {
        std::printf("%-36s %12s %12.4f\n", name, "-", b);
    };
    const double oP = 1e3 * median(oursPrep), pP = 1e3 * (median(meshT) + median(bvhT));
    row("preparation ms", oP, pP, "", true);
    info("  mesh extraction ms", 1e3 * median(meshT));
    info("  BVH build ms (buffers + commit)", 1e3 * median(bvhT));
    info("  of which rtcCommitScene ms", 1e3 * median(commitT));
    const double oT = 1e3 * median(oursTtfi), pT = 1e3 * median(peerTtfi);
    row("time to first image ms", oT, pT, "<= 0.2", oT <= 0.2 * pT);
    row("  first frame ms", 1e3 * median(oursFirst), 1e3 * median(peerFirst), "", true);
    const double oF = 1e3 * median(oursFrames), pF = 1e3 * median(peerFrames);
    row("frame ms", oF, pF, "<= 2", oF <= 2.0 * pF);
    row("frame CPU ms, all threads", 1e3 * median(oursCpu), 1e3 * median(peerCpu), "", true);
    const auto err = [&](const char* name, double a, double b) { row(name, a, b, "< 1", a < b); };
    err("mean depth error, voxels", eo.meanDepthVox, ep.meanDepthVox);
    err("p95 depth error, voxels", eo.p95DepthVox, ep.p95DepthVox);
    row("mean signed depth error, voxels", eo.signedDepthVox, ep.signedDepthVox, "", true);
    row("max depth error, voxels", eo.maxDepthVox, ep.maxDepthVox, "", true);
    err("mean normal error, degrees", eo.meanNormalDeg, ep.meanNormalDeg);
    row("p95 normal error, degrees", eo.p95NormalDeg, ep.p95NormalDeg, "", true);
    err("wrong-object fraction", eo.wrongFraction, ep.wrongFraction);
    printPixelCounts(eo, ep);
    std::printf("\n%-44s %9s %9s %9s %9s %9s %9s %7s\n", "diagnostic", "ms/frame", "depth",
                "signed", "p95", "normal", "wrong", "holes");
    const auto diag = [](const char* name, double seconds, const Errors& e) {
        std::printf("%-44s %9.1f %9.4f %9.4f %9.4f %9.3f %9.4f %7lld\n", name, 1e3 * seconds,
                    e.meanDepthVox, e.signedDepthVox, e.p95DepthVox, e.meanNormalDeg,
                    e.wrongFraction, static_cast<long long>(e.holes));
    };
    diag("ours (the default)", median(oursFrames), eo);
    diag("mesh route, interpolated vertex normals", median(peerFrames), ep);
    diag("mesh route, geometric normals", median(facetFrames), ef);
    std::printf("\nmean |ours - peer| linear RGB %.4f\n", imageDifference(oursFrame, peerFrame));

    fs::create_directories(args.out);
    {
        std::ofstream csv(args.out / "render_mesh_peer.csv");
        csv << "figure,ours,peer\n";
        csv << "preparation_s," << oP / 1e3 << "," << pP / 1e3 << "\n";
        csv << "mesh_extraction_s,," << median(meshT) << "\n";
        csv << "bvh_build_s,," << median(bvhT) << "\n";
        csv << "time_to_first_image_s," << oT / 1e3 << "," << pT / 1e3 << "\n";
        csv << "frame_s," << oF / 1e3 << "," << pF / 1e3 << "\n";
        writeErrorCsv(csv, eo, ep);
    }
    writePng(oursFrame, args.out / "render_mesh_peer_ours.png");
    writePng(peerFrame, args.out / "render_mesh_peer_peer.png");
    std::printf("wrote %s, render_mesh_peer_ours.png and render_mesh_peer_peer.png there\n",
                (args.out / "render_mesh_peer.csv").c_str());
    bvh = EmbreeScene();
    rtcReleaseDevice(device);
    return 0;
}
