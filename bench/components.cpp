// Connected components: our run-based labelling beside OpenVDB's tools::segmentActiveVoxels on
// the same mask as a MaskGrid, results compared equal as partitions. segmentActiveVoxels joins
// face neighbours only (tools/LevelSetUtil.h: nodeMaskSegmentation, ConnectNodeMaskSegments), so
// the comparison is at 6-connectivity; our 18 and 26 figures are printed beside it.
// Two masks:
//   - realistic: a thresholded two-octave smooth value-noise field on 512^3, about 30% foreground
//     in organ-like blobs (the morphology benchmark's mask);
//   - random binary 384^3 at 50%, the case cc3d quotes (about 60 MVx/s single-threaded, 26-conn).
//     segmentActiveVoxels builds one grid per component, and white noise has hundreds of
//     thousands of components, so OpenVDB runs on a 96^3 crop of it only (ours on both).
// "runs" is labelComponentRuns: the run-length labelling, a full partition with raster-order ids
// (what selection uses; the like of OpenVDB's per-component grids). "labels" is labelComponents:
// the same plus the dense uint32 label volume, 4 bytes a voxel to allocate, zero and write.
// The dense-to-MaskGrid conversion is timed and printed separately. Medians of R runs (default
// 3 for OpenVDB, 5 for ours). MVx/s counts all voxels of the volume, as cc3d does.
// Where ITK is found, itk::ConnectedComponentImageFilter (1 thread, FullyConnected off and on)
// runs on the blob and random masks as a second peer, its labelling checked against ours as a
// partition. The closing table sets ours (1 and 2 threads) and ITK beside cc3d 3.x's
// connected_components3d: fixed figures from issue 14, measured with cc3d on this machine kind
// (not run here; no cc3d code is in the project), with the issue's goal of >= 2x cc3d at 1 thread
// for the dense labels and for the runs.
//   bench_components [--size N] [--random-size N] [--runs R]
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetUtil.h>

#include "atlas/core/parallel.h"
#include "bench_masks.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "segment/components.h"
#ifdef CRYOATLAS_HAVE_ITK
#include "itk_peer.h"
#endif

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using namespace cryoatlas::bench;

double seconds(const std::chrono::steady_clock::time_point& a) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

Mask randomMask(int64_t n, double density, uint64_t seed) {
    Mask m({n, n, n});
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution on(density);
    for (int64_t z = 0; z < n; ++z)
        for (int64_t y = 0; y < n; ++y) {
            uint64_t* row = m.row(y, z);
            for (int64_t x = 0; x < n; ++x)
                if (on(rng)) row[x >> 6] |= uint64_t(1) << (x & 63);
        }
    return m;
}

Mask crop(const Mask& m, int64_t n) {
    Mask out({n, n, n});
    for (int64_t z = 0; z < n; ++z)
        for (int64_t y = 0; y < n; ++y)
            for (int64_t x = 0; x < n; ++x)
                if (m.get(x, y, z)) out.set(x, y, z, true);
    return out;
}

template <typename Fn>
double timeMedian(int runs, Fn&& fn) {
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
        const auto a = std::chrono::steady_clock::now();
        fn(r);
        t.push_back(seconds(a));
    }
    return median(t);
}

// True when the OpenVDB segments are exactly our components: each segment's voxels carry one
// label of ours, no label is used twice, and the counts agree.
bool samePartition(const std::vector<openvdb::MaskGrid::Ptr>& segments, const ComponentLabels& l) {
    if (int64_t(segments.size()) != l.count) return false;
    std::vector<uint8_t> used(size_t(l.count) + 1, 0);
    for (const auto& segment : segments) {
        uint32_t label = 0;
        int64_t n = 0;
        for (auto it = segment->cbeginValueOn(); it; ++it) {
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            for (auto c = box.begin(); c; ++c) {
                const openvdb::Coord p = *c;
                if (!l.labels.contains(p.x(), p.y(), p.z())) return false;
                const uint32_t v = l.labels(p.x(), p.y(), p.z());
                if (v == 0 || (n > 0 && v != label)) return false;
                label = v;
                ++n;
            }
        }
        if (n == 0 || used[label] || l.sizes[label - 1] != n) return false;
        used[label] = 1;
    }
    return true;
}

struct Figures {
    double labels = 0, runs = 0;
};

