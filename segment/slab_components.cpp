#include "segment/slab_components.h"

#include <algorithm>

#include "atlas/core/byte_pack.h"
#include "atlas/core/error.h"
#include "segment/component_runs.h"
#include "segment/hole_runs.h"
#include "segment/slab_face_union.h"

namespace cryoatlas::segment {

namespace {

bool inSlab(const VoxelIndex& s, int64_t z0, int64_t depth) {
    return s[2] >= z0 && s[2] < z0 + depth;
}

// Walks a slab's local ids 1..count ascending: face(id, faceIndex) for its face labels (the
// sorted list beside the ids), whole(id) for the components of this slab alone.
template <class Whole, class Face>
void forEachLabel(int64_t count, const SlabFaceUnion::SlabFaces& faces, Whole&& whole,
                  Face&& face) {
    const std::vector<uint32_t>& ids = *faces.localIds;
    size_t k = 0;
    for (int64_t id = 1; id <= count; ++id)
        if (k < ids.size() && int64_t(ids[k]) == id)
            face(id, faces.firstFace + int64_t(k++));
        else
            whole(id);
}

}  // namespace

// The priority queue's "less": a ranks before b, so the top is the worst candidate kept.
bool SlabComponents::WorseLast::operator()(const Candidate& a, const Candidate& b) const {
    return rankedBefore(a.size, a.id, b.size, b.id);
}

SlabComponents::SlabComponents(const Dims& dims, const Geometry& geometry,
                               const ComponentChoice& choice, bool threaded,
                               std::optional<SlabPart> part)
    : mDims(dims), mChoice(choice), mThreaded(threaded) {
    using Mode = ComponentChoice::Mode;
    if (choice.mode == Mode::Seeds || choice.mode == Mode::RemoveSeeds) {
        mSeeds = choiceSeeds(choice, geometry);
        for (const VoxelIndex& s : mSeeds) checkSeedInside(s, dims);
    }
    checkChoiceNumbers(choice);
    mFaces = std::make_unique<SlabFaceUnion>(dims, choice.connectivity, "slab components", part);
    if (mFaces->complete()) decideSpanningComponents();  // no planes: no slabs will come
}

SlabComponents::~SlabComponents() = default;
SlabComponents::SlabComponents(SlabComponents&&) noexcept = default;
SlabComponents& SlabComponents::operator=(SlabComponents&&) noexcept = default;

bool SlabComponents::ranksBySize() const {
    return mChoice.mode == ComponentChoice::Mode::Largest ||
           mChoice.mode == ComponentChoice::Mode::NLargest;
}

void SlabComponents::offer(int64_t size, int64_t id) {
    const size_t keep = mChoice.mode == ComponentChoice::Mode::Largest ? 1 : size_t(mChoice.count);
    const Candidate c{size, id};
    if (mBest.size() < keep) {
        mBest.push(c);
    } else if (rankedBefore(size, id, mBest.top().size, mBest.top().id)) {
        mBest.pop();
        mBest.push(c);
    }
}

void SlabComponents::scan(const Mask& slab, int64_t z0) {
    mFaces->checkScan(slab.dims(), z0);
    const ComponentRuns t = labelComponentRuns(slab, mChoice.connectivity, mThreaded);
    // Seeds flag their local labels; through the union-find the flag reaches the root of a
    // component that spans slabs, and pass 2 finds a component of this slab alone by its seed.
    std::vector<uint8_t> seeded;
    if (!mSeeds.empty()) {
        seeded.assign(size_t(t.count) + 1, 0);
        for (const VoxelIndex& s : mSeeds)
            if (inSlab(s, z0, slab.dim(2))) {
                const uint32_t label = t.labelAt(s[0], s[1], s[2] - z0);
                if (label == 0) throwSeedOnBackground(s);
                seeded[label] = 1;
            }
    }
    const SlabFaceUnion::SlabFaces faces = mFaces->scan(t, z0, seeded);
    if (ranksBySize())  // components of this slab alone are final: rank them now
        forEachLabel(
            t.count, faces,
            [&](int64_t id) { offer(t.sizes[size_t(id - 1)], faces.labelBase + id); },
            [](int64_t, int64_t) {});
    if (mFaces->complete()) decideSpanningComponents();
}

void SlabComponents::decideSpanningComponents() {
    using Mode = ComponentChoice::Mode;
    const int64_t n = mFaces->faceCount();
    if (ranksBySize()) {
        for (int64_t f = 0; f < n; ++f)
            if (mFaces->root(f) == f) offer(mFaces->size(f), mFaces->provisional(f));
        for (; !mBest.empty(); mBest.pop()) mChosen.push_back(mBest.top().id);
        std::sort(mChosen.begin(), mChosen.end());
        mBest = {};
    }
    // A root precedes its members, so its decision is made before they copy it.
    mFaceKeep.assign(size_t(n), 0);
    for (int64_t f = 0; f < n; ++f) {
        const int64_t r = mFaces->root(f);
        if (r != f) {
            mFaceKeep[size_t(f)] = mFaceKeep[size_t(r)];
            continue;
        }
        bool keep = false;
        switch (mChoice.mode) {
            case Mode::Seeds:
                keep = mFaces->flag(f);
                break;
            case Mode::RemoveSeeds:
                keep = !mFaces->flag(f);
                break;
            case Mode::MinimumSize:
                keep = mFaces->size(f) >= mChoice.minimumSize;
                break;
            case Mode::Largest:
            case Mode::NLargest:
                keep = std::binary_search(mChosen.begin(), mChosen.end(), mFaces->provisional(f));
                break;
        }
        mFaceKeep[size_t(f)] = keep;
    }
}

std::string SlabComponents::summary() const {
    BytePacker p;
    p.put(mFaces->summary());
    std::vector<Candidate> best;
    for (auto q = mBest; !q.empty(); q.pop()) best.push_back(q.top());
    p.put(best);
    return p.take();
}

void SlabComponents::merge(const std::vector<std::string>& summaries) {
    std::vector<std::string> faces;
    std::vector<std::vector<Candidate>> best;
    for (const std::string& s : summaries) {
        ByteUnpacker u(s);
        faces.push_back(u.getString());
        best.push_back(u.getVector<Candidate>());
    }
    const std::vector<int64_t> labelBases = mFaces->merge(faces);
    // Each part ranked its own whole components by part-local provisional indices; the best of
    // the whole are among the best of the parts.
    mBest = {};
    for (size_t k = 0; k < best.size(); ++k)
        for (const Candidate& c : best[k]) offer(c.size, c.id + labelBases[k]);
    decideSpanningComponents();
}

int64_t SlabComponents::componentCount() const { return mFaces->componentCount(); }

Mask SlabComponents::select(const Mask& slab, int64_t z0) {
    using Mode = ComponentChoice::Mode;
    mFaces->checkRevisit(slab.dims(), z0);
    const ComponentRuns t = labelComponentRuns(slab, mChoice.connectivity, mThreaded);
    const SlabFaceUnion::SlabFaces faces = mFaces->revisit(t, z0);
    std::vector<uint8_t> keep(size_t(t.count) + 1, 0);
    forEachLabel(
        t.count, faces,
        [&](int64_t id) {
            switch (mChoice.mode) {
                case Mode::Seeds:
                    break;  // kept below when a seed lies on it
                case Mode::RemoveSeeds:
                    keep[size_t(id)] = 1;
                    break;
                case Mode::MinimumSize:
                    keep[size_t(id)] = t.sizes[size_t(id - 1)] >= mChoice.minimumSize;
                    break;
                case Mode::Largest:
                case Mode::NLargest:
                    keep[size_t(id)] =
                        std::binary_search(mChosen.begin(), mChosen.end(), faces.labelBase + id);
                    break;
            }
        },
        [&](int64_t id, int64_t face) { keep[size_t(id)] = mFaceKeep[size_t(face)]; });
    // A seeded label's face decision already agrees; this sets the slab's own components.
    for (const VoxelIndex& s : mSeeds)
        if (inSlab(s, z0, slab.dim(2)))
            if (const uint32_t label = t.labelAt(s[0], s[1], s[2] - z0))
                keep[label] = mChoice.mode == Mode::Seeds;
    Mask out(slab.dims(), slab.geometry());
    paintRuns(
        t, out, [&](uint32_t label) { return keep[label] != 0; }, mThreaded);
    return out;
}

SlabHoleFill::SlabHoleFill(const Dims& dims, Connectivity background, bool threaded,
                           std::optional<SlabPart> part)
    : mDims(dims),
      mBackground(background),
      mThreaded(threaded),
      mFaces(std::make_unique<SlabFaceUnion>(dims, background, "slab fill holes", part)) {}

std::string SlabHoleFill::summary() const { return mFaces->summary(); }

void SlabHoleFill::merge(const std::vector<std::string>& summaries) { mFaces->merge(summaries); }

SlabHoleFill::~SlabHoleFill() = default;
SlabHoleFill::SlabHoleFill(SlabHoleFill&&) noexcept = default;
SlabHoleFill& SlabHoleFill::operator=(SlabHoleFill&&) noexcept = default;

ComponentRuns SlabHoleFill::labelBackground(const Mask& slab) const {
    // A slab of zero width or height has no background (and no row words to complement).
    if (slab.empty()) return labelComponentRuns(slab, mBackground, mThreaded);
    return labelComponentRuns(complementOf(slab, mThreaded), mBackground, mThreaded);
}

std::vector<uint8_t> SlabHoleFill::openComponents(const ComponentRuns& t, int64_t z0,
                                                  const Mask* region) const {
    // The volume's z = 0 and z = dims.z - 1 planes are border; other slab faces are not.
    std::vector<uint8_t> open(size_t(t.count) + 1, 0);
    markOpenComponents(t, region, z0 == 0, z0 + t.dims[2] == mDims[2], open, mThreaded);
    return open;
}

void SlabHoleFill::scan(const Mask& slab, int64_t z0, const Mask* region) {
    mFaces->checkScan(slab.dims(), z0);
    checkRegion(slab, region, "slab fill holes");
    const ComponentRuns t = labelBackground(slab);
    mFaces->scan(t, z0, openComponents(t, z0, region));
}

Mask SlabHoleFill::fill(const Mask& slab, int64_t z0, const Mask* region) {
    mFaces->checkRevisit(slab.dims(), z0);
    checkRegion(slab, region, "slab fill holes");
    const ComponentRuns t = labelBackground(slab);
    std::vector<uint8_t> open = openComponents(t, z0, region);
    const SlabFaceUnion::SlabFaces faces = mFaces->revisit(t, z0);
    forEachLabel(
        t.count, faces, [](int64_t) {},
        [&](int64_t id, int64_t face) { open[size_t(id)] = mFaces->flag(mFaces->root(face)); });
    Mask out = slab;
    paintRuns(
        t, out, [&](uint32_t label) { return open[label] == 0; }, mThreaded);
    return out;
}

}  // namespace cryoatlas::segment
