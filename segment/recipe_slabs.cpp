#include "segment/recipe_slabs.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <future>
#include <limits>
#include <map>
#include <memory>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/byte_pack.h"
#include "atlas/core/mask_stats.h"
#include "atlas/core/ranks.h"
#include "atlas/core/row_spool.h"
#include "segment/brush.h"
#include "segment/fill_holes.h"
#include "segment/logical.h"
#include "segment/margin.h"
#include "segment/morphology.h"
#include "segment/recipe_preview.h"
#include "segment/recipe_step_support.h"
#include "segment/region_shape.h"
#include "segment/samples.h"
#include "segment/slab_components.h"
#include "segment/slice_interpolation.h"
#include "segment/slice_plane.h"
#include "segment/smoothing.h"

namespace cryoatlas::segment {

namespace {

using Clock = std::chrono::steady_clock;

/// What every stage of one run shares.
struct RunContext {
    Dims dims;
    Geometry geometry;
    bool threaded = true;
    int64_t slabDepth = 64;
    int64_t readBytes = int64_t(64) << 20;
    std::filesystem::path scratchDir;
    Progress* progress = nullptr;
    bool prefixed = false;  ///< an error on its way out already names its step
    /// The processes of the run, each giving the final rows of its part (`core`) of the z range.
    Ranks* ranks = &Ranks::single();
    std::vector<SlabPart> parts;
    SlabPart core;

    bool shared() const { return ranks->size() > 1; }
    Geometry rowsGeometry(int64_t z0) const { return subGridGeometry(geometry, {0, 0, z0}); }
    Mask emptyRows(int64_t z0, int64_t z1) const {
        return Mask({dims[0], dims[1], z1 - z0}, rowsGeometry(z0));
    }
};

int64_t sliceWords(const Mask& m) { return m.wordsPerRow() * m.dim(1); }

/// Rows [from, from + count) of `m` as a mask of their own, with geometry `g`.
Mask copyRows(const Mask& m, int64_t from, int64_t count, const Geometry& g) {
    Mask out = maskRows(m, from, from + count);
    out.geometry() = g;
    return out;
}

/// Rows of a mask of the whole volume, as a function (a region, an entry's mask).
using RowsFunction = MaskRows;

/// One step's stage: the mask after that step, by rows on request, z0 and z1 never decreasing.
class Stage {
public:
    Stage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step)
        : mCtx(ctx), mPrev(prev), mIndex(index), mStep(step), mCache(ctx.emptyRows(0, 0)) {}
    virtual ~Stage() = default;

    /// How far along z this step reads around a row of its output.
    virtual int64_t halo() const { return 0; }
    /// The rows this stage will be asked for: those of the run's part and `reach` rows on each
    /// side, which later steps read around them (rows other processes give, computed here too).
    void setReach(int64_t reach) {
        mReach = reach;
        mBegin = std::max<int64_t>(0, mCtx.core.begin - reach);
        mEnd = std::min(mCtx.dims[2], mCtx.core.end + reach);
        mZ0 = mZ1 = mBegin;
        mCache = mCtx.emptyRows(mBegin, mBegin);
    }

    /// Rows [z0, z1) after this step; valid until the next call.
    const Mask& rows(int64_t z0, int64_t z1) {
        if (z0 < mZ0 || z1 < mZ1 || z0 > z1 || z1 > mCtx.dims[2])
            throw UsageError("rows " + std::to_string(z0) + " .. " + std::to_string(z1) +
                             " asked after rows " + std::to_string(mZ0) + " .. " +
                             std::to_string(mZ1) + " of a stage of a run by slabs");
        if (z1 > mZ1) {
            Mask fresh;
            const auto t0 = Clock::now();
            try {
                fresh = compute(mZ1, z1);
            } catch (const Error&) {
                if (!mStep || mCtx.prefixed) throw;
                mCtx.prefixed = true;
                rethrowWithPrefix(stepPrefix(mIndex, *mStep));
            }
            mSeconds += std::chrono::duration<double>(Clock::now() - t0).count();
            mVoxels += voxelsInCore(fresh, mZ1);
            if (z0 == mZ1) {
                mCache = std::move(fresh);
            } else {
                Mask next = Mask::uninitialised({mCtx.dims[0], mCtx.dims[1], z1 - z0},
                                                mCtx.rowsGeometry(z0));
                const int64_t words = sliceWords(next);
                int64_t from = z0;
                if (z0 < mZ1) {
                    std::memcpy(next.words(), mCache.words() + (z0 - mZ0) * words,
                                size_t((mZ1 - z0) * words) * sizeof(uint64_t));
                    from = mZ1;
                }
                std::memcpy(next.words() + (from - z0) * words, fresh.words() + (from - mZ1) * words,
                            size_t((z1 - from) * words) * sizeof(uint64_t));
                mCache = std::move(next);
            }
            mZ0 = z0;
            mZ1 = z1;
        } else if (z0 > mZ0) {
            mCache = copyRows(mCache, z0 - mZ0, mZ1 - z0, mCtx.rowsGeometry(z0));
            mZ0 = z0;
        }
        mCache.geometry() = mCtx.rowsGeometry(z0);
        return mCache;
    }

    /// Voxels of the rows of the run's part (the whole volume with one process).
    int64_t voxels() const { return mVoxels; }
    /// Time in compute(), the stages before it included.
    double seconds() const { return mSeconds; }
    virtual std::string note() const { return {}; }
    virtual int64_t componentCount() const { return -1; }

protected:
    /// The fresh rows [z0, z1), z0 being where the previous call ended.
    virtual Mask compute(int64_t z0, int64_t z1) = 0;

    /// In a catch block: the error in flight, its message prefixed with this step unless an
    /// earlier step already named itself (as rows() prefixes what it lets through).
    std::exception_ptr failureWithStep() {
        if (!mStep || mCtx.prefixed) return std::current_exception();
        mCtx.prefixed = true;
        try {
            rethrowWithPrefix(stepPrefix(mIndex, *mStep));
        } catch (...) {
            return std::current_exception();
        }
        return std::current_exception();
    }

