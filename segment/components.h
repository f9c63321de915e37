// Connected components of a bit-packed mask, with 6, 18 or 26 connectivity, and the choice of
// components that a recipe keeps (by seed points, the largest, the n largest, or a minimum size)
// or removes (by seed points).
//
// Algorithm: run-based union-find, the approach of run-length connected-component labelling
// (He, Chao and Suzuki's run-based two-scan family). Rows are bit-packed, so the runs of set bits
// of a row fall out of two word expressions (run starts w & ~(w << 1 | carry), run ends
// ~w & (w << 1 | carry)) walked with count-trailing-zeros: 64 voxels per step and no per-voxel
// branch. A run is one union-find element; runs are numbered in raster order. A run is joined to
// the runs of the already-scanned neighbour rows that it touches: rows (y-1, z) and (y, z-1) with
// an x tolerance of 0 for 6-connectivity and 1 for 18 and 26; rows (y-1, z-1) and (y+1, z-1)
// with tolerance 0 for 18 and 1 for 26 (none for 6). Touching runs are found by a two-pointer
// merge of the two sorted run lists. Each union links the larger root under the smaller, so every
// set's root is its smallest run index whatever order the unions come in; rows are processed in
// fixed slabs of z in parallel (each slab only touches its own runs), then the slab boundaries
// are joined in order, so the partition and the roots are independent of threads. One ascending
// pass then flattens the forest (a parent always precedes its child) and numbers the roots, which
// gives ids in raster order: id 1 is the component of the first set voxel in x-fastest order.
// Work and memory are proportional to the number of runs, not voxels, which is what makes this
// fast on large, mostly solid organs. The result is a run-length labelling (ComponentRuns);
// selection works on it and never builds a dense label volume, which at 4 bytes a voxel costs
// several times the labelling itself on large masks.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"
#include "atlas/core/uninitialised_allocator.h"
#include "atlas/core/volume.h"

namespace cryoatlas::segment {

enum class Connectivity { Face6 = 6, FaceEdge18 = 18, Full26 = 26 };

/// Connectivity from 6, 18 or 26; InputError naming the value and the valid ones otherwise.
Connectivity connectivityFromInt(int neighbours);

/// A labelling: labels 0 = background, 1..count in raster order of each component's first voxel.
struct ComponentLabels {
    Volume<uint32_t> labels;
    int64_t count = 0;
    /// sizes[i] is the voxel count of component i + 1.
    std::vector<int64_t> sizes;
};

/// One run of set voxels x0 <= x < x1 of a row, and its component id (1-based). Trivial, so that
/// a labelling's run list is allocated unwritten: its producer writes every field.
struct ComponentRun {
    uint32_t x0;
    uint32_t x1;
    uint32_t label;
};

/// A run-length labelling: the same partition and ids as ComponentLabels in about 12 bytes per
/// run instead of 4 bytes per voxel (what selection works on).
struct ComponentRuns {
    Dims dims{0, 0, 0};
    /// Runs of row (y, z) are runs[rowStart[r]] .. runs[rowStart[r + 1] - 1], r = y + dims.y * z,
    /// in increasing x.
    std::vector<int64_t> rowStart;
    std::vector<ComponentRun, UninitialisedAllocator<ComponentRun>> runs;
    int64_t count = 0;
    /// sizes[i] is the voxel count of component i + 1.
    std::vector<int64_t> sizes;

