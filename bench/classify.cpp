// Colour classification throughput: direct evaluation of 1, 2, 4 and 8 ellipsoids beside the
// method's 256^3 bit table (same sets, same volume, masks compared equal), and beside this
// machine's memory read bandwidth measured in the same run (a threaded sum over a buffer larger
// than the caches), expressed as the bound in Gvoxel/s at 3 bytes per voxel. Also the
// interactive loop: refit from ~2000 samples and reclassify one 512 x 512 slice.
// The volume is the 512 x 512 x 250 phantom (seed 1, supersample 1); the ellipsoids are fitted
// (f = 3) to ~2000 voxels of each of its 8 largest objects, in decreasing size.
// Last, the thread scaling of direct evaluation (1 and 2 ellipsoids on 1 and 2 threads, whatever
// --threads says) beside the bound measured alternately on the same threads, with the goals.
// Figures are medians of --runs runs (default 7; at least 11 for the thread scaling).
//   bench_classify [--threads N] [--runs R] [--size X,Y,Z]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>
#include <optional>
#include <vector>

#include "atlas/core/parallel.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "ingest/phantom.h"
#include "ingest/slice_stack.h"
#include "segment/colour_classifier.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// One threaded read of all of `words` (a sum, in 8 MiB chunks on TBB's pool as limited now).
uint64_t readOnce(const std::vector<uint64_t>& words) {
    return parallelReduce<uint64_t>(
        0, int64_t(words.size()), int64_t(1) << 20, 0,
        [&](int64_t b, int64_t e) {
            // Four accumulators so the adds are not one dependent chain (the loop vectorises).
            uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
            int64_t i = b;
            for (; i + 4 <= e; i += 4) {
                s0 += words[size_t(i)];
                s1 += words[size_t(i + 1)];
                s2 += words[size_t(i + 2)];
                s3 += words[size_t(i + 3)];
            }
            for (; i < e; ++i) s0 += words[size_t(i)];
            return s0 + s1 + s2 + s3;
        },
        [](uint64_t a, uint64_t b) { return a + b; });
}

// Threaded read of `words` 64-bit words; returns the median bytes per second.
double readBandwidth(const std::vector<uint64_t>& words, int runs, uint64_t& sink) {
    const double t = bench::medianSeconds(runs, [&] { sink += readOnce(words); });
    return double(words.size()) * 8.0 / t;
}

// ~count voxels of label `label`, spread evenly over the volume.
std::vector<Rgb8> samplesOf(const ingest::Phantom& p, uint8_t label, int64_t total, int count) {
    std::vector<Rgb8> s;
    const int64_t step = std::max<int64_t>(1, total / count);
    int64_t seen = 0;
    for (int64_t i = 0; i < p.labels.size(); ++i)
        if (p.labels.data()[i] == label && seen++ % step == 0) s.push_back(p.rgb.data()[i]);
    return s;
}

// Direct (1, 2, 4, 8 ellipsoids of `all`) beside the table on one volume.
void printSuite(const Volume<Rgb8>& rgb, const EllipsoidSet& all, int runs, double bound) {
    const double voxels = double(rgb.size());
    std::printf("%-3s %10s %10s %10s %10s %10s %9s %11s %8s\n", "n", "direct", "table", "build",
                "table+bld", "direct/", "direct/", "direct/", "masks");
    std::printf("%-3s %10s %10s %10s %10s %10s %9s %11s %8s\n", "", "Gvox/s", "Gvox/s", "ms",
                "Gvox/s", "table", "tbl+bld", "bandwidth", "equal");
    for (size_t n : {1, 2, 4, 8}) {
        if (n > all.size()) break;
        EllipsoidSet set;
        set.ellipsoids.assign(all.ellipsoids.begin(), all.ellipsoids.begin() + std::ptrdiff_t(n));
        // Each timed run makes and drops its mask (as a recipe step would), the same way for both
        // paths; the masks are compared once afterwards.
        uint64_t sink = 0;
        const double tDirect = bench::medianSeconds(
            runs, [&] { sink ^= classify(rgb, set, ClassifyMethod::Direct).words()[0]; });
        const double tBuild = bench::medianSeconds(runs, [&] { ColourTable t(set); });
        const ColourTable lut(set);
        const double tTable =
            bench::medianSeconds(runs, [&] { sink ^= classify(rgb, lut).words()[0]; });
        const Mask direct = classify(rgb, set, ClassifyMethod::Direct), table = classify(rgb, lut);
        if (sink == 42) std::printf(" ");
        const double gd = voxels / tDirect / 1e9, gt = voxels / tTable / 1e9;
        const double gtb = voxels / (tTable + tBuild) / 1e9;
        std::printf(
            "%-3zu %10.2f %10.2f %10.2f %10.2f %10.2f %9.2f %10.0f%% %8s   (%.1f%% inside)\n", n,
            gd, gt, tBuild * 1e3, gtb, gd / gt, gd / gtb, 100.0 * gd / bound,
            direct.sameBits(table) ? "yes" : "NO", 100.0 * double(direct.count()) / voxels);
    }
}