    /// Rows [z0, z1) of the stage before, copied (to be changed in place).
    Mask before(int64_t z0, int64_t z1) {
        const Mask& p = mPrev->rows(z0, z1);
        return copyRows(p, 0, z1 - z0, p.geometry());
    }

    RunContext& mCtx;
    Stage* mPrev;
    int64_t mReach = 0;
    int64_t mBegin = 0, mEnd = 0;  ///< the rows asked of this stage (setReach)

private:
    int64_t voxelsInCore(const Mask& rows, int64_t z0) const {
        const int64_t a = std::max(z0, mCtx.core.begin);
        const int64_t b = std::min(z0 + rows.dim(2), mCtx.core.end);
        if (a >= b) return 0;
        if (a == z0 && b == z0 + rows.dim(2)) return rows.count();
        return maskRows(rows, a - z0, b - z0).count();
    }

    size_t mIndex;
    const RecipeStep* mStep;
    Mask mCache;
    int64_t mZ0 = 0, mZ1 = 0;
    int64_t mVoxels = 0;
    double mSeconds = 0;
};

/// The mask a recipe starts from: empty.
class EmptyStage final : public Stage {
public:
    explicit EmptyStage(RunContext& ctx) : Stage(ctx, nullptr, 0, nullptr) {}

protected:
    Mask compute(int64_t z0, int64_t z1) override { return mCtx.emptyRows(z0, z1); }
};

LogicalOp combineOp(CombineMode mode) {
    switch (mode) {
        case CombineMode::Union: return LogicalOp::Union;
        case CombineMode::Intersect: return LogicalOp::Intersect;
        default: return LogicalOp::Subtract;
    }
}

/// The source by fixed blocks of some slices from the first row a stage is asked for (0 with one
/// process), each read once, the next one read ahead on another thread while the current one is
/// classified (a sweep asks for blocks in order), into two buffers that are reused, and the
/// kernel told of the 256 MB after them. Blocks hold about SlabRunOptions::readBytes (64 MB), not
/// a whole slab: this VM fills every fresh page on its first touch, at about 0.6 GB/s, so two
/// buffers of 64 slices of 1024 x 1024 colour cost 0.7 s of kernel time in each process; blocks of
/// 16 MB cost less again but read a cold source at 0.8 of 64 MB blocks' rate.
class SourceBlocks {
public:
    SourceBlocks(SlabReader& reader, const RunContext& ctx) : mReader(reader), mCtx(ctx) {
        // The largest divisor of slabDepth within the size, so no block spans two slabs.
        const int64_t sliceBytes =
            std::max<int64_t>(1, ctx.dims[0] * ctx.dims[1] * int64_t(voxelBytes(reader.type())));
        const int64_t fit = std::max<int64_t>(1, ctx.readBytes / sliceBytes);
        for (mDepth = std::min(fit, ctx.slabDepth); ctx.slabDepth % mDepth != 0;) --mDepth;
        mHintSlices = std::max<int64_t>(mDepth, kHintBytes / sliceBytes);
    }
    ~SourceBlocks() {
        if (mAhead.valid()) mAhead.wait();
    }
    /// The rows the blocks cover: block k starts at begin + k * depth(); none reaches past end.
    void setRange(int64_t begin, int64_t end) {
        mOrigin = begin;
        mEnd = end;
    }
    int64_t depth() const { return mDepth; }

    /// Block k, reading block k + 1 ahead when `readNext`.
    const AnyVolume& block(int64_t k, bool readNext) {
        if (mAhead.valid()) mAhead.get();  // the read ahead is done (rethrows its error)
        if (mCurrentHolds != k) {
            if (mNextHolds == k) {
                std::swap(mCurrent, mNext);
                std::swap(mCurrentHolds, mNextHolds);
            } else {
                readInto(mCurrent, k);
                mCurrentHolds = k;
            }
        }
        if (readNext && mOrigin + (k + 1) * mDepth < mEnd && mNextHolds != k + 1) {
            // The blocks after the next one, about kHintBytes of them, fetched by the kernel in
            // the background: with a file on a disk, one block in flight at a time reads at a
            // fraction of its bandwidth.
            // Hinted again when less than half of that is left ahead, on the reading thread:
            // the kernel allocates the pages in the caller's time.
            const int64_t from = mOrigin + (k + 2) * mDepth;
            int64_t hintFrom = 0, hintTo = 0;
            if (from + mHintSlices / 2 >= mHintedTo && mHintedTo < mEnd) {
                hintFrom = std::max(from, mHintedTo);
                hintTo = mHintedTo = std::min(mEnd, from + mHintSlices);
            }
            mNextHolds = k + 1;
            mAhead = std::async(std::launch::async, [this, k, hintFrom, hintTo] {
                readInto(mNext, k + 1);
                if (hintFrom < hintTo) mReader.willNeed(hintFrom, hintTo);
            });
        }
        return *mCurrent;
    }

private:
    void readInto(std::optional<AnyVolume>& buf, int64_t k) {
        const int64_t z0 = mOrigin + k * mDepth, n = std::min(mDepth, mEnd - z0);
        if (!buf || dimsOf(*buf)[2] != n)
            buf = makeVolume(mReader.type(), {mCtx.dims[0], mCtx.dims[1], n});
        mReader.read(z0, *buf, Progress::none(), mCtx.threaded);
        geometryOf(*buf) = mCtx.rowsGeometry(z0);
    }