    /// Component id at voxel (x, y, z): 0 on background or outside the volume. O(log runs in
    /// the row). Pure.
    uint32_t labelAt(int64_t x, int64_t y, int64_t z) const;
};

/// Run-length labelling of the connected components of `mask`. Threaded over slabs of z; the
/// labelling is identical for any thread count. Throws InputError when dims.x >= 2^32 or the
/// mask has 2^32 - 1 runs or more.
ComponentRuns labelComponentRuns(const Mask& mask, Connectivity connectivity, bool threaded = true);

/// Labels the connected components of `mask` into a dense volume (with the mask's geometry):
/// labelComponentRuns, then the runs written out. Threading and errors as labelComponentRuns.
ComponentLabels labelComponents(const Mask& mask, Connectivity connectivity, bool threaded = true);

/// The sizes of the components (raster-order ids): sizes[i] is the size of component i + 1.
/// Threading and errors as labelComponentRuns.
std::vector<int64_t> componentSizes(const Mask& mask, Connectivity connectivity,
                                    bool threaded = true);

/// Voxel index (x, y, z).
using VoxelIndex = std::array<int64_t, 3>;

/// Which components to keep.
struct ComponentChoice {
    enum class Mode { Seeds, Largest, MinimumSize, NLargest, RemoveSeeds };

    Connectivity connectivity = Connectivity::Full26;
    Mode mode = Mode::Largest;
    /// Seeds and RemoveSeeds modes: voxel indices, and world positions in mm (converted with the
    /// mask geometry's voxelFromWorld and rounded to the nearest voxel centre). The union of both
    /// lists is used.
    std::vector<VoxelIndex> seeds;
    std::vector<glm::dvec3> worldSeeds;
    /// MinimumSize mode: keep every component with at least this many voxels (>= 1).
    int64_t minimumSize = 1;
    /// NLargest mode: keep this many of the largest components (>= 1).
    int64_t count = 1;

    static ComponentChoice bySeeds(std::vector<VoxelIndex> seeds,
                                   Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::Seeds;
        ch.seeds = std::move(seeds);
        return ch;
    }
    static ComponentChoice byWorldSeeds(std::vector<glm::dvec3> seeds,
                                        Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::Seeds;
        ch.worldSeeds = std::move(seeds);
        return ch;
    }
    static ComponentChoice largest(Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::Largest;
        return ch;
    }
    static ComponentChoice atLeast(int64_t minimumSize, Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::MinimumSize;
        ch.minimumSize = minimumSize;
        return ch;
    }
    static ComponentChoice nLargest(int64_t n, Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::NLargest;
        ch.count = n;
        return ch;
    }
    static ComponentChoice removingSeeds(std::vector<VoxelIndex> seeds,
                                         Connectivity c = Connectivity::Full26) {
        ComponentChoice ch;
        ch.connectivity = c;
        ch.mode = Mode::RemoveSeeds;
        ch.seeds = std::move(seeds);
        return ch;
    }
};

/// The voxel whose centre is nearest to world position `world` (mm) under `geometry`
/// (voxelFromWorld, rounded half away from zero). May lie outside the volume; InputError when
/// `world` is not finite.
VoxelIndex voxelFromWorldSeed(const Geometry& geometry, const glm::dvec3& world);

/// The components of `mask` that `choice` keeps, as a mask with the same dims and geometry.
///  - Seeds: the components containing the seeds; a seed outside the volume or on a background
///    voxel throws InputError naming it (an empty seed list too).
///  - Largest: the largest component, ties broken by the lowest id; an empty mask gives an
///    empty mask.
///  - MinimumSize: every component with >= minimumSize voxels (InputError if minimumSize < 1).
///  - NLargest: the `count` largest components (all of them when there are fewer), ties broken
///    by the lowest id; InputError if count < 1.
///  - RemoveSeeds: every component except those containing the seeds; seeds are validated as in
///    Seeds mode.
/// Threading as labelComponents; the result is identical for any thread count.
Mask selectComponents(const Mask& mask, const ComponentChoice& choice, bool threaded = true);

/// The selection and the number of components it chose from (of the whole mask).
struct ComponentSelection {
    Mask mask;
    int64_t componentCount = 0;
};

/// selectComponents that also reports the component count, labelling the mask once (a recipe
/// reports both). Errors and threading as selectComponents.
ComponentSelection selectComponentsCounted(const Mask& mask, const ComponentChoice& choice,
                                           bool threaded = true);

}  // namespace cryoatlas::segment
