// The streaming union-find of the slab-wise connected components (slab_components.h): a
// labelling that arrives as z-slabs, each labelled on its own with labelComponentRuns, joined
// across the faces between consecutive slabs.
//
// Only the labels of a slab with a run on one of its interior faces (its first plane unless the
// slab starts the volume, its last unless it ends it) can belong to a component of other slabs:
// these are the "face labels", the elements of a global union-find. Every other label is a whole
// component, final as soon as its slab is labelled, and needs no memory here. A label's
// provisional index is the number of labels of the earlier slabs plus its local id; local ids
// are in raster order within the slab and slabs come in z order, so provisional indices are in
// raster order of each label's first voxel. Face labels are numbered in provisional order, and a
// union links the larger root under the smaller, so a root is the earliest provisional label of
// its component: the raster order of the component's first voxel, which is what orders ids and
// breaks ties in the in-memory labelling. The previous slab's last plane is the only voxel data
// kept between slabs (its runs, labelled by face index), and the face join uses the in-memory
// labelling's own dz = -1 neighbour rows and tolerances (component_runs.h), so the partition is
// the whole mask's.
//
// Each face label carries a size (summed over its set) and a flag (OR-ed over its set), given at
// scan time and combined into the roots after the last slab: component sizes, seeds, or "touches
// the border" for hole filling. Memory is about 30 bytes per face label plus one record per slab;
// nothing grows with the voxels of the whole mask. Internal to segment.
//
// Parts. Processes that share a run (core/ranks.h) each scan the slabs of their own part of the
// z range, then exchange summary()s and merge() them: the union-finds of the parts are put end
// to end (face labels and provisional indices offset by those of the earlier parts, which keeps
// both in raster order) and the last plane of each part is joined to the first of the next, as a
// scan would have joined them. The merged state is the one a single scan over the same slabs
// builds, on every process.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/volume.h"
#include "segment/component_runs.h"
#include "segment/components.h"
#include "segment/slab_components.h"

namespace cryoatlas::segment {

class SlabFaceUnion {
public:
    /// The volume's dims; `what` names the operation in error messages. With `part`, only the
    /// slabs of planes part.begin .. part.end - 1 are scanned here, and merge() completes it.
    SlabFaceUnion(const Dims& dims, Connectivity connectivity, std::string what,
                  std::optional<SlabPart> part = std::nullopt);

    /// UsageError unless a slab of `slabDims` at z0 is the next one of pass 1 (z0 where the last
    /// scanned slab ended, dims (dims.x, dims.y, depth >= 1), ending at or before dims.z).
    void checkScan(const Dims& slabDims, int64_t z0) const;
    /// What pass 1 and pass 2 know of a slab: the provisional index of its local id 0, and its
    /// face labels: local ids ascending, the i-th being face label firstFace + i. The pointer is
    /// valid until the next scan().
    struct SlabFaces {
        int64_t labelBase = 0;
        int64_t firstFace = 0;
        const std::vector<uint32_t>* localIds = nullptr;
    };

    /// Pass 1 for the labelling `t` of the next slab, at z0: registers its face labels with their
    /// sizes and flags (localFlags[id], indexed by local id; empty: none set) and joins them to
    /// the previous slab's last plane. After the slab that ends the volume, the sets are final.
    /// UsageError as checkScan.
    SlabFaces scan(const ComponentRuns& t, int64_t z0, const std::vector<uint8_t>& localFlags);
    /// True once every slab of the volume has been scanned (at once for a volume of no planes),
    /// or a part's state merged.
    bool complete() const { return mComplete; }
    /// True once every slab of this part (of the volume, when there are no parts) was scanned.
    bool partScanned() const { return mScannedTo == mPart.end; }

    /// After the part's last slab: what merge() needs of it. UsageError before, or without part.
    std::string summary() const;
    /// Every part's summary, in z order (covering the volume): the whole volume's state, as a
    /// scan of every slab would leave it. Returns each part's first provisional index (the labels
    /// of the parts before it). UsageError unless this is a part whose slabs were all scanned, and
    /// for summaries that do not cover the volume in order.
    std::vector<int64_t> merge(const std::vector<std::string>& summaries);
    /// The number of components of the whole mask. UsageError before complete().
    int64_t componentCount() const;

    /// After complete(): the face labels (0 .. faceCount() - 1, in provisional order), each
    /// one's root (the earliest face label of its set), and of a root, its component's size,
    /// flag and provisional index.
    int64_t faceCount() const { return int64_t(mParent.size()); }
    int64_t root(int64_t face) const { return mParent[size_t(face)]; }
    int64_t size(int64_t face) const { return mSize[size_t(face)]; }
    bool flag(int64_t face) const { return mFlag[size_t(face)] != 0; }
    int64_t provisional(int64_t face) const { return mProvisional[size_t(face)]; }

    /// UsageError unless complete() and a slab of `slabDims` at z0 is one of pass 1's (the same
    /// z0 and depth; any part's, in any order).
    void checkRevisit(const Dims& slabDims, int64_t z0) const;
    /// Pass 2 for the labelling `t` of the slab at z0: its faces. UsageError as
    /// checkRevisit, or when `t` has another number of labels than in pass 1 (other data).
    SlabFaces revisit(const ComponentRuns& t, int64_t z0);

private:
    struct SlabRecord {
        int64_t z0 = 0;
        int64_t depth = 0;
        int64_t labelCount = 0;
        int64_t labelBase = 0;
        int64_t firstFace = 0;
        std::vector<uint32_t> localIds;  // face labels' local ids, ascending
    };

    /// One plane's runs, row y being runs[rowStart[y] .. rowStart[y + 1]), labelled by face
    /// index minus a base.
    struct PlaneRuns {
        std::vector<int64_t> rowStart;
        std::vector<ComponentRun> runs;
    };

    void unite(int64_t a, int64_t b);
    void finish();
    /// Joins the runs of `cur` (face index: curFace(label)) to those of the plane before it.
    template <class CurFace>
    void joinToPrevious(const int64_t* curStart, const ComponentRun* curRuns, CurFace&& curFace,
                        const PlaneRuns& prev, int64_t prevBase);
    const SlabRecord& recordAt(const Dims& slabDims, int64_t z0) const;

    Dims mDims;
    SlabPart mPart;
    bool mIsPart = false;
    bool mComplete = false;
    std::vector<NeighbourRow> mFaceRows;  // the dz = -1 rows of the connectivity
    std::string mWhat;

    std::vector<int64_t> mParent;
    std::vector<int64_t> mSize;
    std::vector<int64_t> mProvisional;
    std::vector<uint8_t> mFlag;
    std::vector<SlabRecord> mSlabs;
    int64_t mScannedTo = 0;
    int64_t mLabels = 0;  // labels of all slabs scanned so far
    int64_t mMerges = 0;  // unions that joined two sets

    // The previous slab's last plane, labelled by face index minus mPrevFirstFace; of a part,
    // also its first plane when the part starts inside the volume (labelled by face index).
    PlaneRuns mPrev;
    int64_t mPrevFirstFace = 0;
    PlaneRuns mPartFirst;
};

}  // namespace cryoatlas::segment