    SlabReader& mReader;
    const RunContext& mCtx;
    static constexpr int64_t kHintBytes = int64_t(256) << 20;
    int64_t mDepth = 1;
    int64_t mHintSlices = 1;
    int64_t mHintedTo = 0;  ///< the slices hinted so far end here
    int64_t mOrigin = 0, mEnd = 0;
    std::optional<AnyVolume> mCurrent, mNext;
    int64_t mCurrentHolds = -1, mNextHolds = -1;  ///< the block each buffer holds
    std::future<void> mAhead;
};

/// Classification of the source's rows, combined with the mask before. The source is
/// classified by slabs of slabDepth rows, each once, block by block of the source
/// (SourceBlocks); the last slab is kept for the next rows asked for.
class ClassifyStage final : public Stage {
public:
    ClassifyStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step,
                  const ClassifyStep& s, SlabReader& source, EllipsoidSet set,
                  std::optional<VoxelBox> within)
        : Stage(ctx, prev, index, step), mSpec(s), mSource(source, ctx), mSet(std::move(set)),
          mWithin(within) {}

protected:
    Mask compute(int64_t z0, int64_t z1) override {
        Mask out = before(z0, z1);
        Mask c = Mask::uninitialised({mCtx.dims[0], mCtx.dims[1], z1 - z0}, out.geometry());
        const int64_t words = sliceWords(c), depth = mCtx.slabDepth;
        mSource.setRange(mBegin, mEnd);
        for (int64_t k = (z0 - mBegin) / depth; mBegin + k * depth < z1; ++k) {
            const Mask& b = slab(k);
            const int64_t a = mBegin + k * depth;
            const int64_t from = std::max(z0, a), to = std::min(z1, a + depth);
            std::memcpy(c.words() + (from - z0) * words, b.words() + (from - a) * words,
                        size_t((to - from) * words) * sizeof(uint64_t));
        }
        if (mSpec.mode == CombineMode::Replace) return c;
        combineInPlace(out, c, combineOp(mSpec.mode), mCtx.threaded);
        return out;
    }

private:
    /// The region box after this step, in the coordinates of rows [a, b); none: no region.
    std::optional<VoxelBox> withinRows(int64_t a, int64_t b) const {
        std::optional<VoxelBox> w = mWithin;
        if (w) {
            w->begin[2] = std::clamp<int64_t>(w->begin[2] - a, 0, b - a);
            w->end[2] = std::clamp<int64_t>(w->end[2] - a, w->begin[2], b - a);
        }
        return w;
    }

    /// The classification of slab k; a block outside the box of the region after this step is
    /// not even read (the region clears it).
    const Mask& slab(int64_t k) {
        if (k == mSlab) return mSlabMask;
        const int64_t z0 = mBegin + k * mCtx.slabDepth, z1 = std::min(mEnd, z0 + mCtx.slabDepth);
        mSlab = k;
        mSlabMask = mCtx.emptyRows(z0, z1);
        const int64_t words = sliceWords(mSlabMask), depth = mSource.depth();
        for (int64_t a = z0; a < z1; a += depth) {
            const int64_t b = std::min(z1, a + depth);
            const std::optional<VoxelBox> within = withinRows(a, b);
            if (within && within->empty()) continue;
            const int64_t c = std::min(mEnd, b + depth);
            const std::optional<VoxelBox> next = withinRows(b, std::max(b, c));
            const AnyVolume& source = mSource.block((a - mBegin) / depth, !next || !next->empty());
            const Mask m = mSpec.kind == ClassifyStep::Kind::Ellipsoids
                               ? classify(std::get<Volume<Rgb8>>(source), mSet, mSpec.method,
                                          within, mCtx.threaded)
                               : classifyThreshold(source, mSpec.threshold, within, mCtx.threaded);
            std::memcpy(mSlabMask.words() + (a - z0) * words, m.words(),
                        size_t(m.wordCount()) * sizeof(uint64_t));
        }
        return mSlabMask;
    }

    const ClassifyStep& mSpec;
    SourceBlocks mSource;
    EllipsoidSet mSet;
    std::optional<VoxelBox> mWithin;
    int64_t mSlab = -1;  ///< the slab mSlabMask classifies
    Mask mSlabMask;
};

/// The mask before, combined row by row with rows of another mask of the volume (a region, an
/// entry, an imported label, a brush stroke, slices filled between outlines), or replaced by
/// them (no op).
class CombineStage final : public Stage {
public:
    CombineStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step,
                 RowsFunction other, std::optional<LogicalOp> op, std::string note = {})
        : Stage(ctx, prev, index, step), mOther(std::move(other)), mOp(op), mNote(std::move(note)) {}
    std::string note() const override { return mNote; }

protected:
    Mask compute(int64_t z0, int64_t z1) override {
        Mask out = before(z0, z1);
        if (!mOp) return mOther(z0, z1);
        combineInPlace(out, mOther(z0, z1), *mOp, mCtx.threaded);
        return out;
    }

private:
    RowsFunction mOther;
    std::optional<LogicalOp> mOp;
    std::string mNote;
};

/// A step that reads rows up to `halo` away along z: the whole-volume function on the rows
/// asked for plus their halo, of which the rows asked for are kept.
class LocalStage final : public Stage {
public:
    using Function = std::function<Mask(const Mask& rows, int64_t z0, int64_t z1)>;
    LocalStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step, int64_t halo,
               Function fn)
        : Stage(ctx, prev, index, step), mHalo(halo), mFn(std::move(fn)) {}
    int64_t halo() const override { return mHalo; }

protected:
    Mask compute(int64_t z0, int64_t z1) override {
        const int64_t lo = std::max<int64_t>(0, z0 - mHalo);
        const int64_t hi = std::min(mCtx.dims[2], z1 + mHalo);
        const Mask out = mFn(mPrev->rows(lo, hi), lo, hi);
        return copyRows(out, z0 - lo, z1 - z0, mCtx.rowsGeometry(z0));
    }

private:
    int64_t mHalo;
    Function mFn;
};

/// A polygon edit: only rows that its plane crosses change.
class PolygonStage final : public Stage {
public:
    PolygonStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step,
                 const EditStep& s)
        : Stage(ctx, prev, index, step), mPlane(s.plane),
          mOp(s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract),
          mSlice(rasterizePolygon(s.polygon, s.plane, ctx.dims, "polygon")) {}

protected:
    Mask compute(int64_t z0, int64_t z1) override {
        Mask out = before(z0, z1);
        SlicePlane plane = mPlane;
        Mask part;
        if (plane.axis == 2) {
            if (plane.index < z0 || plane.index >= z1) return out;
            plane.index -= z0;
            part = mSlice;
        } else {
            // The plane's rows v = z0 .. z1 - 1 (v is z on x and y planes).
            part = Mask({mSlice.dim(0), z1 - z0, 1});
            std::memcpy(part.words(), mSlice.row(z0, 0),
                        size_t((z1 - z0) * mSlice.wordsPerRow()) * sizeof(uint64_t));
        }
        Mask current = extractSlice(out, plane);
        combineInPlace(current, part, mOp, false);
        insertSlice(out, plane, current);
        return out;
    }

