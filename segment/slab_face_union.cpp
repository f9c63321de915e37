#include "segment/slab_face_union.h"

#include <algorithm>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

SlabFaceUnion::SlabFaceUnion(const Dims& dims, Connectivity connectivity, std::string what)
    : mDims(dims), mWhat(std::move(what)) {
    for (const NeighbourRow& nb : neighbourRows(connectivity))
        if (nb.dz == -1) mFaceRows.push_back(nb);
}

void SlabFaceUnion::checkScan(const Dims& slabDims, int64_t z0) const {
    if (complete())
        throw UsageError(mWhat + ": every slab of the volume " + formatDims(mDims) +
                         " has been scanned; the slab at z = " + std::to_string(z0) +
                         " is one too many");
    if (z0 != mScannedTo)
        throw UsageError(
            mWhat + ": slab at z = " + std::to_string(z0) +
            " is out of order; the next slab starts at z = " + std::to_string(mScannedTo));
    if (slabDims[0] != mDims[0] || slabDims[1] != mDims[1] || slabDims[2] < 1 ||
        z0 + slabDims[2] > mDims[2])
        throw UsageError(
            mWhat + ": slab of dims " + formatDims(slabDims) + " at z = " + std::to_string(z0) +
            " does not fit the volume " + formatDims(mDims) +
            " (valid: " + std::to_string(mDims[0]) + "x" + std::to_string(mDims[1]) +
            "xdepth, depth >= 1, ending at or before z = " + std::to_string(mDims[2]) + ")");
}

void SlabFaceUnion::unite(int64_t a, int64_t b) {
    a = findRoot(mParent.data(), a);
    b = findRoot(mParent.data(), b);
    if (a == b) return;
    if (a < b)
        mParent[size_t(b)] = a;
    else
        mParent[size_t(a)] = b;
    ++mMerges;
}

SlabFaceUnion::SlabFaces SlabFaceUnion::scan(const ComponentRuns& t, int64_t z0,
                                             const std::vector<uint8_t>& localFlags) {
    checkScan(t.dims, z0);
    const int64_t ny = t.dims[1], depth = t.dims[2];
    const bool firstIsFace = z0 > 0, lastIsFace = z0 + depth < mDims[2];

    // Local ids with a run on an interior face, then numbered in ascending local id, so face
    // indices follow provisional order (kMarked: seen on a face, not numbered yet).
    constexpr int64_t kNone = -1, kMarked = -2;
    std::vector<int64_t> faceOf(size_t(t.count) + 1, kNone);
    auto markPlane = [&](int64_t z) {
        for (int64_t i = t.rowStart[size_t(ny * z)]; i < t.rowStart[size_t(ny * (z + 1))]; ++i)
            faceOf[t.runs[size_t(i)].label] = kMarked;
    };
    if (firstIsFace) markPlane(0);
    if (lastIsFace) markPlane(depth - 1);
    SlabRecord rec{z0, depth, t.count, mLabels, faceCount(), {}};
    for (int64_t id = 1; id <= t.count; ++id) {
        if (faceOf[size_t(id)] != kMarked) continue;
        faceOf[size_t(id)] = faceCount();
        mParent.push_back(faceCount());
        mSize.push_back(t.sizes[size_t(id - 1)]);
        mProvisional.push_back(mLabels + id);
        mFlag.push_back(localFlags.empty() ? 0 : localFlags[size_t(id)]);
        rec.localIds.push_back(uint32_t(id));
    }

    // The first plane against the previous slab's last, as the in-memory labelling joins a row
    // to its dz = -1 rows.
    if (firstIsFace)
        for (int64_t y = 0; y < ny; ++y) {
            const ComponentRun* cur = t.runs.data() + t.rowStart[size_t(y)];
            const int64_t nCur = t.rowStart[size_t(y + 1)] - t.rowStart[size_t(y)];
            for (const NeighbourRow& nb : mFaceRows) {
                const int64_t yy = y + nb.dy;
                if (yy < 0 || yy >= ny) continue;
                const ComponentRun* prev = mPrevRuns.data() + mPrevRowStart[size_t(yy)];
                const int64_t nPrev = mPrevRowStart[size_t(yy + 1)] - mPrevRowStart[size_t(yy)];
                forEachTouchingPair(cur, nCur, prev, nPrev, nb.tolerance,
                                    [&](int64_t i, int64_t j) {
                                        unite(faceOf[cur[i].label], mPrevFirstFace + prev[j].label);
                                    });
            }
        }

    mPrevRowStart.clear();
    mPrevRuns.clear();
    if (lastIsFace) {
        const int64_t r0 = ny * (depth - 1), base = t.rowStart[size_t(r0)];
        mPrevRowStart.resize(size_t(ny) + 1);
        for (int64_t y = 0; y <= ny; ++y)
            mPrevRowStart[size_t(y)] = t.rowStart[size_t(r0 + y)] - base;
        mPrevRuns.assign(t.runs.begin() + base, t.runs.begin() + t.rowStart[size_t(r0 + ny)]);
        for (ComponentRun& run : mPrevRuns) run.label = uint32_t(faceOf[run.label] - rec.firstFace);
        mPrevFirstFace = rec.firstFace;
    }
    mPrevRowStart.shrink_to_fit();
    mPrevRuns.shrink_to_fit();

    mLabels += t.count;
    mScannedTo = z0 + depth;
    mSlabs.push_back(std::move(rec));
    if (complete()) finish();
    const SlabRecord& last = mSlabs.back();
    return {last.labelBase, last.firstFace, &last.localIds};
}

