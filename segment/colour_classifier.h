// Colour classification by an ellipsoid set (a union of ellipsoids), DESIGN.md section 3.
//
// Membership of an 8-bit triple is defined once, by each ellipsoid's exact integer lattice form
// (ellipsoid.h): inside its RGB box and P(x - o) <= T. Two paths compute masks from it and give
// identical bits:
//  - Table: the method's original 256^3 bit table (2 MiB, bit r + 256 g + 65536 b). It is built
//    row by row: along r the form is a convex integer quadratic, so its members on each (g, b)
//    row are one interval, found exactly by evaluating the form (bisection on each side of the
//    minimum). Building is threaded over b planes. Lookup costs one dependent load per voxel,
//    whatever the number of ellipsoids.
//  - Direct: per 64-voxel word, the RGB bytes are deinterleaved into planes; per ellipsoid, a
//    byte compare against its box rejects whole words or runs of 16 voxels. The rest evaluate
//    the form in float as a filter with a proven error bound; the few voxels within that bound
//    of the boundary (about 2e-5 to 6e-4 of those evaluated on the phantom) are decided by the
//    form in double, which is exact because every coefficient and partial sum is an integer
//    below 2^52 (so FMA and any order give the same answer). The kernel is chosen at run time
//    (AVX-512 with VBMI, AVX2 with FMA, or portable int64); sets of one or two ellipsoids get
//    loops that keep their constants in registers, and every cache line is prefetched 2 KiB
//    ahead. Both SIMD kernels evaluate the form in x rather than x - o. The AVX2 kernel keeps
//    the planes in registers (byte blends and one shuffle per channel), reads the filter's 8
//    voxels straight from the interleaved bytes (one 32-byte load, in-lane shuffles), and works
//    on two groups of 8 at once; profiling showed the former store-and-reload of the planes, the
//    per-voxel origin subtraction and constants re-broadcast per word costing more than the
//    arithmetic. The AVX-512 kernel tests the three channels of its box independently and reads
//    their bytes from constants made once per classification: its former box test, six
//    dependent masked compares per ellipsoid, made the loop over two ellipsoids bound by
//    latency rather than arithmetic. The mask is allocated without a zero fill and every word is written in the
//    threaded loop, so neither the fill nor a fresh mask's page faults run on one thread. It
//    reads the volume once, so it is bounded by memory bandwidth.
//
// Auto picks by measured cost (bench/classify: 512x512x250 phantom and the real VHF slice
// stacked to 2048x1216x26, 2 threads, Xeon with AVX-512, 20 GB/s read bandwidth = 6.6 Gvoxel/s
// at 3 B/voxel). Direct, AVX-512, Gvoxel/s for 1/2/4/8 ellipsoids: phantom 5.0/3.6/2.2/1.7,
// real 4.8/3.6/1.8/1.2 (AVX2 1 ellipsoid: 3.6, portable: 1.1); table: 1.1-1.2 Gvoxel/s whatever
// the set, plus 0.4/0.7/1.1/2.4 ms to build. Direct costs grow with the number of ellipsoids
// whose box the colours fall into; the table is flat. So Auto uses direct up to about 8
// ellipsoids with AVX-512 (6 with AVX2, 1 portable) on whole volumes, and longer on small
// regions such as one slice, where building the table would dominate (constants below).
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/core/mask.h"
#include "atlas/core/volume.h"
#include "segment/ellipsoid.h"
#include "segment/threshold_classifier.h"

namespace cryoatlas::segment {

/// A colour class: the union of its ellipsoids. An empty set contains nothing.
struct EllipsoidSet {
    std::vector<Ellipsoid> ellipsoids;