private:
    SlicePlane mPlane;
    LogicalOp mOp;
    Mask mSlice;  ///< the polygon on its whole plane
};

/// A step that needs the whole mask before it: two passes over fixed slabs (see the file
/// comment), the first spooling its input. With several processes, each scans the slabs of its
/// own part, the parts' summaries are merged on every process (the one collective of the step,
/// which also carries any failure), and pass 2 serves the rows this process is asked for, which
/// reach past its part into slabs that other processes scanned.
class GlobalStage : public Stage {
public:
    GlobalStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step)
        : Stage(ctx, prev, index, step), mSpool(ctx.scratchDir) {}

protected:
    virtual void scan(const Mask& slab, int64_t z0) = 0;
    virtual Mask select(const Mask& slab, int64_t z0) = 0;
    /// Of a part: what merge() needs; merge(): every part's, in z order.
    virtual std::string summary() const = 0;
    virtual void merge(const std::vector<std::string>& summaries) = 0;

    /// Rows [z0, z1) of the input, from the spool (only once every slab was scanned).
    Mask spooledRows(int64_t z0, int64_t z1) const {
        Mask rows = Mask::uninitialised({mCtx.dims[0], mCtx.dims[1], z1 - z0}, mCtx.rowsGeometry(z0));
        const int64_t words = sliceWords(rows);
        mSpool.read(uint64_t((z0 - mBegin) * words) * sizeof(uint64_t), rows.words(),
                    size_t(rows.wordCount()) * sizeof(uint64_t));
        return rows;
    }

    Mask compute(int64_t z0, int64_t z1) override {
        if (!mScanned) scanAll();
        Mask out = Mask::uninitialised({mCtx.dims[0], mCtx.dims[1], z1 - z0}, mCtx.rowsGeometry(z0));
        const int64_t words = sliceWords(out);
        const auto first = std::upper_bound(mBounds.begin(), mBounds.end(), z0) - 1;
        for (auto k = first; k + 1 != mBounds.end() && *k < z1; ++k) {
            const int64_t a = *k, b = *(k + 1);
            if (a != mSelectedAt) {
                mSelected = select(spooledRows(a, b), a);
                mSelectedAt = a;
            }
            const int64_t from = std::max(a, z0), to = std::min(b, z1);
            std::memcpy(out.words() + (from - z0) * words, mSelected.words() + (from - a) * words,
                        size_t((to - from) * words) * sizeof(uint64_t));
        }
        return out;
    }

private:
    /// The slabs' bounds over the rows this stage is asked for. Every slab of a part is scanned
    /// by its process, so the bounds are those of one grid that all processes share: slabDepth
    /// slices from each part's start, cut at every part's ends and at the rows `reach` away from
    /// them, which is where this process's rows start and end.
    std::vector<int64_t> slabBounds() const {
        std::vector<int64_t> cuts;
        const int64_t reach = mReach;
        for (const SlabPart& p : mCtx.parts) {
            for (int64_t z = p.begin; z < p.end; z += mCtx.slabDepth) cuts.push_back(z);
            for (int64_t z : {p.end, p.begin - reach, p.end + reach})
                cuts.push_back(std::clamp<int64_t>(z, 0, mCtx.dims[2]));
        }
        std::sort(cuts.begin(), cuts.end());
        cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
        std::vector<int64_t> out;
        for (int64_t z : cuts)
            if (z >= mBegin && z <= mEnd) out.push_back(z);
        return out;
    }

    bool inCore(int64_t a) const { return a >= mCtx.core.begin && a < mCtx.core.end; }

    void scanAll() {
        mBounds = slabBounds();
        std::exception_ptr failure;
        try {
            for (size_t k = 0; k + 1 < mBounds.size(); ++k) {
                if (mCtx.progress) mCtx.progress->checkCancelled();
                const int64_t a = mBounds[k], b = mBounds[k + 1];
                const Mask& m = mPrev->rows(a, b);
                mSpool.append(m.words(), size_t(m.wordCount()) * sizeof(uint64_t));
                if (inCore(a)) scan(m, a);
            }
        } catch (...) {
            failure = failureWithStep();
        }
        if (mCtx.shared()) {
            std::vector<std::string> all;
            try {
                all = agree(*mCtx.ranks, failure ? std::string() : summary(), failure);
            } catch (...) {
                mCtx.prefixed = true;  // every process throws the same, prefixed error
                throw;
            }
            merge(all);
        } else if (failure) {
            std::rethrow_exception(failure);
        }
        mScanned = true;
    }

    RowSpool mSpool;
    bool mScanned = false;
    std::vector<int64_t> mBounds;
    int64_t mSelectedAt = -1;
    Mask mSelected;
};

/// The part a global step's union-find scans here: none (the whole volume) with one process.
std::optional<SlabPart> partOf(const RunContext& ctx) {
    if (!ctx.shared()) return std::nullopt;
    return ctx.core;
}

class ComponentsStage final : public GlobalStage {
public:
    ComponentsStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step,
                    const ComponentChoice& choice)
        : GlobalStage(ctx, prev, index, step),
          mComponents(ctx.dims, ctx.geometry, choice, ctx.threaded, partOf(ctx)) {}
    int64_t componentCount() const override { return mComponents.componentCount(); }

protected:
    void scan(const Mask& slab, int64_t z0) override { mComponents.scan(slab, z0); }
    std::string summary() const override { return mComponents.summary(); }
    void merge(const std::vector<std::string>& all) override { mComponents.merge(all); }
    Mask select(const Mask& slab, int64_t z0) override { return mComponents.select(slab, z0); }

private:
    SlabComponents mComponents;
};