Figures timeOurs(const Mask& m, Connectivity c, int runs) {
    Figures f;
    f.labels = timeMedian(runs, [&](int) { const ComponentLabels l = labelComponents(m, c); });
    f.runs = timeMedian(runs, [&](int) { const ComponentRuns r = labelComponentRuns(m, c); });
    return f;
}

double mvx(const Mask& m, double s) { return double(voxelCount(m.dims())) / s / 1e6; }

// Our figures by (threads, connectivity).
using FigureTable = std::map<std::pair<int, int>, Figures>;

// Ours at the given connectivities and 1/2 threads into `table`, and OpenVDB (6, same threads)
// when `withPeer`; false when a partition differs from OpenVDB's.
bool compare(const char* title, const Mask& m, int runs, bool withPeer,
             const std::vector<Connectivity>& connectivities, FigureTable& table) {
    std::printf("\n%s: %s, %.1f%% foreground\n", title, formatDims(m.dims()).c_str(),
                100.0 * double(m.count()) / double(voxelCount(m.dims())));
    openvdb::MaskGrid::Ptr grid;
    if (withPeer) {
        const double tc = timeMedian(runs, [&](int) { grid = toGrid(m); });
        std::printf("  dense mask -> MaskGrid conversion: %.1f ms (not in the OpenVDB figures)\n",
                    1e3 * tc);
    }
    bool equal = true;
    for (int threads : {1, 2}) {
        ThreadLimit limit(threads);
        for (Connectivity c : connectivities) {
            const Figures f = timeOurs(m, c, runs);
            table[{threads, int(c)}] = f;
            const int64_t count = int64_t(componentSizes(m, c).size());
            std::printf(
                "  %d thr %2d-conn  ours runs %8.1f ms (%6.0f MVx/s) | labels %8.1f ms "
                "(%6.0f MVx/s) | %lld components",
                ThreadLimit::current(), int(c), 1e3 * f.runs, mvx(m, f.runs), 1e3 * f.labels,
                mvx(m, f.labels), (long long)count);
            if (withPeer && c == Connectivity::Face6) {
                const int peerRuns = std::max(1, std::min(runs, 3));
                std::vector<openvdb::MaskGrid::Ptr> segments;
                const double tv = timeMedian(peerRuns, [&](int) {
                    segments.clear();
                    openvdb::tools::segmentActiveVoxels(*grid, segments);
                });
                const bool same = samePartition(segments, labelComponents(m, c));
                equal = equal && same;
                std::printf(
                    "\n                openvdb segmentActiveVoxels %8.1f ms (%6.1f MVx/s) | "
                    "ratio runs %6.1fx, labels %6.1fx | partitions equal %s",
                    1e3 * tv, mvx(m, tv), tv / f.runs, tv / f.labels, same ? "yes" : "NO");
            }
            std::printf("\n");
        }
    }
    return equal;
}

// ITK's ConnectedComponentImageFilter at 1 thread, 6 and 26 connectivity: median ms by
// connectivity (none without ITK); `agree` false when a labelling differs from ours.
std::map<int, double> timeItk(const char* title, const Mask& m, int runs, bool& agree) {
    std::map<int, double> ms;
#ifdef CRYOATLAS_HAVE_ITK
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
    const ItkMask::Pointer image = toItk(m);
    for (Connectivity c : {Connectivity::Face6, Connectivity::Full26}) {
        ItkComponents::Pointer last;
        ms[int(c)] = 1e3 * timeMedian(runs, [&](int) {
                         last = nullptr;  // frees the previous labels in the timing, as ours do
                         last = itkComponents(image, c == Connectivity::Full26, 1);
                     });
        const ComponentLabels ours = labelComponents(m, c);
        const bool same = int64_t(last->GetObjectCount()) == ours.count &&
                          bench::samePartition(ours.labels.data(),
                                               last->GetOutput()->GetBufferPointer(),
                                               ours.labels.size());
        agree = agree && same;
        std::printf("  itk ConnectedComponentImageFilter, %s, %2d-conn, 1 thr: %8.1f ms "
                    "(%6.1f MVx/s) | partition equal to ours %s\n",
                    title, int(c), ms[int(c)], mvx(m, ms[int(c)] / 1e3), same ? "yes" : "NO");
    }
#else
    (void)title, (void)m, (void)runs, (void)agree;
#endif
    return ms;
}

