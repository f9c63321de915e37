// Connected-component selection and 3-D hole filling over a mask that arrives as z-slabs, for
// volumes larger than memory: bit-identical to selectComponentsCounted and fillHoles on the
// whole mask, in two passes over the same slabs.
//
// Pass 1 labels each slab with the in-memory run labelling and joins the labels on the faces
// between slabs in a streaming union-find (slab_face_union.h); labels that touch no interior
// face are whole components, decided at once: MinimumSize by their size, seeds where the seed's
// slab is labelled, Largest and NLargest by a running set of best candidates (size descending,
// then raster order, the in-memory tie-break). The components that span slabs are decided after
// the last scan. Pass 2 labels each slab again (the same slab gives the same local labels) and
// keeps or drops each local label. Hole filling is the same on the slab's background: a
// background component is no hole when any of its slabs sees it touch the volume's border or
// leave the region (hole_runs.h, as fillHoles decides), a flag OR-ed over the union-find.
// Memory: the face labels, one record per slab, and one slab's labelling at a time; the
// NLargest candidates too (at most `count` of them).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <queue>
#include <string>
#include <vector>

#include "atlas/core/geometry.h"
#include "atlas/core/mask.h"
#include "segment/components.h"

namespace cryoatlas::segment {

class SlabFaceUnion;

/// Planes begin .. end - 1 of the volume: the part of the z range that one process of a run
/// shared by processes (core/ranks.h) scans. Each part's scans end with summary(); every process
/// then merge()s all the summaries, in z order, and pass 2 may revisit any part's slabs.
struct SlabPart {
    int64_t begin = 0;
    int64_t end = 0;
};

/// Component selection over a mask that arrives as z-slabs. Pass 1: scan() every slab in order
/// (contiguous from z = 0 to dims.z; any slab depths >= 1, possibly differing). Then pass 2:
/// select() the same slabs again (same z0 and depth, same order), each returning the kept voxels
/// of that slab, a Mask of the slab's dims and geometry. Concatenated, they equal
/// selectComponentsCounted(wholeMask, choice).mask; componentCount() (valid after the last scan)
/// equals its componentCount. Slabs out of order or of the wrong dims throw UsageError.
class SlabComponents {
public:
    /// `dims` and `geometry` of the whole mask (geometry converts worldSeeds). Validates the
    /// choice as selectComponentsCounted does (seed outside the volume, empty seed list, minimum
    /// size, count), with the same messages; a seed on background throws from the scan() of its
    /// slab, with the same message.
    SlabComponents(const Dims& dims, const Geometry& geometry, const ComponentChoice& choice,
                   bool threaded = true, std::optional<SlabPart> part = std::nullopt);
    ~SlabComponents();
    SlabComponents(SlabComponents&&) noexcept;
    SlabComponents& operator=(SlabComponents&&) noexcept;

    /// Pass 1 for the slab of planes z0 .. z0 + slab.dim(2) - 1.
    void scan(const Mask& slab, int64_t z0);
    /// Of a part, after its last scan: what merge() needs (the face labels' union-find and the
    /// part's best whole components).
    std::string summary() const;
    /// Every part's summary, in z order: from here on as if every slab had been scanned here.
    void merge(const std::vector<std::string>& summaries);
    /// The number of components of the whole mask; UsageError before the last scan (or merge).
    int64_t componentCount() const;
    /// Pass 2: the kept voxels of the slab at z0.
    Mask select(const Mask& slab, int64_t z0);

private:
    struct Candidate {
        int64_t size;
        int64_t id;  // provisional index: raster order of the first voxel
    };
    struct WorseLast {
        bool operator()(const Candidate& a, const Candidate& b) const;
    };

    bool ranksBySize() const;
    void offer(int64_t size, int64_t id);
    void decideSpanningComponents();

    Dims mDims;
    ComponentChoice mChoice;
    bool mThreaded;
    std::vector<VoxelIndex> mSeeds;
    std::unique_ptr<SlabFaceUnion> mFaces;
    // Largest and NLargest: the best candidates so far, the worst on top; after the last scan,
    // the chosen components' provisional indices, ascending.
    std::priority_queue<Candidate, std::vector<Candidate>, WorseLast> mBest;
    std::vector<int64_t> mChosen;
    std::vector<uint8_t> mFaceKeep;  // by face label, after the last scan
};

/// 3-D hole filling over slabs, the same two passes: scan() every slab, then fill() each again;
/// concatenated, equal to fillHoles(wholeMask, background, wholeRegion). `region` is the
/// region's slab (same dims as the slab) or null when there is no region (the same for every
/// slab). A region of other dims throws InputError as fillHoles does; slabs out of order throw
/// UsageError.
class SlabHoleFill {
public:
    SlabHoleFill(const Dims& dims, Connectivity background, bool threaded = true,
                 std::optional<SlabPart> part = std::nullopt);
    ~SlabHoleFill();
    SlabHoleFill(SlabHoleFill&&) noexcept;
    SlabHoleFill& operator=(SlabHoleFill&&) noexcept;

    void scan(const Mask& slab, int64_t z0, const Mask* region);
    /// Parts, as SlabComponents.
    std::string summary() const;
    void merge(const std::vector<std::string>& summaries);
    /// The slab with its holes filled (the slab's geometry).
    Mask fill(const Mask& slab, int64_t z0, const Mask* region);

private:
    ComponentRuns labelBackground(const Mask& slab) const;
    std::vector<uint8_t> openComponents(const ComponentRuns& t, int64_t z0,
                                        const Mask* region) const;

    Dims mDims;
    Connectivity mBackground;
    bool mThreaded;
    std::unique_ptr<SlabFaceUnion> mFaces;
};

}  // namespace cryoatlas::segment