class FillHolesStage final : public GlobalStage {
public:
    FillHolesStage(RunContext& ctx, Stage* prev, size_t index, const RecipeStep* step,
                   Connectivity background, RowsFunction region)
        : GlobalStage(ctx, prev, index, step),
          mFill(ctx.dims, background, ctx.threaded, partOf(ctx)),
          mRegion(std::move(region)) {}

protected:
    void scan(const Mask& slab, int64_t z0) override {
        const std::optional<Mask> r = regionOf(slab, z0);
        mFill.scan(slab, z0, r ? &*r : nullptr);
    }
    Mask select(const Mask& slab, int64_t z0) override {
        const std::optional<Mask> r = regionOf(slab, z0);
        return mFill.fill(slab, z0, r ? &*r : nullptr);
    }
    std::string summary() const override { return mFill.summary(); }
    void merge(const std::vector<std::string>& all) override { mFill.merge(all); }

private:
    std::optional<Mask> regionOf(const Mask& slab, int64_t z0) const {
        if (!mRegion) return std::nullopt;
        return mRegion(z0, z0 + slab.dim(2));
    }
    SlabHoleFill mFill;
    RowsFunction mRegion;
};

/// The slices between key slices along z (slice_interpolation.h), of a mask given whole as the
/// rows [z0, z0 + keys.dim(2)) that hold every key: interpolation along z works slice by slice,
/// so the rows from the first key to the last are all it needs.
struct FilledRows {
    int64_t z0 = 0;
    Mask filled;  ///< empty when there are fewer than 2 keys
    /// Rows [a, b) of the filled slices (empty outside them) as a mask of those rows.
    Mask rows(const RunContext& ctx, int64_t a, int64_t b) const {
        Mask out = ctx.emptyRows(a, b);
        const int64_t from = std::max(a, z0), to = std::min(b, z0 + filled.dim(2));
        if (from < to) setMaskRows(out, maskRows(filled, from - z0, to - z0), from - a);
        return out;
    }
};

/// Fill-between-slices of the mask itself (no outlines): the key slices are the mask's non-empty
/// z slices, known after a pass over it; the rows from the first key to the last are then read
/// back from the spool and interpolated once. The step adds the filled slices to the mask.
class FillBetweenStage final : public GlobalStage {
public:
    using GlobalStage::GlobalStage;

protected:
    void scan(const Mask& slab, int64_t z0) override {
        const int64_t words = sliceWords(slab);
        for (int64_t z = 0; z < slab.dim(2); ++z) {
            const uint64_t* w = slab.words() + z * words;
            if (std::any_of(w, w + words, [](uint64_t v) { return v != 0; })) {
                mFirst = std::min(mFirst, z0 + z);
                mLast = std::max(mLast, z0 + z);
            }
        }
    }
    Mask select(const Mask& slab, int64_t z0) override {
        if (!mInterpolated) {
            if (mFirst < mLast) {
                mFilled.z0 = mFirst;
                mFilled.filled = interpolateSlices(spooledRows(mFirst, mLast + 1), 2, mCtx.threaded);
            }
            mInterpolated = true;
        }
        Mask out = copyRows(slab, 0, slab.dim(2), slab.geometry());
        if (!mFilled.filled.empty())
            combineInPlace(out, mFilled.rows(mCtx, z0, z0 + slab.dim(2)), LogicalOp::Union,
                           mCtx.threaded);
        return out;
    }

    // Refused with several processes (SlabRun), so never called.
    std::string summary() const override { return {}; }
    void merge(const std::vector<std::string>&) override {}

private:
    int64_t mFirst = std::numeric_limits<int64_t>::max(), mLast = -1;
    bool mInterpolated = false;
    FilledRows mFilled;
};

/// One plane of a colour source, read by slabs, as a volume of that plane alone (index 0).
Volume<Rgb8> planeVolume(SlabReader& reader, const SlicePlane& plane, int64_t slabDepth,
                         bool threaded) {
    const Dims& d = reader.dims();
    if (plane.axis == 2) {
        AnyVolume v = makeVolume(VoxelType::Rgb8, {d[0], d[1], 1});
        reader.read(plane.index, v, Progress::none(), threaded);
        return std::get<Volume<Rgb8>>(std::move(v));
    }
    Dims pd = d;
    pd[size_t(plane.axis)] = 1;
    Volume<Rgb8> out(pd);
    for (int64_t z0 = 0; z0 < d[2]; z0 += slabDepth) {
        AnyVolume v = makeVolume(VoxelType::Rgb8, {d[0], d[1], std::min(slabDepth, d[2] - z0)});
        reader.read(z0, v, Progress::none(), threaded);
        const auto& slab = std::get<Volume<Rgb8>>(v);
        for (int64_t z = 0; z < slab.dim(2); ++z)
            for (int64_t y = 0; y < d[1]; ++y)
                for (int64_t x = 0; x < d[0]; ++x)
                    if ((plane.axis == 0 ? x : y) == plane.index)
                        out(plane.axis == 0 ? 0 : x, plane.axis == 0 ? y : 0, z0 + z) = slab(x, y, z);
    }
    return out;
}

/// Builds the pipeline of a recipe and sweeps it.
class SlabRun {
public:
    SlabRun(const Recipe& recipe, RecipeResolver& resolver, const SlabRunOptions& options,
            RecipeResult& out)
        : mRecipe(recipe), mResolver(resolver), mOut(out),
          mSource(resolver.sourceSlabs(recipe.source)) {
        mCtx.dims = mSource->dims();
        mCtx.geometry = mSource->geometry();
        mCtx.threaded = options.threaded;
        mCtx.slabDepth = options.slabDepth;
        mCtx.readBytes = options.readBytes;
        mCtx.scratchDir = options.scratchDir;
        mCtx.progress = options.progress;
        if (options.ranks) mCtx.ranks = options.ranks;
        const int n = mCtx.ranks->size();
        const int64_t nz = mCtx.dims[2];
        if (n > 1 && nz < n)
            throw UsageError("a run shared by " + std::to_string(n) + " processes needs at least " +
                             std::to_string(n) + " slices, one per process; source '" +
                             recipe.source.name + "' has " + std::to_string(nz));
        for (int r = 0; r < n; ++r)
            mCtx.parts.push_back({nz * r / n, nz * (r + 1) / n});
        mCtx.core = mCtx.parts[size_t(mCtx.ranks->rank())];
        mStages.push_back(std::make_unique<EmptyStage>(mCtx));
    }

