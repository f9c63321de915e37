// Fill between slices: interpolateSlices on a 512 x 512 x 200 mask (0.33 x 0.33 x 1 mm, the
// Visible Human male's grid) rebuilt from 40 key slices along z, one every 5 mm, as a curator
// outlines an organ. The shape is elongated and organ-like: an ellipse whose semi-axes, centre
// and orientation vary smoothly along z (a tapering, drifting, twisting tube), drawn on
// z = 0, 5, ..., 195 (z = 196..199, past the last key, stay empty). Timed with 1 and 2 TBB
// threads, median of 5 runs each, beside the goal of 1 s on 2 cores. There is no peer in the
// same run: ITK's MorphologicalContourInterpolator (the tool a curator would compare with) is a
// remote module that Debian's ITK 5.2 does not ship, so the figure is set against the goal, and
// the Dice against the whole shape shows that the result is the intended one.
//   bench_slice_interpolation [--runs R]
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "atlas/core/parallel.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "segment/slice_interpolation.h"

using namespace cryoatlas;

namespace {

constexpr int64_t kNx = 512, kNy = 512, kNz = 200, kStep = 5;
constexpr double kGoalSeconds = 1.0;

// The organ on slice z: inside the ellipse of semi-axes (a, b) rotated by `angle` about the
// centre (cx, cy), all in voxels.
bool insideOrgan(int64_t x, int64_t y, int64_t z) {
    const double t = double(z) / double(kNz - 1);
    const double a = 70.0 + 110.0 * std::sin(M_PI * (0.1 + 0.8 * t));
    const double b = 40.0 + 45.0 * std::sin(M_PI * (0.15 + 0.7 * t));
    const double cx = 256.0 + 60.0 * std::sin(2.0 * M_PI * t);
    const double cy = 250.0 + 35.0 * std::cos(1.5 * M_PI * t);
    const double angle = 0.9 * t - 0.3;
    const double dx = double(x) - cx, dy = double(y) - cy;
    const double u = dx * std::cos(angle) + dy * std::sin(angle);
    const double v = -dx * std::sin(angle) + dy * std::cos(angle);
    return (u * u) / (a * a) + (v * v) / (b * b) <= 1.0;
}

double dice(const Mask& a, const Mask& b) {
    int64_t both = 0;
    for (int64_t i = 0; i < a.wordCount(); ++i) both += std::popcount(a.words()[i] & b.words()[i]);
    return 2.0 * double(both) / double(a.count() + b.count());
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--runs R]");
    const int runs = int(args.integer("--runs", 5, 1, 1000));
    args.finish();

    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    Mask whole({kNx, kNy, kNz}, g), keys({kNx, kNy, kNz}, g);
    parallelFor(0, kNz, 1, [&](int64_t z) {
        for (int64_t y = 0; y < kNy; ++y)
            for (int64_t x = 0; x < kNx; ++x)
                if (insideOrgan(x, y, z)) {
                    whole.set(x, y, z, true);
                    if (z % kStep == 0) keys.set(x, y, z, true);
                }
    });
    const int64_t keyCount = (kNz + kStep - 1) / kStep;
    std::printf(
        "interpolateSlices along z: %lldx%lldx%lld mask, 0.33 x 0.33 x 1 mm, %lld key slices "
        "(every %lld), %.1f%% of the volume in the organ; median of %d runs\n",
        (long long)kNx, (long long)kNy, (long long)kNz, (long long)keyCount, (long long)kStep,
        100.0 * double(whole.count()) / double(voxelCount(whole.dims())), runs);

    Mask result;
    double single = 0.0;
    for (const int threads : {1, 2}) {
        ThreadLimit limit(threads);
        const double s =
            bench::medianSeconds(runs, [&] { result = segment::interpolateSlices(keys, 2); });
        if (threads == 1) single = s;
        std::printf("  %d thread(s): %7.1f ms, %.2f ns per voxel; goal <= %.0f ms on 2 cores: %s",
                    threads, 1e3 * s, 1e9 * s / double(voxelCount(keys.dims())), 1e3 * kGoalSeconds,
                    s <= kGoalSeconds ? "met" : "MISSED");
        if (threads == 2)
            std::printf(" (%.2fx the goal's speed; %.2fx over 1 thread)", kGoalSeconds / s,
                        single / s);
        std::printf("\n");
    }
    std::printf(
        "  Dice of the interpolated mask against the whole organ: %.4f (%lld voxels vs %lld)\n",
        dice(result, whole), (long long)result.count(), (long long)whole.count());
    return 0;
}
