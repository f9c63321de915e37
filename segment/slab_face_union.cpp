#include "segment/slab_face_union.h"

#include <algorithm>

#include "atlas/core/byte_pack.h"
#include "atlas/core/error.h"

namespace cryoatlas::segment {

SlabFaceUnion::SlabFaceUnion(const Dims& dims, Connectivity connectivity, std::string what,
                             std::optional<SlabPart> part)
    : mDims(dims), mPart(part.value_or(SlabPart{0, dims[2]})), mIsPart(part.has_value()),
      mWhat(std::move(what)) {
    if (mPart.begin < 0 || mPart.begin > mPart.end || mPart.end > mDims[2])
        throw UsageError(mWhat + ": part " + std::to_string(mPart.begin) + " .. " +
                         std::to_string(mPart.end) + " is not inside the volume's 0 .. " +
                         std::to_string(mDims[2]));
    for (const NeighbourRow& nb : neighbourRows(connectivity))
        if (nb.dz == -1) mFaceRows.push_back(nb);
    mScannedTo = mPart.begin;
    if (!mIsPart && mDims[2] == 0) mComplete = true;
}

void SlabFaceUnion::checkScan(const Dims& slabDims, int64_t z0) const {
    if (partScanned() || mComplete)
        throw UsageError(mWhat + ": every slab of the " + (mIsPart ? "part" : "volume") + " " +
                         formatDims(mDims) + " has been scanned; the slab at z = " +
                         std::to_string(z0) + " is one too many");
    if (z0 != mScannedTo)
        throw UsageError(
            mWhat + ": slab at z = " + std::to_string(z0) +
            " is out of order; the next slab starts at z = " + std::to_string(mScannedTo));
    if (slabDims[0] != mDims[0] || slabDims[1] != mDims[1] || slabDims[2] < 1 ||
        z0 + slabDims[2] > mPart.end)
        throw UsageError(
            mWhat + ": slab of dims " + formatDims(slabDims) + " at z = " + std::to_string(z0) +
            " does not fit the volume " + formatDims(mDims) +
            " (valid: " + std::to_string(mDims[0]) + "x" + std::to_string(mDims[1]) +
            "xdepth, depth >= 1, ending at or before z = " + std::to_string(mPart.end) + ")");
}

template <class CurFace>
void SlabFaceUnion::joinToPrevious(const int64_t* curStart, const ComponentRun* curRuns,
                                   CurFace&& curFace, const PlaneRuns& prev, int64_t prevBase) {
    const int64_t ny = mDims[1];
    for (int64_t y = 0; y < ny; ++y) {
        const ComponentRun* cur = curRuns + curStart[y];
        const int64_t nCur = curStart[y + 1] - curStart[y];
        for (const NeighbourRow& nb : mFaceRows) {
            const int64_t yy = y + nb.dy;
            if (yy < 0 || yy >= ny) continue;
            const ComponentRun* p = prev.runs.data() + prev.rowStart[size_t(yy)];
            const int64_t nPrev = prev.rowStart[size_t(yy + 1)] - prev.rowStart[size_t(yy)];
            forEachTouchingPair(cur, nCur, p, nPrev, nb.tolerance, [&](int64_t i, int64_t j) {
                unite(curFace(cur[i].label), prevBase + p[j].label);
            });
        }
    }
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
    // to its dz = -1 rows; a part's first plane inside the volume waits for merge().
    auto planeOf = [&](int64_t z, int64_t faceBase) {
        PlaneRuns plane;
        const int64_t r0 = ny * z, base = t.rowStart[size_t(r0)];
        plane.rowStart.resize(size_t(ny) + 1);
        for (int64_t y = 0; y <= ny; ++y)
            plane.rowStart[size_t(y)] = t.rowStart[size_t(r0 + y)] - base;
        plane.runs.assign(t.runs.begin() + base, t.runs.begin() + t.rowStart[size_t(r0 + ny)]);
        for (ComponentRun& run : plane.runs) run.label = uint32_t(faceOf[run.label] - faceBase);
        return plane;
    };
    if (firstIsFace && z0 == mPart.begin && mIsPart) {
        mPartFirst = planeOf(0, 0);
    } else if (firstIsFace) {
        joinToPrevious(
            t.rowStart.data(), t.runs.data(), [&](uint32_t label) { return faceOf[label]; }, mPrev,
            mPrevFirstFace);
    }
    mPrev = lastIsFace ? planeOf(depth - 1, rec.firstFace) : PlaneRuns{};
    mPrevFirstFace = rec.firstFace;

    mLabels += t.count;
    mScannedTo = z0 + depth;
    mSlabs.push_back(std::move(rec));
    if (!mIsPart && partScanned()) finish();
    const SlabRecord& last = mSlabs.back();
    return {last.labelBase, last.firstFace, &last.localIds};
}

void SlabFaceUnion::finish() {
    mComplete = true;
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

std::string SlabFaceUnion::summary() const {
    if (!mIsPart || !partScanned())
        throw UsageError(mWhat + ": a summary is of a part whose slabs were all scanned (scanned " +
                         std::to_string(mPart.begin) + " .. " + std::to_string(mScannedTo) +
                         " of " + std::to_string(mPart.begin) + " .. " +
                         std::to_string(mPart.end) + ")");
    BytePacker p;
    p.put(mPart);
    p.put(mLabels);
    p.put(mMerges);
    p.put(mParent);
    p.put(mSize);
    p.put(mProvisional);
    p.put(mFlag);
    p.put(uint64_t(mSlabs.size()));
    for (const SlabRecord& r : mSlabs) {
        p.put(r.z0);
        p.put(r.depth);
        p.put(r.labelCount);
        p.put(r.labelBase);
        p.put(r.firstFace);
        p.put(r.localIds);
    }
    // The planes that face other parts, labelled by the part's own face indices.
    PlaneRuns last = mPrev;
    for (ComponentRun& run : last.runs) run.label += uint32_t(mPrevFirstFace);
    for (const PlaneRuns* plane : {&mPartFirst, static_cast<const PlaneRuns*>(&last)}) {
        p.put(plane->rowStart);
        p.put(plane->runs);
    }
    return p.take();
}

std::vector<int64_t> SlabFaceUnion::merge(const std::vector<std::string>& summaries) {
    if (!mIsPart || !partScanned() || mComplete)
        throw UsageError(mWhat + ": merge() completes a part whose slabs were all scanned");
    // Built aside and swapped in at the end, so a merge that throws leaves the part as it was.
    SlabFaceUnion whole(mDims, Connectivity::Face6, mWhat);
    whole.mFaceRows = mFaceRows;
    std::vector<int64_t> labelBases;
    PlaneRuns prevLast;
    int64_t expectBegin = 0;
    for (const std::string& bytes : summaries) {
        ByteUnpacker u(bytes);
        const auto part = u.get<SlabPart>();
        if (part.begin != expectBegin || part.end <= part.begin)
            throw UsageError(mWhat + ": merging a part " + std::to_string(part.begin) + " .. " +
                             std::to_string(part.end) + " where the next one starts at z = " +
                             std::to_string(expectBegin) + " (valid: non-empty parts in z order)");
        const int64_t labelBase = whole.mLabels, faceBase = whole.faceCount();
        labelBases.push_back(labelBase);
        whole.mLabels += u.get<int64_t>();
        whole.mMerges += u.get<int64_t>();
        for (int64_t parent : u.getVector<int64_t>()) whole.mParent.push_back(parent + faceBase);
        for (int64_t size : u.getVector<int64_t>()) whole.mSize.push_back(size);
        for (int64_t prov : u.getVector<int64_t>()) whole.mProvisional.push_back(prov + labelBase);
        for (uint8_t flag : u.getVector<uint8_t>()) whole.mFlag.push_back(flag);
        const auto slabs = u.get<uint64_t>();
        for (uint64_t k = 0; k < slabs; ++k) {
            SlabRecord r;
            r.z0 = u.get<int64_t>();
            r.depth = u.get<int64_t>();
            r.labelCount = u.get<int64_t>();
            r.labelBase = u.get<int64_t>() + labelBase;
            r.firstFace = u.get<int64_t>() + faceBase;
            r.localIds = u.getVector<uint32_t>();
            whole.mSlabs.push_back(std::move(r));
        }
        PlaneRuns first, last;
        first.rowStart = u.getVector<int64_t>();
        first.runs = u.getVector<ComponentRun>();
        last.rowStart = u.getVector<int64_t>();
        last.runs = u.getVector<ComponentRun>();
        if (part.begin > 0)
            whole.joinToPrevious(
                first.rowStart.data(), first.runs.data(),
                [&](uint32_t label) { return faceBase + int64_t(label); }, prevLast, 0);
        // The last plane's labels are face indices of its own part: rebase them onto the whole.
        for (ComponentRun& run : last.runs) run.label += uint32_t(faceBase);
        prevLast = std::move(last);
        expectBegin = part.end;
    }
    if (expectBegin != mDims[2])
        throw UsageError(mWhat + ": the merged parts end at z = " + std::to_string(expectBegin) +
                         ", not at the volume's end z = " + std::to_string(mDims[2]));
    mParent = std::move(whole.mParent);
    mSize = std::move(whole.mSize);
    mProvisional = std::move(whole.mProvisional);
    mFlag = std::move(whole.mFlag);
    mSlabs = std::move(whole.mSlabs);
    mLabels = whole.mLabels;
    mMerges = whole.mMerges;
    mPrev = {};
    mPartFirst = {};
    finish();
    return labelBases;
}

int64_t SlabFaceUnion::componentCount() const {
    if (!complete())
        throw UsageError(mWhat +
                         ": the component count is known after the last slab is scanned "
                         "(scanned up to z = " +
                         std::to_string(mScannedTo) + " of " + std::to_string(mDims[2]) + ")");
    return mLabels - mMerges;
}

const SlabFaceUnion::SlabRecord& SlabFaceUnion::recordAt(const Dims& slabDims, int64_t z0) const {
    if (!complete())
        throw UsageError(mWhat + ": pass 2 needs every slab scanned first (scanned up to z = " +
                         std::to_string(mScannedTo) + " of " + std::to_string(mDims[2]) + ")");
    const auto it = std::lower_bound(mSlabs.begin(), mSlabs.end(), z0,
                                     [](const SlabRecord& r, int64_t z) { return r.z0 < z; });
    if (it == mSlabs.end() || it->z0 != z0 || slabDims[0] != mDims[0] ||
        slabDims[1] != mDims[1] || slabDims[2] != it->depth)
        throw UsageError(mWhat + ": pass 2 got a slab of dims " + formatDims(slabDims) +
                         " at z = " + std::to_string(z0) +
                         " that pass 1 did not scan (valid: pass 1's slabs, each of the depth it "
                         "had in pass 1)");
    return *it;
}

void SlabFaceUnion::checkRevisit(const Dims& slabDims, int64_t z0) const {
    recordAt(slabDims, z0);
}

SlabFaceUnion::SlabFaces SlabFaceUnion::revisit(const ComponentRuns& t, int64_t z0) {
    const SlabRecord& rec = recordAt(t.dims, z0);
    if (t.count != rec.labelCount)
        throw UsageError(mWhat + ": pass 2 found " + std::to_string(t.count) +
                         " labels in the slab at z = " + std::to_string(z0) +
                         " where pass 1 found " + std::to_string(rec.labelCount) +
                         " (valid: the same slab data in both passes)");
    return {rec.labelBase, rec.firstFace, &rec.localIds};
}

}  // namespace cryoatlas::segment