    /// After the last add(): how far around its part's rows each stage is asked (the halos of
    /// the local steps after it, added up).
    void setReaches() {
        int64_t reach = 0;
        for (size_t k = mStages.size(); k-- > 0;) {
            mStages[k]->setReach(reach);
            reach += mStages[k]->halo();
        }
    }

    /// The voxels each stage gave of this process's part, for steps 0 .. count - 1.
    std::vector<int64_t> voxels(size_t count) const {
        std::vector<int64_t> out;
        for (size_t i = 0; i < count; ++i) out.push_back(mStages[i + 1]->voxels());
        return out;
    }

    void add(size_t i) {
        const RecipeStep& step = mRecipe.steps[i];
        const RecipeStep* next = i + 1 < mRecipe.steps.size() ? &mRecipe.steps[i + 1] : nullptr;
        try {
            mStages.push_back(std::visit([&](const auto& s) { return stage(i, &step, next, s); }, step));
        } catch (const Error&) {
            rethrowWithPrefix(stepPrefix(i, step));
        }
    }

    Stage& last() { return *mStages.back(); }
    const RunContext& context() const { return mCtx; }

    /// The step reports, with each step's voxels of the whole volume (`voxels`, summed over
    /// the processes' parts).
    void report(size_t count, const std::vector<int64_t>& voxels) {
        const double voxelVolume = mCtx.geometry.voxelVolumeMm3();
        for (size_t i = 0; i < count; ++i) {
            const Stage& s = *mStages[i + 1];
            StepReport r;
            r.index = i;
            r.op = stepOp(mRecipe.steps[i]);
            r.step = describeStep(mRecipe.steps[i]);
            r.seconds = std::max(0.0, s.seconds() - mStages[i]->seconds());
            r.voxels = voxels[i];
            r.volumeMm3 = double(r.voxels) * voxelVolume;
            r.note = s.note();
            if (s.componentCount() >= 0) mOut.componentCount = s.componentCount();
            mOut.steps.push_back(std::move(r));
        }
        mOut.stepsRun = count;
    }

private:
    using StagePtr = std::unique_ptr<Stage>;
    Stage* prev() { return mStages.back().get(); }

    /// A local step, with the halo along z that previews use for it too (recipe_preview.h).
    StagePtr local(size_t i, const RecipeStep* step, LocalStage::Function fn) {
        const int64_t halo = (*stepHalo(*step, mCtx.geometry.spacing))[2];
        return std::make_unique<LocalStage>(mCtx, prev(), i, step, halo, std::move(fn));
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep* next, const ClassifyStep& s) {
        const VoxelType type = mSource->type();
        EllipsoidSet set;
        switch (s.kind) {
            case ClassifyStep::Kind::Ellipsoids: {
                if (type != VoxelType::Rgb8)
                    throw InputError("ellipsoids classify colour, but source '" +
                                     mRecipe.source.name + "' is " +
                                     std::string(voxelTypeName(type)) + "; use a threshold");
                StepFits fits = fitColourClasses(s, i, [&](const Outline& o, const std::string& of) {
                    SlabReader& r = outlineSource(o, of);
                    validatePlane(o.plane, r.dims(), of);
                    Outline local = o;
                    local.plane.index = 0;
                    return collectSamples(planeVolume(r, o.plane, mCtx.slabDepth, mCtx.threaded),
                                          {local}, of);
                });
                for (const EllipsoidFit& fit : fits.fits) {
                    set.ellipsoids.push_back(fit.ellipsoid);
                    mOut.ellipsoids.ellipsoids.push_back(fit.ellipsoid);
                }
                mOut.fits.push_back(std::move(fits));
                break;
            }
            case ClassifyStep::Kind::Threshold:
                if (type == VoxelType::Rgb8)
                    throw InputError("a threshold classifies a scalar, but source '" +
                                     mRecipe.source.name + "' is colour; use ellipsoids");
                break;
            case ClassifyStep::Kind::Imported: {
                // The label file is read whole, as entries on another grid are.
                auto mask = std::make_shared<const Mask>(importedOnGrid(
                    mResolver, s.imported, mCtx.dims, mCtx.geometry, mRecipe.source.name));
                std::optional<LogicalOp> op;
                if (s.mode != CombineMode::Replace) op = combineOp(s.mode);
                return std::make_unique<CombineStage>(
                    mCtx, prev(), i, step,
                    [mask](int64_t z0, int64_t z1) { return maskRows(*mask, z0, z1); }, op);
            }
        }
        return std::make_unique<ClassifyStage>(mCtx, prev(), i, step, s, *mSource, std::move(set),
                                               boxOfVoxelRegion(next, mCtx.dims));
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const RegionStep& s) {
        const Dims dims = mCtx.dims;
        const Geometry g = mCtx.geometry;
        RowsFunction region;
        std::string note;
        switch (s.kind) {
            case RegionStep::Kind::VoxelBox:
                region = [=](int64_t z0, int64_t z1) {
                    return voxelBoxRegion(dims, g, s.voxelMin, s.voxelMax, {z0, z1});
                };
                break;
            case RegionStep::Kind::WorldBox:
                region = [=](int64_t z0, int64_t z1) {
                    return worldBoxRegion(dims, g, s.a, s.b, {z0, z1});
                };
                break;
            case RegionStep::Kind::Sphere:
                region = [=](int64_t z0, int64_t z1) {
                    return sphereRegion(dims, g, s.a, s.radius, {z0, z1});
                };
                break;
            case RegionStep::Kind::Cylinder:
                region = [=](int64_t z0, int64_t z1) {
                    return cylinderRegion(dims, g, s.a, s.b, s.radius, {z0, z1});
                };
                break;
            case RegionStep::Kind::Inside: region = entryRows(s.inside, note); break;
        }
        mRegion = region;
        return std::make_unique<CombineStage>(mCtx, prev(), i, step, region, LogicalOp::Intersect,
                                              note);
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const MorphologyStep& s) {
        const bool threaded = mCtx.threaded;
        return local(i, step, [s, threaded](const Mask& m, int64_t, int64_t) {
                         return applyMorphology(m, s.op, s.element, threaded);
                     });
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const MarginStep& s) {
        const bool threaded = mCtx.threaded;
        return local(i, step, [s, threaded](const Mask& m, int64_t, int64_t) {
                         return marginMask(m, s.distanceMm, threaded);
                     });
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const HollowStep& s) {
        const bool threaded = mCtx.threaded;
        return local(i, step, [s, threaded](const Mask& m, int64_t, int64_t) {
                         return hollowMask(m, s.thicknessMm, s.side, threaded);
                     });
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const SmoothStep& s) {
        const bool threaded = mCtx.threaded;
        if (s.method == SmoothStep::Method::Gaussian) {
            return local(i, step, [s, threaded](const Mask& m, int64_t, int64_t) {
                             return gaussianMask(m, s.sigmaMm, threaded);
                         });
        }
        const std::array<int64_t, 3> r = medianRadius(s.radius, s.unit, mCtx.geometry.spacing);
        return local(i, step, [r, threaded](const Mask& m, int64_t, int64_t) {
            return medianMask(m, r, threaded);
        });
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const FillHolesStep& s) {
        const bool threaded = mCtx.threaded;
        const RowsFunction region = mRegion;
        if (!s.axis)
            return std::make_unique<FillHolesStage>(mCtx, prev(), i, step, s.background, region);
        if (*s.axis != 2)
            throw InputError("hole filling in " + axisName(*s.axis) +
                             " slices is not run by slabs yet (z slices are); run the recipe on "
                             "the whole volume");
        // Each z slice is filled alone: no halo.
        return std::make_unique<LocalStage>(
            mCtx, prev(), i, step, 0, [s, region, threaded](const Mask& m, int64_t z0, int64_t z1) {
                const std::optional<Mask> r =
                    region ? std::optional<Mask>(region(z0, z1)) : std::nullopt;
                return fillHolesPerSlice(m, 2, s.background, r ? &*r : nullptr, threaded);
            });
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const ComponentsStep& s) {
        return std::make_unique<ComponentsStage>(mCtx, prev(), i, step,
                                                 componentChoiceOf(s, mCtx.geometry.voxelVolumeMm3()));
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const LogicalStep& s) {
        std::string note;
        RowsFunction rows = entryRows(s.entry, note);
        return std::make_unique<CombineStage>(mCtx, prev(), i, step, std::move(rows), s.op, note);
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const EditStep& s) {
        if (s.kind == EditStep::Kind::Polygon)
            return std::make_unique<PolygonStage>(mCtx, prev(), i, step, s);
        BrushStroke stroke = s.brush;
        if (s.brushInMm) {
            const glm::dmat4 voxelFromWorld = mCtx.geometry.voxelFromWorld();
            for (glm::dvec3& p : stroke.points) p = glm::dvec3(voxelFromWorld * glm::dvec4(p, 1.0));
        }
        const Dims dims = mCtx.dims;
        const Geometry g = mCtx.geometry;
        const bool threaded = mCtx.threaded;
        return std::make_unique<CombineStage>(
            mCtx, prev(), i, step,
            [stroke, dims, g, threaded](int64_t z0, int64_t z1) {
                return brushMask(stroke, dims, g, threaded, {z0, z1});
            },
            s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract);
    }

