// Morphology: our bit-packed erode/dilate beside OpenVDB's tools::dilateActiveValues and
// erodeActiveValues on the same mask as a MaskGrid, same neighbourhood (NN_FACE = 6,
// NN_FACE_EDGE = 18, NN_FACE_EDGE_VERTEX = 26), one iteration / radius 1, results compared equal.
// The mask is realistic: a thresholded two-octave smooth value-noise field on 512^3, about 30%
// foreground in organ-like blobs, kept 2 voxels away from the border (where a dense mask's hard
// border and OpenVDB's unbounded grid would differ). OpenVDB runs on MaskTree with IGNORE_TILES,
// its fastest path (direct MaskTree morphology); the copy of the input tree that every in-place
// OpenVDB run needs is made outside the timed part, and the dense-to-MaskGrid conversion is
// timed and printed separately (the grid is the peer's native format). Medians of 5 runs.
//   bench_morphology [--size N] [--runs R]
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>

#include "atlas/core/parallel.h"
#include "bench_masks.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "segment/morphology.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using namespace cryoatlas::bench;

// MaskGrid to a dense mask of `dims`; false if any active voxel lies outside.
bool fromGrid(openvdb::MaskGrid& grid, Mask& out) {
    if (grid.tree().hasActiveTiles()) grid.tree().voxelizeActiveTiles();
    bool inside = true;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
        const openvdb::Coord o = leaf->origin();
        const auto& mask = leaf->getValueMask();
        for (int i = 0; i < 8; ++i)
            for (uint64_t w = mask.getWord<uint64_t>(i); w; w &= w - 1) {
                const int b = std::countr_zero(w);
                const int64_t x = o.x() + i, y = o.y() + (b >> 3), z = o.z() + (b & 7);
                if (!out.contains(x, y, z))
                    inside = false;
                else
                    out.set(x, y, z, true);
            }
    }
    return inside;
}

double seconds(const std::chrono::steady_clock::time_point& a) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--size N] [--runs R]");
    const int64_t n = args.integer("--size", 512, 16, 4096);
    const int runs = int(args.integer("--runs", 5, 1, 1000));
    args.finish();
    openvdb::initialize();
    const auto t0 = std::chrono::steady_clock::now();
    const Mask mask = blobMask(n, 0.30, 2, 1);
    std::printf(
        "morphology on a %lld^3 smooth-noise blob mask: %.1f%% foreground (made in %.2f s),"
        " median of %d runs\n",
        (long long)n, 100.0 * double(mask.count()) / double(voxelCount(mask.dims())), seconds(t0),
        runs);

    openvdb::MaskGrid::Ptr grid;
    {
        std::vector<double> t;
        for (int r = 0; r < runs; ++r) {
            const auto a = std::chrono::steady_clock::now();
            grid = toGrid(mask);
            t.push_back(seconds(a));
        }
        std::printf(
            "dense mask -> MaskGrid conversion (%zu leaves), %d threads: %.1f ms "
            "(not in the OpenVDB figures)\n",
            size_t(grid->tree().leafCount()), ThreadLimit::current(), 1e3 * median(t));
    }

    struct Case {
        const char* name;
        openvdb::tools::NearestNeighbors nn;
        ElementShape shape;
    };
    const Case cases[] = {
        {"6 (NN_FACE)", openvdb::tools::NN_FACE, ElementShape::Face6},
        {"18 (NN_FACE_EDGE)", openvdb::tools::NN_FACE_EDGE, ElementShape::FaceEdge18},
        {"26 (NN_FACE_EDGE_VERTEX)", openvdb::tools::NN_FACE_EDGE_VERTEX, ElementShape::Full26}};
    bool allEqual = true;
    for (int threads : {1, 2}) {
        ThreadLimit limit(threads);
        std::printf("\n%d thread(s)\n", ThreadLimit::current());
        for (bool dilate : {true, false})
            for (const Case& c : cases) {
                const StructuringElement e{c.shape, 1.0, RadiusUnit::Voxels};
                Mask ours;
                std::vector<double> tOurs, tVdb;
                for (int r = 0; r < runs; ++r) {
                    const auto a = std::chrono::steady_clock::now();
                    Mask m = dilate ? dilateMask(mask, e) : erodeMask(mask, e);
                    tOurs.push_back(seconds(a));
                    if (r + 1 == runs) ours = std::move(m);  // freed before the next run
                }
                openvdb::MaskGrid::Ptr result;
                for (int r = 0; r < runs; ++r) {
                    result = grid->deepCopy();  // in place: each run needs a fresh input
                    const auto a = std::chrono::steady_clock::now();
                    if (dilate)
                        openvdb::tools::dilateActiveValues(result->tree(), 1, c.nn,
                                                           openvdb::tools::IGNORE_TILES);
                    else
                        openvdb::tools::erodeActiveValues(result->tree(), 1, c.nn,
                                                          openvdb::tools::IGNORE_TILES);
                    tVdb.push_back(seconds(a));
                }
                Mask theirs(mask.dims());
                const bool equal = fromGrid(*result, theirs) && theirs.sameBits(ours);
                allEqual = allEqual && equal;
                const double mo = median(tOurs), mv = median(tVdb);
                std::printf(
                    "%-6s %-26s ours %8.2f ms (%6.0f MVx/s) | openvdb %8.2f ms | "
                    "ratio %6.1fx | equal %s\n",
                    dilate ? "dilate" : "erode", c.name, 1e3 * mo,
                    double(voxelCount(mask.dims())) / mo / 1e6, 1e3 * mv, mv / mo,
                    equal ? "yes" : "NO");
            }
        // Context beyond the peer: larger elements of ours alone.
        for (const StructuringElement& e :
             {StructuringElement::ball(2), StructuringElement::ball(4)}) {
            std::vector<double> t;
            for (int r = 0; r < std::min(runs, 3); ++r) {
                const auto a = std::chrono::steady_clock::now();
                const Mask d = dilateMask(mask, e);
                t.push_back(seconds(a));
            }
            std::printf("dilate %-26s ours %8.2f ms (no OpenVDB equivalent)\n", describe(e).c_str(),
                        1e3 * median(t));
        }
    }
    std::printf("\ngoal: >= 50x OpenVDB; results %s\n", allEqual ? "all equal" : "DIFFER");
    return allEqual ? 0 : 1;
}