// The goals for direct evaluation of 1 and 2 ellipsoids on 1 and 2 threads: at least 50%
// of the read-bandwidth bound, and 2 threads at least 1.8 times 1 thread. Each timed
// classification alternates with a timed read of the 1 GiB buffer on the same threads, so the
// figure and its bound see the same machine load; both are medians of `runs`. Beside the 2-thread
// scaling goes the scaling of the bound itself: where 2 threads reach their bound, no kernel
// scales further than that.
void printThreadScaling(const Volume<Rgb8>& rgb, const EllipsoidSet& all,
                        const std::vector<uint64_t>& big, int runs) {
    constexpr double kGoalOfBound = 0.5, kGoalScaling = 1.8;
    const double voxels = double(rgb.size());
    std::printf(
        "thread scaling, direct (%s kernel), median of %d runs each, every classification run "
        "alternating with a 1 GiB read on the same threads (the bound: GB/s / 3 B per voxel)\n",
        std::string(detail::directKernelName(detail::bestDirectKernel())).c_str(), runs);
    std::printf("%-3s %7s %9s %9s %9s %-18s %8s %-14s %s\n", "n", "threads", "Gvox/s", "bound",
                "of bound", "goal >= 50%", "2t / 1t", "goal >= 1.8x", "bound 2t / 1t");
    uint64_t sink = 0;
    for (size_t n : {1, 2}) {
        if (n > all.size()) break;
        EllipsoidSet set;
        set.ellipsoids.assign(all.ellipsoids.begin(), all.ellipsoids.begin() + std::ptrdiff_t(n));
        double oneThread = 0.0, oneThreadBound = 0.0;
        for (int threads : {1, 2}) {
            ThreadLimit limit(threads);
            const int actual = ThreadLimit::current();
            const auto [tClassify, tRead] = bench::medianSecondsAlternating(
                runs, [&] { sink ^= classify(rgb, set, ClassifyMethod::Direct).words()[0]; },
                [&] { sink += readOnce(big); });
            const double g = voxels / tClassify / 1e9;
            const double bound = double(big.size()) * 8.0 / tRead / 3.0 / 1e9;
            char goal[32], ratio[16] = "", ratioGoal[16] = "", boundRatio[16] = "";
            std::snprintf(goal, sizeof(goal), "%s", g >= kGoalOfBound * bound ? "met" : "MISSED");
            if (threads == 1) {
                oneThread = g;
                oneThreadBound = bound;
            } else {
                std::snprintf(boundRatio, sizeof(boundRatio), "%.2fx", bound / oneThreadBound);
                std::snprintf(ratio, sizeof(ratio), "%.2fx", g / oneThread);
                std::snprintf(ratioGoal, sizeof(ratioGoal), "%s",
                              g >= kGoalScaling * oneThread ? "met" : "MISSED");
            }
            std::printf("%-3zu %7d %9.2f %9.2f %8.0f%% %-18s %8s %-14s %s\n", n, actual, g, bound,
                        100.0 * g / bound, goal, ratio, ratioGoal, boundRatio);
        }
    }
    if (sink == 42) std::printf(" ");
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--threads N] [--runs R] [--size X,Y,Z]");
    const int threads = int(args.integer("--threads", 0, 0, 1024));
    const int runs = int(args.integer("--runs", 7, 1, 1000));
    Dims size{512, 512, 250};
    if (const auto s = args.text("--size");
        s && (!bench::parseSize(s->c_str(), size.data()) || size[0] < 16 || size[1] < 16 || size[2] < 1))
        args.fail("--size " + *s + ": expected X,Y,Z, at least 16,16,1");
    args.finish();
    // The suites run under --threads; the thread-scaling section sets its own limits after.
    std::optional<ThreadLimit> limit;
    limit.emplace(threads);
    const int nthreads = ThreadLimit::current();

    double t0 = now();
    ingest::PhantomOptions po;
    po.size = size;
    po.supersample = 1;
    const ingest::Phantom phantom = ingest::makePhantom(po);
    const Volume<Rgb8>& rgb = phantom.rgb;
    const double voxels = double(rgb.size());
    std::printf(
        "colour classification, %s phantom (%.0f Mvoxel, %.0f MB), median of %d runs, "
        "%d thread(s), direct kernel %s; phantom built in %.1f s\n",
        formatDims(rgb.dims()).c_str(), voxels / 1e6, voxels * 3 / 1e6, runs, nthreads,
        std::string(detail::directKernelName(detail::bestDirectKernel())).c_str(), now() - t0);

    // Memory read bandwidth: a 1 GiB buffer (past every cache), and a buffer the size of the
    // volume (which a large L3 may partly hold).
    uint64_t sink = 0;
    std::vector<uint64_t> big(size_t(1) << 27);
    std::iota(big.begin(), big.end(), uint64_t(0));
    const double bw = readBandwidth(big, runs, sink);
    std::vector<uint64_t> same(size_t(voxels * 3 / 8));
    std::iota(same.begin(), same.end(), uint64_t(0));
    const double bwSame = readBandwidth(same, runs, sink);
    same = {};
    const double bound = bw / 3.0 / 1e9;
    std::printf(
        "memory read bandwidth: %.1f GB/s (1 GiB buffer) -> bound %.2f Gvoxel/s at 3 B/voxel;"
        " %.1f GB/s on a volume-sized buffer -> %.2f Gvoxel/s\n",
        bw / 1e9, bound, bwSame / 1e9, bwSame / 3e9);

    // Ellipsoids fitted to the 8 largest objects.
    std::map<int, int64_t> counts;
    for (int64_t i = 0; i < phantom.labels.size(); ++i) ++counts[phantom.labels.data()[i]];
    std::vector<std::pair<int64_t, int>> bySize;
    for (auto [label, n] : counts)
        if (label != 0) bySize.push_back({n, label});
    std::sort(bySize.rbegin(), bySize.rend());
    EllipsoidSet all;
    std::vector<Rgb8> interactiveSamples;
    for (size_t k = 0; k < bySize.size() && all.size() < 8; ++k) {
        const auto s = samplesOf(phantom, uint8_t(bySize[k].second), bySize[k].first, 2000);
        if (s.size() < 50) continue;
        if (interactiveSamples.empty()) interactiveSamples = s;
        all.ellipsoids.push_back(fitEllipsoid(s, 3.0).ellipsoid);
    }

    printSuite(rgb, all, runs, bound);

    // The other kernels for one ellipsoid, for reference.
    {
        EllipsoidSet one{{all.ellipsoids[0]}};
        for (auto k : detail::supportedDirectKernels()) {
            const double t =
                bench::medianSeconds(runs, [&] { detail::classifyDirect(rgb, one, k); });
            std::printf("  direct kernel %-8s 1 ellipsoid: %.2f Gvoxel/s\n",
                        std::string(detail::directKernelName(k)).c_str(), voxels / t / 1e9);
        }
    }

    // Real colours: the Visible Human Female slice (2048 x 1216), stacked to a volume of about the
    // same size, classified with the same ellipsoids (the phantom's tissue colours were measured on
    // this kind of slice). The table meets far more distinct colours here.
    if (auto data = bench::realDataDir();
        data && std::filesystem::exists(*data / "vhf-slice" / "avf1432a.png")) {
        const AnyVolume any = ingest::readSliceStack({*data / "vhf-slice" / "avf1432a.png"});
        if (const auto* slice = std::get_if<Volume<Rgb8>>(&any)) {
            const int64_t nz = std::max<int64_t>(1, rgb.size() / slice->size());
            Volume<Rgb8> real({slice->dim(0), slice->dim(1), nz});
            for (int64_t z = 0; z < nz; ++z)
                std::copy(slice->data(), slice->data() + slice->size(), real.slice(z));
            std::printf("real colours: VHF slice avf1432a stacked to %s, same ellipsoids\n",
                        formatDims(real.dims()).c_str());
            printSuite(real, all, runs, bound);
        }
    } else {
        std::printf("real colours: skipped: no real data (vhf-slice)\n");
    }

    // The interactive loop: refit from the samples, reclassify the middle slice.
    const int64_t z = rgb.dim(2) / 2;
    const VoxelBox slice{{0, 0, z}, {rgb.dim(0), rgb.dim(1), z + 1}};
    int64_t inside = 0;
    const double tLoop = bench::medianSeconds(std::max(runs, 21), [&] {
        const EllipsoidFit fit = fitEllipsoid(interactiveSamples, 3.0);
        inside = classify(rgb, EllipsoidSet{{fit.ellipsoid}}, ClassifyMethod::Auto, slice).count();
    });
    const double tFit =
        bench::medianSeconds(std::max(runs, 21), [&] { fitEllipsoid(interactiveSamples, 3.0); });
    std::printf(
        "interactive: refit %zu samples + reclassify one %ldx%ld slice: %.2f ms (fit %.2f ms;"
        " goal <= 50 ms; %ld voxels inside)\n",
        interactiveSamples.size(), rgb.dim(0), rgb.dim(1), tLoop * 1e3, tFit * 1e3, inside);

    limit.reset();
    printThreadScaling(rgb, all, big, std::max(runs, 11));
    if (sink == 42) std::printf(" ");
    return 0;
}