    StagePtr stage(size_t i, const RecipeStep* step, const RecipeStep*, const FillBetweenStep& s) {
        if (s.axis != 2)
            throw InputError("fill-between-slices along " + axisName(s.axis) +
                             " is not run by slabs yet (along z it is); run the recipe on the "
                             "whole volume");
        if (s.outlines.empty()) {
            if (mCtx.shared())
                throw InputError("fill-between-slices of the mask's own slices is not run across "
                                 "processes yet (between outlines it is); run the recipe in one "
                                 "process");
            return std::make_unique<FillBetweenStage>(mCtx, prev(), i, step);
        }
        // The key outlines, on z slices, rasterised into the rows from the first to the last.
        int64_t first = mCtx.dims[2], last = -1;
        std::vector<Mask> slices;
        for (size_t k = 0; k < s.outlines.size(); ++k) {
            const Outline& o = s.outlines[k];
            slices.push_back(rasterizePolygon(o.polygon, o.plane, mCtx.dims,
                                              "outlines[" + std::to_string(k) + "]"));
            if (o.plane.axis != 2)
                throw InputError("outlines[" + std::to_string(k) + "] is on an " +
                                 axisName(o.plane.axis) + " slice; interpolating along z by slabs "
                                 "takes key outlines on z slices");
            first = std::min(first, o.plane.index);
            last = std::max(last, o.plane.index);
        }
        Mask keys = mCtx.emptyRows(first, last + 1);
        for (size_t k = 0; k < s.outlines.size(); ++k) {
            const SlicePlane plane{2, s.outlines[k].plane.index - first};
            Mask current = extractSlice(keys, plane);
            combineInPlace(current, slices[k], LogicalOp::Union, false);
            insertSlice(keys, plane, current);
        }
        auto filled = std::make_shared<FilledRows>();
        filled->z0 = first;
        filled->filled = interpolateSlices(keys, 2, mCtx.threaded);
        const RunContext* ctx = &mCtx;
        return std::make_unique<CombineStage>(
            mCtx, prev(), i, step,
            [filled, ctx](int64_t z0, int64_t z1) { return filled->rows(*ctx, z0, z1); },
            s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract);
    }

    /// An entry's mask on the source's grid, by rows (RecipeResolver::entryRows).
    RowsFunction entryRows(const EntryRef& ref, std::string& note) {
        return mResolver.entryRows(ref, mCtx.dims, mCtx.geometry, mCtx.threaded, note);
    }

    SlabReader& outlineSource(const Outline& o, const std::string& field) {
        if (o.source.empty() || o.source == mRecipe.source.name) return *mSource;
        for (const SourceRef& ref : mRecipe.sources)
            if (ref.name == o.source) {
                auto& r = mOutlineSources[ref.name];
                if (!r) r = mResolver.sourceSlabs(ref);
                if (r->type() != VoxelType::Rgb8)
                    throw InputError(field + ": source '" + o.source + "' is " +
                                     std::string(voxelTypeName(r->type())) +
                                     ", not colour; outlines sample colour triples");
                return *r;
            }
        throw InputError(field + ": source '" + o.source + "' is not pinned in the recipe's sources");
    }