// One row of the closing table: a mask at a connectivity, ours against cc3d's fixed figure.
void goalRow(const char* mask, Connectivity c, double cc3dMs, const FigureTable& ours,
             const std::map<int, double>& itk, bool& allMet) {
    const Figures one = ours.at({1, int(c)}), two = ours.at({2, int(c)});
    const double labels = 1e3 * one.labels, runs = 1e3 * one.runs, goal = cc3dMs / 2;
    const bool labelsMet = labels <= goal, runsMet = runs <= goal;
    allMet = allMet && labelsMet && runsMet;
    char itkText[32] = "   n/a";
    if (const auto it = itk.find(int(c)); it != itk.end())
        std::snprintf(itkText, sizeof itkText, "%6.0f", it->second);
    std::printf(
        "  %-12s %2d | %5.0f | %s | %6.0f %6.0f | %6.0f %6.0f | %4.1fx, <= %4.0f ms %s | %4.1fx, "
        "<= %4.0f ms %s\n",
        mask, int(c), cc3dMs, itkText, labels, 1e3 * two.labels, runs, 1e3 * two.runs,
        cc3dMs / labels, goal, labelsMet ? "(met)" : "(**missed**)", cc3dMs / runs, goal,
        runsMet ? "(met)" : "(**missed**)");
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--size N] [--random-size N] [--runs R]");
    const int64_t n = args.integer("--size", 512, 16, 4096);
    const int64_t nRandom = args.integer("--random-size", 384, 16, 4096);
    const int runs = int(args.integer("--runs", 5, 1, 1000));
    args.finish();
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
    openvdb::initialize();
    std::printf("connected components, medians of %d runs (OpenVDB and ITK: up to 3)\n", runs);
    const std::vector<Connectivity> all{Connectivity::Face6, Connectivity::FaceEdge18,
                                        Connectivity::Full26};
    const std::vector<Connectivity> faceAndFull{Connectivity::Face6, Connectivity::Full26};
    const int peerRuns = std::max(1, std::min(runs, 3));
    FigureTable blobFigures, noiseFigures, cropFigures;
    const Mask blobs = blobMask(n, 0.30, 0, 1);
    bool equal = compare("smooth-noise blobs", blobs, runs, true, all, blobFigures);
    // White noise is slow for every labeller (a run per 4 voxels, unpredictable merges): fewer
    // runs.
    const Mask noise = randomMask(nRandom, 0.5, 2);
    compare("random binary (cc3d's case)", noise, std::min(runs, 3), false, faceAndFull,
            noiseFigures);
    equal =
        compare("random binary, 96^3 crop for OpenVDB", crop(noise, std::min<int64_t>(96, nRandom)),
                std::min(runs, 3), true, faceAndFull, cropFigures) &&
        equal;
    std::printf("\ngoal: >= 20x OpenVDB; partitions %s\n", equal ? "all equal" : "DIFFER");

    std::printf("\nITK 5.2 (the second peer):\n");
    bool itkAgrees = true;
    const auto itkBlobs = timeItk("blobs", blobs, peerRuns, itkAgrees);
    const auto itkNoise = timeItk("random", noise, peerRuns, itkAgrees);
    if (itkBlobs.empty()) std::printf("  not built here (ITK 5.2 not found)\n");

    // Issue 14's cc3d figures: one per mask, the goal applies at 6 and 26 connectivity alike.
    const bool issueSizes = n == 512 && nRandom == 384;
    std::printf(
        "\nissue 14 goals, 1 thread: ours >= 2x cc3d 3.x connected_components3d (dense uint32 "
        "labels). cc3d's figures are the issue's, measured with cc3d 3.x on this machine kind "
        "(blobs 512^3, random 384^3), not run here%s. ms, medians:\n",
        issueSizes ? "" : "; THE SIZES HERE DIFFER, so the comparison does not hold");
    std::printf(
        "  mask       conn |  cc3d |    itk | labels 1t   2t |   runs 1t   2t | labels vs cc3d"
        "               | runs vs cc3d\n");
    bool allMet = true;
    for (Connectivity c : faceAndFull) goalRow("blobs", c, 279, blobFigures, itkBlobs, allMet);
    for (Connectivity c : faceAndFull) goalRow("random 50%", c, 1014, noiseFigures, itkNoise, allMet);
    std::printf("  goals %s; ITK's partitions %s\n", allMet ? "all met" : "NOT all met",
                itkAgrees ? "equal ours" : "DIFFER");
    return equal && itkAgrees ? 0 : 1;
}