    bool empty() const { return ellipsoids.empty(); }
    size_t size() const { return ellipsoids.size(); }
    /// Union membership by the lattice forms (the definition both paths reproduce).
    bool contains(const Rgb8& c) const {
        for (const Ellipsoid& e : ellipsoids)
            if (e.contains(c)) return true;
        return false;
    }
    friend bool operator==(const EllipsoidSet&, const EllipsoidSet&) = default;
};

/// {"ellipsoids": [ellipsoid, ...]} (see toJson(Ellipsoid)).
nlohmann::json toJson(const EllipsoidSet& set);
/// Inverse of toJson; throws InputError naming the bad element.
EllipsoidSet ellipsoidSetFromJson(const nlohmann::json& j);

enum class ClassifyMethod { Auto, Direct, Table };
/// "auto", "direct", "table".
std::string_view classifyMethodName(ClassifyMethod method);
/// Inverse of classifyMethodName; throws InputError naming the valid values.
ClassifyMethod parseClassifyMethod(std::string_view name);

/// Auto's cost model (see the file comment), nanoseconds per voxel on 2 threads: direct
/// evaluation costs base + perEllipsoid * n for the kernel in use; the table a flat lookup per
/// voxel plus its build, kCostTableBuild + kCostTableBuildPerEllipsoid * n nanoseconds.
inline constexpr double kCostAvx512Base = 0.12, kCostAvx512PerEllipsoid = 0.085;
inline constexpr double kCostAvx2Base = 0.16, kCostAvx2PerEllipsoid = 0.12;
inline constexpr double kCostPortableBase = 0.05, kCostPortablePerEllipsoid = 0.85;
inline constexpr double kCostTableLookup = 0.88;
inline constexpr double kCostTableBuild = 0.1e6, kCostTableBuildPerEllipsoid = 0.3e6;

/// The 256^3 membership bit table of an ellipsoid set (2 MiB): bit r + 256 g + 65536 b.
class ColourTable {
public:
    static constexpr int64_t kWordCount = (int64_t(1) << 24) / 64;

    /// Builds the table from the lattice forms; threaded over b planes when `threaded` (the
    /// table does not depend on the thread count).
    explicit ColourTable(const EllipsoidSet& set, bool threaded = true);

    bool contains(const Rgb8& c) const {
        const uint32_t i = uint32_t(c.r) | uint32_t(c.g) << 8 | uint32_t(c.b) << 16;
        return (mWords[i >> 6] >> (i & 63)) & 1u;
    }
    const uint64_t* words() const { return mWords.data(); }
    /// Number of member triples.
    int64_t count() const;

private:
    std::vector<uint64_t> mWords;
};

/// The method Auto picks for `set` on a region of `voxels` voxels.
ClassifyMethod chooseClassifyMethod(const EllipsoidSet& set, int64_t voxels);

/// The mask of voxels whose colour is in `set`, inside `region` (all false outside it); the
/// mask has the volume's dims and geometry. Direct and Table give identical masks; Auto picks
/// by cost. Throws InputError on a bad region. Threaded over rows when `threaded`; the result
/// does not depend on the thread count or the method.
Mask classify(const Volume<Rgb8>& volume, const EllipsoidSet& set,
              ClassifyMethod method = ClassifyMethod::Auto,
              const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);

/// Classification by a prebuilt table (to reuse one table over many volumes or slices).
Mask classify(const Volume<Rgb8>& volume, const ColourTable& table,
              const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);

namespace detail {

/// The direct-evaluation kernels; all give identical masks.
enum class DirectKernel { Portable, Avx2, Avx512 };
std::string_view directKernelName(DirectKernel kernel);
/// The kernels this CPU can run, portable first.
std::vector<DirectKernel> supportedDirectKernels();
/// The fastest supported kernel (what Direct uses).
DirectKernel bestDirectKernel();
/// Direct classification with a given kernel (tests and benchmarks). Throws UsageError when the
/// CPU cannot run it.
Mask classifyDirect(const Volume<Rgb8>& volume, const EllipsoidSet& set, DirectKernel kernel,
                    const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);

}  // namespace detail

}  // namespace cryoatlas::segment
