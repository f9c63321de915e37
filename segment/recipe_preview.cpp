#include "segment/recipe_preview.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "segment/smoothing.h"

namespace cryoatlas::segment {

namespace {

using Halo = std::array<int64_t, 3>;

int64_t cellsWithin(double mm, double spacing) {
    return int64_t(std::floor(std::abs(mm) / spacing * (1 + 1e-9))) + 1;
}

Halo uniform(double mm, const glm::dvec3& s) {
    return {cellsWithin(mm, s.x), cellsWithin(mm, s.y), cellsWithin(mm, s.z)};
}

/// A box of voxels, half-open; `full` when it is the whole volume (or unknown).
struct Support {
    bool full = true;
    VoxelBox box;

    void grow(const Halo& h, const Dims& d) {
        if (full) return;
        for (size_t a = 0; a < 3; ++a) {
            box.begin[a] = std::max<int64_t>(0, box.begin[a] - h[a]);
            box.end[a] = std::min<int64_t>(d[a], box.end[a] + h[a]);
        }
    }
    void intersect(const VoxelBox& b) {
        if (full) {
            full = false;
            box = b;
            return;
        }
        for (size_t a = 0; a < 3; ++a) {
            box.begin[a] = std::max(box.begin[a], b.begin[a]);
            box.end[a] = std::max(box.begin[a], std::min(box.end[a], b.end[a]));
        }
    }
    void unite(const VoxelBox& b) {
        if (full) return;
        for (size_t a = 0; a < 3; ++a) {
            box.begin[a] = std::min(box.begin[a], b.begin[a]);
            box.end[a] = std::max(box.end[a], b.end[a]);
        }
    }
};

/// The voxel box (clipped to the volume) that holds world points `corners`, one voxel wider.
VoxelBox boxOfWorld(const std::vector<glm::dvec3>& corners, const Geometry& g, const Dims& d) {
    const glm::dmat4 vfw = g.voxelFromWorld();
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const auto& c : corners) {
        const glm::dvec3 v = glm::dvec3(vfw * glm::dvec4(c, 1.0));
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    VoxelBox b;
    for (size_t a = 0; a < 3; ++a) {
        const double l = std::floor(lo[int(a)]) - 1, h = std::ceil(hi[int(a)]) + 2;
        b.begin[a] = int64_t(std::clamp(l, 0.0, double(d[a])));
        b.end[a] = int64_t(std::clamp(h, double(b.begin[a]), double(d[a])));
    }
    return b;
}

std::vector<glm::dvec3> boxCorners(const glm::dvec3& lo, const glm::dvec3& hi) {
    std::vector<glm::dvec3> c;
    for (int i = 0; i < 8; ++i)
        c.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
    return c;
}

/// Where a region step keeps voxels, as a box; nullopt when that is not known without reading
/// an entry (inside).
std::optional<VoxelBox> regionBox(const RegionStep& r, const Geometry& g, const Dims& d) {
    switch (r.kind) {
        case RegionStep::Kind::VoxelBox: {
            VoxelBox b;
            for (size_t a = 0; a < 3; ++a) {
                b.begin[a] = std::clamp<int64_t>(r.voxelMin[a], 0, d[a]);
                b.end[a] = std::clamp<int64_t>(r.voxelMax[a] + 1, b.begin[a], d[a]);
            }
            return b;
        }
        case RegionStep::Kind::WorldBox: return boxOfWorld(boxCorners(r.a, r.b), g, d);
        case RegionStep::Kind::Sphere:
            return boxOfWorld(boxCorners(r.a - glm::dvec3(r.radius), r.a + glm::dvec3(r.radius)), g, d);
        case RegionStep::Kind::Cylinder:
            return boxOfWorld(boxCorners(glm::min(r.a, r.b) - glm::dvec3(r.radius),
                                         glm::max(r.a, r.b) + glm::dvec3(r.radius)),
                              g, d);
        case RegionStep::Kind::Inside: return std::nullopt;
    }
    return std::nullopt;
}

/// The voxels an add edit can set, as a box.
VoxelBox editBox(const EditStep& e, const Geometry& g, const Dims& d) {
    if (e.kind == EditStep::Kind::Polygon) {
        const auto ax = planeAxes(e.plane.axis);
        glm::dvec2 lo(INFINITY), hi(-INFINITY);
        for (const auto& p : e.polygon) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        VoxelBox b;
        b.begin[size_t(e.plane.axis)] = std::clamp<int64_t>(e.plane.index, 0, d[size_t(e.plane.axis)]);
        b.end[size_t(e.plane.axis)] = std::clamp<int64_t>(e.plane.index + 1, 0, d[size_t(e.plane.axis)]);
        for (int k = 0; k < 2; ++k) {
            const size_t a = size_t(ax[size_t(k)]);
            b.begin[a] = int64_t(std::clamp(std::floor(lo[k]) - 1, 0.0, double(d[a])));
            b.end[a] = int64_t(std::clamp(std::ceil(hi[k]) + 2, double(b.begin[a]), double(d[a])));
        }
        return b;
    }
    std::vector<glm::dvec3> corners;
    const glm::dmat4 wfv = g.worldFromVoxel();
    for (const auto& p : e.brush.points) {
        const glm::dvec3 w = e.brushInMm ? p : glm::dvec3(wfv * glm::dvec4(p, 1.0));
        const auto c = boxCorners(w - glm::dvec3(e.brush.radiusMm), w + glm::dvec3(e.brush.radiusMm));
        corners.insert(corners.end(), c.begin(), c.end());
    }
    return boxOfWorld(corners, g, d);
}

Mask sliceOfWindow(const Mask& windowMask, const VoxelBox& w, const SlicePlane& plane, const Dims& d) {
    const auto ax = planeAxes(plane.axis);
    Mask out({d[size_t(ax[0])], d[size_t(ax[1])], 1});
    const int64_t k = plane.index - w.begin[size_t(plane.axis)];
    if (k < 0 || k >= windowMask.dim(plane.axis)) return out;
    const Mask part = extractSlice(windowMask, {plane.axis, k});
    const int64_t u0 = w.begin[size_t(ax[0])], v0 = w.begin[size_t(ax[1])];
    for (int64_t v = 0; v < part.dim(1); ++v)
        for (int64_t u = 0; u < part.dim(0); ++u)
            if (part.get(u, v, 0)) out.set(u + u0, v + v0, 0, true);
    return out;
}

}  // namespace

std::optional<Halo> stepHalo(const RecipeStep& step, const glm::dvec3& spacing) {
    struct Visitor {
        const glm::dvec3& s;
        std::optional<Halo> operator()(const ClassifyStep&) const { return Halo{0, 0, 0}; }
        std::optional<Halo> operator()(const RegionStep&) const { return Halo{0, 0, 0}; }
        std::optional<Halo> operator()(const LogicalStep&) const { return Halo{0, 0, 0}; }
        std::optional<Halo> operator()(const EditStep&) const { return Halo{0, 0, 0}; }
        std::optional<Halo> operator()(const MorphologyStep& m) const {
            const ElementRuns e = resolveElement(m.element, s);
            const int64_t k = m.op == MorphologyOp::Open || m.op == MorphologyOp::Close ? 2 : 1;
            return Halo{k * e.extent[0] + 1, k * e.extent[1] + 1, k * e.extent[2] + 1};
        }
        std::optional<Halo> operator()(const MarginStep& m) const { return uniform(m.distanceMm, s); }
        std::optional<Halo> operator()(const HollowStep& h) const { return uniform(h.thicknessMm, s); }
        std::optional<Halo> operator()(const SmoothStep& m) const {
            if (m.method == SmoothStep::Method::Gaussian) return uniform(3.0 * m.sigmaMm, s);
            const auto r = medianRadius(m.radius, m.unit, s);
            return Halo{r[0] + 1, r[1] + 1, r[2] + 1};
        }
        std::optional<Halo> operator()(const ComponentsStep&) const { return std::nullopt; }
        std::optional<Halo> operator()(const FillHolesStep&) const { return std::nullopt; }
        std::optional<Halo> operator()(const FillBetweenStep&) const { return std::nullopt; }
    };
    return std::visit(Visitor{spacing}, step);
}

PreviewResult previewRecipe(const Recipe& recipe, RecipeResolver& resolver,
                            const std::vector<SlicePlane>& planes, const RunOptions& options) {
    const AnyVolume& source = resolver.source(recipe.source);
    const Dims d = dimsOf(source);
    const Geometry& g = geometryOf(source);
    for (const SlicePlane& p : planes) validatePlane(p, d, "preview plane");
    if (options.until && *options.until >= recipe.steps.size())
        throw InputError("the recipe has " + std::to_string(recipe.steps.size()) +
                         " steps; cannot preview until steps[" + std::to_string(*options.until) + "]");
    const size_t count = options.until ? *options.until + 1 : recipe.steps.size();

    // The plan: the steps' halos together, and the support of every global step's input.
    Halo total{0, 0, 0};
    bool global = false, wholeVolume = false;
    Support support, widest;
    widest.full = false;
    bool widestSet = false;
    for (size_t i = 0; i < count; ++i) {
        const RecipeStep& s = recipe.steps[i];
        const std::optional<Halo> h = stepHalo(s, g.spacing);
        if (!h) {
            global = true;
            if (support.full) wholeVolume = true;
            if (!support.full) {
                if (!widestSet) widest = support;
                else widest.unite(support.box);
                widestSet = true;
            }
            continue;
        }
        for (size_t a = 0; a < 3; ++a) total[a] += (*h)[a];
        if (const auto* c = std::get_if<ClassifyStep>(&s)) {
            if (c->mode == CombineMode::Replace || c->mode == CombineMode::Union) support.full = true;
        } else if (const auto* r = std::get_if<RegionStep>(&s)) {
            if (const auto b = regionBox(*r, g, d)) support.intersect(*b);
        } else if (const auto* l = std::get_if<LogicalStep>(&s)) {
            if (l->op == LogicalOp::Union) support.full = true;
        } else if (const auto* e = std::get_if<EditStep>(&s)) {
            if (e->mode == EditMode::Add) support.unite(editBox(*e, g, d));
        } else {
            support.grow(*h, d);
        }
    }

    // Local steps after the last global one may have classified the whole volume again.
    if (global && support.full) wholeVolume = true;

    PreviewResult out;
    auto runOn = [&](const std::optional<VoxelBox>& window) {
        RunOptions o = options;
        o.window = window;
        RecipeResult r = runRecipe(recipe, resolver, o);
        if (out.fits.empty()) out.fits = r.fits;
        out.stepsRun = r.stepsRun;
        return r;
    };
    if (!global) {
        out.plan = PreviewResult::Plan::Slabs;
        for (const SlicePlane& p : planes) {
            VoxelBox w{{0, 0, 0}, d};
            const size_t a = size_t(p.axis);
            w.begin[a] = std::max<int64_t>(0, p.index - total[a] - 1);
            w.end[a] = std::min<int64_t>(d[a], p.index + total[a] + 2);
            // The mask is empty outside the support (a region's box, grown by the steps after
            // it), so across the slice the slab needs only the support and the halos around it.
            if (!support.full)
                for (size_t b = 0; b < 3; ++b) {
                    if (b == a) continue;
                    w.begin[b] = std::clamp<int64_t>(support.box.begin[b] - total[b] - 1, 0, d[b]);
                    w.end[b] = std::clamp<int64_t>(support.box.end[b] + total[b] + 1, w.begin[b], d[b]);
                }
            const RecipeResult r = runOn(w);
            out.windows.push_back(w);
            out.slices.push_back({p, sliceOfWindow(r.mask, w, p, d)});
        }
        return out;
    }
    if (!wholeVolume) {
        Support w = widest;
        w.unite(support.box);
        w.grow({total[0] + 1, total[1] + 1, total[2] + 1}, d);
        out.plan = PreviewResult::Plan::Box;
        const RecipeResult r = runOn(w.box);
        out.windows.push_back(w.box);
        for (const SlicePlane& p : planes) out.slices.push_back({p, sliceOfWindow(r.mask, w.box, p, d)});
        return out;
    }
    out.plan = PreviewResult::Plan::WholeVolume;
    const VoxelBox all{{0, 0, 0}, d};
    RecipeResult r = runOn(std::nullopt);
    out.windows.push_back(all);
    out.steps = r.steps;
    for (const SlicePlane& p : planes) out.slices.push_back({p, extractSlice(r.mask, p)});
    return out;
}

}  // namespace cryoatlas::segment