    const Recipe& mRecipe;
    RecipeResolver& mResolver;
    RecipeResult& mOut;
    std::unique_ptr<SlabReader> mSource;
    std::map<std::string, std::unique_ptr<SlabReader>> mOutlineSources;
    RunContext mCtx;
    std::vector<StagePtr> mStages;
    RowsFunction mRegion;  ///< the last region, the border 3-D hole filling does not cross
};

/// With several processes: each sweeps its part; rank 0 takes its own rows, then every other
/// part's in rank order as its process sends them once done (they wait in a spool there), so
/// rank 0 hashes and writes every row in z order. A failure anywhere reaches every process in
/// the final agree(), which also sums the step voxel counts of the parts.
std::vector<int64_t> sweepParts(SlabRun& run, const RunContext& ctx, size_t count,
                                const std::function<void(const Mask&, int64_t)>& take) {
    Ranks& ranks = *ctx.ranks;
    const int me = ranks.rank();
    const int64_t depth = ctx.slabDepth;
    auto forEachSlab = [&](const SlabPart& p, auto&& fn) {
        for (int64_t z0 = p.begin; z0 < p.end; z0 += depth) fn(z0, std::min(p.end, z0 + depth));
    };
    std::exception_ptr failure;
    RowSpool spool(me == 0 ? std::filesystem::path() : ctx.scratchDir);
    try {
        forEachSlab(ctx.core, [&](int64_t z0, int64_t z1) {
            const Mask& rows = run.last().rows(z0, z1);
            if (me == 0)
                take(rows, z0);
            else
                spool.append(rows.words(), size_t(rows.wordCount()) * sizeof(uint64_t));
        });
    } catch (...) {
        failure = std::current_exception();
    }
    if (me != 0) {
        BytePacker header;
        header.put(failure ? packFailure(failure) : std::string());
        ranks.send(0, header.take());
        if (!failure) {
            uint64_t offset = 0;
            const size_t sliceBytes = size_t(sliceWords(ctx.emptyRows(0, 1))) * sizeof(uint64_t);
            forEachSlab(ctx.core, [&](int64_t z0, int64_t z1) {
                std::string bytes(sliceBytes * size_t(z1 - z0), '\0');
                spool.read(offset, bytes.data(), bytes.size());
                offset += bytes.size();
                ranks.send(0, bytes);
            });
        }
    } else {
        for (int r = 1; r < ranks.size(); ++r) {
            const std::string header = ranks.receive(r);
            ByteUnpacker u(header);
            const std::string remote = u.getString();
            if (!remote.empty()) {
                if (!failure) try {
                        throwPackedFailure(remote);
                    } catch (...) {
                        failure = std::current_exception();
                    }
                continue;
            }
            forEachSlab(ctx.parts[size_t(r)], [&](int64_t z0, int64_t z1) {
                const std::string bytes = ranks.receive(r);  // received even after a failure
                if (failure) return;
                Mask rows = Mask::uninitialised({ctx.dims[0], ctx.dims[1], z1 - z0},
                                                ctx.rowsGeometry(z0));
                if (bytes.size() != size_t(rows.wordCount()) * sizeof(uint64_t))
                    throw UsageError("rank " + std::to_string(r) + " sent " +
                                     std::to_string(bytes.size()) + " bytes for rows " +
                                     std::to_string(z0) + " .. " + std::to_string(z1));
                std::memcpy(rows.words(), bytes.data(), bytes.size());
                try {
                    take(rows, z0);
                } catch (...) {
                    failure = std::current_exception();
                }
            });
        }
    }
    BytePacker voxels;
    voxels.put(run.voxels(count));
    std::vector<int64_t> total(count, 0);
    for (const std::string& part : agree(ranks, voxels.take(), failure)) {
        ByteUnpacker u(part);
        const std::vector<int64_t> v = u.getVector<int64_t>();
        for (size_t i = 0; i < count; ++i) total[i] += v[i];
    }
    return total;
}

}  // namespace

RecipeResult runRecipeBySlabs(const Recipe& recipe, RecipeResolver& resolver,
                              const MaskRowsSink& sink, const SlabRunOptions& options) {
    checkUntil(recipe, options.until);
    if (options.slabDepth < 1)
        throw InputError("a run by slabs needs slabs of at least 1 slice, got " +
                         std::to_string(options.slabDepth));
    RecipeResult out;
    SlabRun run(recipe, resolver, options, out);
    const size_t count = options.until ? *options.until + 1 : recipe.steps.size();
    for (size_t i = 0; i < count; ++i) run.add(i);
    run.setReaches();

    const RunContext& ctx = run.context();
    const Dims& dims = ctx.dims;
    Progress& progress = options.progress ? *options.progress : Progress::none();
    progress.begin("recipe by slabs", dims[2], "slices");
    Sha256 hash;
    hash.update(maskHashHeader(dims));
    MaskStatsBuilder stats;
    auto take = [&](const Mask& rows, int64_t z0) {
        hash.update(rows.words(), size_t(rows.wordCount()) * sizeof(uint64_t));
        stats.add(rows, z0, options.threaded);
        if (sink) sink(rows, z0);
        progress.advance(rows.dim(2));
    };
    std::vector<int64_t> voxels;
    if (ctx.shared()) {
        voxels = sweepParts(run, ctx, count, take);
    } else {
        for (int64_t z0 = 0; z0 < dims[2]; z0 += options.slabDepth) {
            progress.checkCancelled();
            take(run.last().rows(z0, std::min(dims[2], z0 + options.slabDepth)), z0);
        }
        voxels = run.voxels(count);
    }
    progress.end();
    out.mask = Mask({0, 0, 0}, ctx.geometry);
    if (ctx.ranks->rank() == 0) {
        out.hash = hash.hex();
        out.stats = stats.finish(ctx.geometry);
    }
    run.report(count, voxels);
    return out;
}

}  // namespace cryoatlas::segment