void SlabFaceUnion::finish() {
    // Roots precede their members (parent <= index), so one ascending pass flattens the forest;
    // a second adds every member's size and flag into its root.
    for (size_t i = 0; i < mParent.size(); ++i) mParent[i] = mParent[size_t(mParent[i])];
    for (size_t i = 0; i < mParent.size(); ++i) {
        const size_t r = size_t(mParent[i]);
        if (r == i) continue;
        mSize[r] += mSize[i];
        mFlag[r] |= mFlag[i];
    }
}

int64_t SlabFaceUnion::componentCount() const {
    if (!complete())
        throw UsageError(mWhat +
                         ": the component count is known after the last slab is scanned "
                         "(scanned up to z = " +
                         std::to_string(mScannedTo) + " of " + std::to_string(mDims[2]) + ")");
    return mLabels - mMerges;
}

void SlabFaceUnion::checkRevisit(const Dims& slabDims, int64_t z0) const {
    if (!complete())
        throw UsageError(mWhat + ": pass 2 needs every slab scanned first (scanned up to z = " +
                         std::to_string(mScannedTo) + " of " + std::to_string(mDims[2]) + ")");
    if (mRevisited >= mSlabs.size())
        throw UsageError(mWhat + ": every slab has been revisited; the slab at z = " +
                         std::to_string(z0) + " is one too many");
    const SlabRecord& rec = mSlabs[mRevisited];
    if (z0 != rec.z0 || slabDims[0] != mDims[0] || slabDims[1] != mDims[1] ||
        slabDims[2] != rec.depth)
        throw UsageError(mWhat + ": pass 2 got a slab of dims " + formatDims(slabDims) +
                         " at z = " + std::to_string(z0) + " where pass 1 had depth " +
                         std::to_string(rec.depth) + " at z = " + std::to_string(rec.z0) +
                         " (valid: the same slabs in the same order)");
}

SlabFaceUnion::SlabFaces SlabFaceUnion::revisit(const ComponentRuns& t, int64_t z0) {
    checkRevisit(t.dims, z0);
    const SlabRecord& rec = mSlabs[mRevisited];
    if (t.count != rec.labelCount)
        throw UsageError(mWhat + ": pass 2 found " + std::to_string(t.count) +
                         " labels in the slab at z = " + std::to_string(z0) +
                         " where pass 1 found " + std::to_string(rec.labelCount) +
                         " (valid: the same slab data in both passes)");
    ++mRevisited;
    return {rec.labelBase, rec.firstFace, &rec.localIds};
}

}  // namespace cryoatlas::segment
