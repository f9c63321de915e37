#include "render/ray_caster.h"
#include "atlas/core/fast_floor.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <cmath>
#include <limits>
#include <optional>

#include <tbb/parallel_for.h>

#include "atlas/core/error.h"
#include "render/entry_tiles.h"
#include "render/image_output.h"
#include "render/ray_hits.h"
#include "render/shading.h"

namespace cryoatlas::render {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// An entry's view of one world ray: p(t) = o + t d in its voxel index space, t in world mm.
struct EntryRay {
    const RenderEntry* entry = nullptr;
    glm::dvec3 o{0.0}, d{0.0};
    glm::dvec3 invD{0.0};    ///< 1 / d per axis (infinite where d is 0)
    double len = 1.0;        ///< |d|: index units per mm along this ray
    double tStart = 0.0, tEnd = 0.0;
    bool startsAtRayStart = false;  ///< tStart is the ray's own start (camera or cut)
    int entryAxis = -1;      ///< the index axis whose slab face the ray entered through
};

struct Context {
    const Scene& scene;
    const std::vector<RenderEntry>& entries;
    /// Entries on the same grid share one index-space ray: geometry[i] is entry i's grid, an
    /// index into the distinct voxelFromWorld matrices and their linear parts.
    std::vector<size_t> geometry;
    std::vector<glm::dmat4> voxelFromWorld;
    std::vector<glm::dmat3> indexFromWorld;
    /// World box around every entry's reach (its voxels' cubes plus the interpolation margin):
    /// rays that miss it skip all per-entry work.
    glm::dvec3 reachMin{0.0}, reachMax{0.0};
    std::vector<double> textureDepthMm;  ///< per entry: its texture field's smallest spacing
    ZPart part;            ///< the part of z whose samples this trace takes (ray_hits.h)
};

double nudgeFor(double t, double len) {
    return std::max(1e-7 / len, 4.0 * std::numeric_limits<double>::epsilon() * std::abs(t));
}

/// The kept interval of the ray (from its start, the near plane) after every cut plane; false
/// when nothing is kept.
bool clipToCuts(const std::vector<CutPlane>& cuts, const Ray& ray, double& t0, double& t1,
                glm::dvec3& cutNormal) {
    t0 = ray.tMin;
    t1 = kInf;
    for (const CutPlane& c : cuts) {
        const double side = glm::dot(ray.origin - c.point, c.normal);
        const double dn = glm::dot(ray.dir, c.normal);
        // Kept: side + t dn <= 0.
        if (dn == 0.0) {
            if (side > 0.0) return false;
            continue;
        }
        const double t = -side / dn;
        if (dn > 0.0) {
            t1 = std::min(t1, t);
        } else if (t > t0) {
            t0 = t;
            cutNormal = -c.normal;
        }
    }
    return t0 <= t1;
}

/// Clips the entry's ray to the index box [lo, hi] (slab test); false when it misses.
bool slab(EntryRay& er, const glm::dvec3& lo, const glm::dvec3& hi, double t0, double t1) {
    double enter = t0, exit = t1;
    int axis = -1;
    for (int a = 0; a < 3; ++a) {
        if (er.d[a] == 0.0) {
            if (er.o[a] < lo[a] || er.o[a] > hi[a]) return false;
            continue;
        }
        double ta = (lo[a] - er.o[a]) * er.invD[a], tb = (hi[a] - er.o[a]) * er.invD[a];
        if (ta > tb) std::swap(ta, tb);
        if (ta > enter) {
            enter = ta;
            axis = a;
        }
        exit = std::min(exit, tb);
    }
    if (!(enter <= exit)) return false;
    er.tStart = enter;
    er.tEnd = exit;
    er.startsAtRayStart = axis < 0;
    er.entryAxis = axis;
    return true;
}

/// Visits the cells of size kSize (8: bricks, 4: their octants) along the entry's ray between
/// tBegin and tEnd, offset so that cell c covers [kSize c - shift, kSize (c + 1) - shift) of
/// index space: visit(cell, tIn, tOut, axis) returns false to stop. Each cell is recomputed from
/// the ray (no accumulated drift), so rays through edges and corners and rays parallel to an axis
/// need no special cases.
template <int kSize, typename Visit>
void walkCells(const EntryRay& er, double tBegin, double tEnd, double shift, int64_t maxCells,
               Visit&& visit) {
    constexpr double size = kSize;
    double t = tBegin;
    int axisIn = tBegin == er.tStart ? er.entryAxis : -1;
    for (int64_t guard = 0; t < tEnd && guard < maxCells; ++guard) {
        const double nudge = nudgeFor(t, er.len);
        const glm::dvec3 p = er.o + (t + nudge) * er.d + shift;
        const int64_t c[3] = {floorInt(p.x / size), floorInt(p.y / size), floorInt(p.z / size)};
        double tOut = tEnd;
        int axisOut = -1;
        for (int a = 0; a < 3; ++a) {
            if (er.d[a] == 0.0) continue;
            const double face = (er.d[a] > 0.0 ? double(c[a] + 1) : double(c[a])) * size - shift;
            const double ta = (face - er.o[a]) * er.invD[a];
            if (ta < tOut) {
                tOut = ta;
                axisOut = a;
            }
        }
        if (!(tOut > t)) tOut = t + nudge;
        if (!visit(c, t, std::min(tOut, tEnd), axisIn)) return;
        t = tOut;
        axisIn = axisOut;
    }
}

int64_t maxCellsOf(const EntryGrid& g) {
    const auto& b = g.brickDims();
    return 4 * (b[0] + b[1] + b[2] + 8);
}

/// The entering root s in [0, 1] of the straight RGB line c1 + s (c2 - c1) into the quadric,
/// with c2 inside. a s^2 + 2 b s + c = 0 is solved in the form without cancellation
/// (q = -(b + sign(b) sqrt(b^2 - ac)), roots q / a and c / q); a discriminant that rounding made
/// slightly negative is a tangent and clamps to 0.
double enteringRoot(const Quadric& q, const glm::dvec3& c1, const glm::dvec3& c2) {
    const glm::dvec3 u = c1 - q.centre, v = c2 - c1;
    const glm::dvec3 Av = q.inverse * v;
    const double a = glm::dot(v, Av), b = glm::dot(u, Av), c = glm::dot(u, q.inverse * u) - q.scale2;
    if (c <= 0.0) return 0.0;
    if (!(a > 1e-300)) return 1.0;
    const double disc = std::max(0.0, b * b - a * c);
    const double qq = -(b + std::copysign(std::sqrt(disc), b));
    const double r1 = qq / a;
    const double r2 = qq != 0.0 ? c / qq : r1;
    const double s = std::min(r1, r2);
    return std::isfinite(s) ? std::clamp(s, 0.0, 1.0) : 1.0;
}

bool colourInside(const RenderEntry& e, const glm::dvec3& c) {
    for (const Quadric& q : e.ellipsoids)
        if (q.contains(c)) return true;
    return false;
}

bool scalarInside(const RenderEntry& e, double v) {
    return v >= e.thresholdLo && v <= e.thresholdHi;
}

/// The 0.5 crossing of `field` in [ta, tb] (fa = field(ta) < 0.5 <= fb = field(tb)): bisection,
/// then a linear step in the last bracket.
template <typename Field>
double halfCrossing(Field&& field, double ta, double tb, double fa, double fb) {
    double ma = fa - 0.5, mb = fb - 0.5;
    if (ma >= 0.0) return ta;
    for (int i = 0; i < 4; ++i) {
        const double tm = 0.5 * (ta + tb);
        const double mm = field(tm) - 0.5;
        if (mm >= 0.0) {
            tb = tm;
            mb = mm;
        } else {
            ta = tm;
            ma = mm;
        }
    }
    return mb > ma ? ta + (tb - ta) * (-ma / (mb - ma)) : tb;
}

/// Scans [tm - 1 voxel, tm + 1 voxel] (not before tMin) in kSteps steps for where inside(t) turns
/// true, and returns solve(ta, tb) for the transition nearest tm, or NaN when there is none.
template <int kSteps, typename Inside, typename Solve>
double nearestEntry(const EntryRay& er, double tm, double tMin, Inside&& inside, Solve&& solve) {
    const double w = 1.0 / er.len;  // one voxel along this ray, mm
    double best = std::numeric_limits<double>::quiet_NaN(), bestDist = kInf;
    double tPrev = std::max(tm - w, tMin);
    bool inPrev = inside(tPrev);
    for (int j = 1; j <= kSteps; ++j) {
        const double t = std::max(tm - w + 2.0 * w * j / kSteps, tMin);
        const bool in = inside(t);
        if (in && !inPrev && t > tPrev) {
            const double tc = solve(tPrev, t);
            if (std::abs(tc - tm) < bestDist) {
                bestDist = std::abs(tc - tm);
                best = tc;
            }
        }
        tPrev = t;
        inPrev = in;
    }
    return best;
}

/// The mask's surface in the bracket [ta, tb] of the march (fa, fb: the interpolated mask
/// there): the filtered mask's 0.5 crossing within a voxel of the interpolated mask's, or the
/// latter where the filtered mask has none there (structures about a voxel thin). The filtered
/// field is smooth, so half-voxel steps from the interpolated crossing bracket it.
double maskCrossing(const EntryRay& er, double ta, double tb, double fa, double fb, double tMin) {
    const EntryGrid& g = *er.entry->mask;
    // The searches evaluate each field within about a voxel: one cell at a time serves them.
    EntryGrid::Cell iCell = g.interpolatedCell(er.o + tb * er.d), fCell = g.filteredCell(er.o + tb * er.d);
    const auto interpolated = [&](double t) {
        const glm::dvec3 p = er.o + t * er.d;
        if (!iCell.contains(p)) iCell = g.interpolatedCell(p);
        return iCell.value(p);
    };
    const auto filtered = [&](double t) {
        const glm::dvec3 p = er.o + t * er.d;
        if (!fCell.contains(p)) fCell = g.filteredCell(p);
        return fCell.value(p);
    };
    const double tTri = halfCrossing(interpolated, ta, tb, fa, fb);
    const double step = 0.5 / er.len;
    double t = tTri, ft = filtered(t);
    const bool in = ft >= 0.5;
    for (int k = 0; k < 2; ++k) {
        // Inside already: the crossing is nearer; outside: further along.
        const double next = in ? std::max(t - step, tMin) : t + step;
        if (next == t) break;
        const double fn = filtered(next);
        const bool nextIn = fn >= 0.5;
        if (nextIn != in)
            return in ? halfCrossing(filtered, next, t, fn, ft) : halfCrossing(filtered, t, next, ft, fn);
        t = next;
        ft = fn;
    }
    return tTri;
}

/// Narrows an out -> in bracket of `inside` by two bisections.
template <typename Inside>
std::pair<double, double> narrow(Inside&& inside, double ta, double tb) {
    for (int k = 0; k < 2; ++k) {
        const double mid = 0.5 * (ta + tb);
        (inside(mid) ? tb : ta) = mid;
    }
    return {ta, tb};
}

/// Locates the surface in the bracket [ta, tb] of the entry's march (fa, fb: the interpolated
/// mask there), never outside
/// [tMin, tMax] (the entry's part of the kept ray: a refined surface must not reach into
/// cut-away space) nor more than 2 voxels outside the bracket.
double refine(const Context& ctx, const EntryRay& er, double ta, double tb, double fa, double fb,
              double tMin, double tMax, RenderStats& n) {
    const Quality& q = ctx.scene.quality;
    if (!q.refine) return tb;
    const RenderEntry& e = *er.entry;
    const double tm = maskCrossing(er, ta, tb, fa, fb, tMin);
    double t = std::numeric_limits<double>::quiet_NaN();
    if (e.surface == SurfaceSource::Ellipsoids) {
        const SourceField& f = *e.surfaceField;
        const auto inside = [&](double s) { return colourInside(e, f.colour(er.o + s * er.d)); };
        t = nearestEntry<8>(
            er, tm, tMin, inside,
            [&](double a0, double b0) {
                const auto [a, b] = narrow(inside, a0, b0);
                const glm::dvec3 c1 = f.colour(er.o + a * er.d), c2 = f.colour(er.o + b * er.d);
                double s = 1.0;
                for (const Quadric& quad : e.ellipsoids)
                    if (quad.contains(c2)) s = std::min(s, enteringRoot(quad, c1, c2));
                return a + s * (b - a);
            });
        if (!std::isnan(t)) ++n.refinedByColour;
    } else if (e.surface == SurfaceSource::Threshold) {
        const SourceField& f = *e.surfaceField;
        const auto inside = [&](double s) { return scalarInside(e, f.scalar(er.o + s * er.d)); };
        t = nearestEntry<8>(
            er, tm, tMin, inside,
            [&](double a0, double b0) {
                const auto [a, b] = narrow(inside, a0, b0);
                const double v1 = f.scalar(er.o + a * er.d), v2 = f.scalar(er.o + b * er.d);
                const double bound = v1 < e.thresholdLo ? e.thresholdLo : e.thresholdHi;
                const double s = v2 != v1 ? (bound - v1) / (v2 - v1) : 1.0;
                return a + std::clamp(s, 0.0, 1.0) * (b - a);
            });
        if (!std::isnan(t)) ++n.refinedByThreshold;
    }
    if (std::isnan(t)) {
        ++n.refinedByMask;
        t = tm;
    }
    // Never more than 2 voxels outside the bracket (the searches above stay inside that), so
    // that a hit's distance bounds its sample's (traceHits skips work on that bound).
    const double w = 1.0 / er.len;
    const double lo = std::max(tMin, ta - 2.0 * w), hi = std::max(lo, std::min(tMax, tb + 2.0 * w));
    return std::clamp(t, lo, hi);
}

/// Whether a sample of the march whose interpolated mask reaches 0.5 lies on the entry. Next to
/// a structure a few voxels thick or more, the interpolated mask's 0.5 level bulges out past the
/// filtered mask's at the corners of the voxel staircase, by up to about half a voxel; a ray
/// grazing a silhouette meets those bulges, which would draw a fringe around the structure. So
/// the sample counts where the filtered mask reaches 0.5 as well, or where it reaches 0.5 nowhere
/// within a voxel (one voxel further along the ray, nor one voxel along either way of each index
/// axis): a structure about a voxel thin, whose surface is the interpolated mask's. A pure
/// function of the position, so that parts of z agree on every sample.
bool onEntry(const EntryGrid& g, const EntryRay& er, const glm::dvec3& p) {
    if (g.filtered(p) >= 0.5) return true;
    if (g.filtered(p + er.d / er.len) >= 0.5) return false;
    for (int a = 0; a < 3; ++a)
        for (const double s : {-1.0, 1.0}) {
            glm::dvec3 q = p;
            q[a] += s;
            if (g.filtered(q) >= 0.5) return false;
        }
    return true;
}

/// Samples [kFirst, kEnd) of an entry's march: sample k is at tStart + k h, whichever part of z
/// takes it.
struct SampleRange {
    int64_t first = 0;
    int64_t end = std::numeric_limits<int64_t>::max();
};

/// The first sample index at or after t along the entry's march (0 before its start): the same
/// double t gives the same index on both sides of a part boundary.
int64_t sampleAt(const EntryRay& er, double h, double t) {
    if (!(t > er.tStart)) return 0;
    const double k = std::ceil((t - er.tStart) / h);
    return k < 9.0e18 ? int64_t(k) : std::numeric_limits<int64_t>::max();
}

/// First bracket of the interpolated mask along the entry's ray within `samples` (and up to
/// tLimit), refined; or the cut face when the ray starts inside. Every sample index is taken in
/// turn, whatever brick it falls in (only the empty space of the dual bricks and of their octants
/// is skipped, where the interpolated mask is 0), so the samples are the same however the march
/// is cut into parts. A
/// part that starts after sample 0 takes the sample before it as outside: were it inside, an
/// earlier part would hold this entry's hit.
std::optional<Hit> marchRefined(const Context& ctx, const EntryRay& er, double tLimit,
                                const SampleRange& samples, RenderStats& n) {
    const EntryGrid& g = *er.entry->mask;
    const double h = 1.0 / (ctx.scene.quality.stepsPerVoxel * er.len);
    const double tEnd = std::min(er.tEnd, tLimit);
    const auto at = [&](int64_t k) { return er.tStart + double(k) * h; };
    int64_t k = samples.first;
    bool havePrev = k > 0;
    double tPrev = havePrev ? at(k - 1) : 0.0;
    double vPrev = kNaN;  // the interpolated mask at tPrev, where the march evaluated it
    if (k >= samples.end || at(k) > tEnd) return std::nullopt;
    // Half a sample before the first: the walk's first brick then holds it.
    const double tBegin = k > 0 ? std::max(er.tStart, at(k) - 0.5 * h) : er.tStart;
    std::optional<Hit> result;
    // Skips the samples before tOut, where the interpolated mask is 0.
    const auto skipTo = [&](double tOut) {
        // At most the first index at or after tOut (truncation, not ceil: no call), then up to it.
        int64_t kOut = std::max(k, int64_t((tOut - er.tStart) / h) - 1);
        while (at(kOut) < tOut) ++kOut;
        if (kOut > k) {
            k = std::min(kOut, samples.end);
            havePrev = true;
            tPrev = at(k - 1);
            vPrev = kNaN;
        }
        return k < samples.end;
    };
    // Takes the samples before tOut; false to stop (a hit, or past the end).
    const auto sampleTo = [&](const EntryGrid::DualView& view, double tOut) {
        for (; k < samples.end; ++k) {
            const double t = at(k);
            if (t >= tOut) return true;
            if (t > tEnd) return false;
            ++n.samples;
            const glm::dvec3 p = er.o + t * er.d;
            const double v = g.interpolatedIn(view, p);
            if (v >= 0.5 && onEntry(g, er, p)) {
                Hit hit;
                hit.sample = k;
                if (!havePrev) {
                    // Inside at the first sample: at the ray's start this is a cut face.
                    hit.t = t;
                    hit.cutFace = er.startsAtRayStart;
                } else {
                    if (std::isnan(vPrev)) vPrev = g.interpolated(er.o + tPrev * er.d);
                    hit.t = refine(ctx, er, tPrev, t, vPrev, v, er.tStart, er.tEnd, n);
                }
                result = hit;
                return false;
            }
            havePrev = true;
            tPrev = t;
            vPrev = v;
        }
        return false;
    };
    walkCells<8>(er, tBegin, tEnd, 0.0, maxCellsOf(g), [&](const int64_t* c, double tIn, double tOut, int) {
        const uint8_t octants = g.dualOctants(c[0], c[1], c[2]);
        if (octants == 0) return skipTo(tOut);
        ++n.bricksVisited;
        const EntryGrid::DualView view = g.dualView(c[0], c[1], c[2]);
        if (octants != 0xff) {
            // The brick's octants in turn; one that rounding places outside it is marched.
            bool go = true;
            walkCells<4>(er, tIn, tOut, 0.0, 16, [&](const int64_t* o, double, double oOut, int) {
                const int64_t a = o[0] - 2 * c[0], b = o[1] - 2 * c[1], z = o[2] - 2 * c[2];
                const bool own = a >= 0 && a <= 1 && b >= 0 && b <= 1 && z >= 0 && z <= 1;
                go = own && !((octants >> (a << 2 | b << 1 | z)) & 1u) ? skipTo(oOut) : sampleTo(view, oOut);
                return go;
            });
            if (!go) return false;
        }
        // What the octants left before tOut (all of it when every octant is occupied).
        return sampleTo(view, tOut);
    });
    return result;
}

/// Blocky: the first set voxel, exactly (Amanatides-Woo inside occupied bricks); the hit is its
/// entry face, or a cut face when the ray starts inside it.
std::optional<std::pair<double, int>> marchBlocky(const EntryRay& er, double tLimit, bool& cutFace,
                                                  RenderStats& n) {
    const EntryGrid& g = *er.entry->mask;
    const double tEnd = std::min(er.tEnd, tLimit);
    std::optional<std::pair<double, int>> result;
    walkCells<8>(er, er.tStart, tEnd, 0.5, maxCellsOf(g), [&](const int64_t* c, double tIn, double tOut, int axisIn) {
        if (!g.brickOccupied(c[0], c[1], c[2])) return true;
        ++n.bricksVisited;
        // Voxel v covers [v - 0.5, v + 0.5) of index space.
        const glm::dvec3 p = er.o + (tIn + nudgeFor(tIn, er.len)) * er.d + 0.5;
        int64_t v[3] = {floorInt(p.x), floorInt(p.y), floorInt(p.z)};
        double tMax[3], tDelta[3];
        int step[3];
        for (int a = 0; a < 3; ++a) {
            if (er.d[a] == 0.0) {
                tMax[a] = kInf;
                tDelta[a] = kInf;
                step[a] = 0;
                continue;
            }
            step[a] = er.d[a] > 0.0 ? 1 : -1;
            const double face = (er.d[a] > 0.0 ? double(v[a] + 1) : double(v[a])) - 0.5;
            tMax[a] = (face - er.o[a]) / er.d[a];
            tDelta[a] = 1.0 / std::abs(er.d[a]);
        }
        double tVoxel = tIn;
        int axis = axisIn;
        for (int guard = 0; guard < 64 && tVoxel <= tOut; ++guard) {
            ++n.voxelsVisited;
            if (g.voxel(v[0], v[1], v[2])) {
                cutFace = axis < 0 || (tVoxel == er.tStart && er.startsAtRayStart);
                result = {tVoxel, axis};
                return false;
            }
            const int a = tMax[0] <= tMax[1] ? (tMax[0] <= tMax[2] ? 0 : 2) : (tMax[1] <= tMax[2] ? 1 : 2);
            if (!(tMax[a] < tOut)) break;
            tVoxel = tMax[a];
            v[a] += step[a];
            tMax[a] += tDelta[a];
            axis = a;
        }
        return true;
    });
    return result;
}

glm::dvec3 faceViewer(glm::dvec3 n, const glm::dvec3& dir) {
    const double len = glm::length(n);
    if (!(len > 1e-12) || !std::isfinite(len)) return -dir;
    n /= len;
    return glm::dot(n, dir) > 0.0 ? -n : n;
}

/// World normal at index point q of the entry (see the file comment).
glm::dvec3 normalAt(const Context& ctx, size_t index, const EntryRay& er, const glm::dvec3& q,
                    const glm::dvec3& dir) {
    const RenderEntry& e = *er.entry;
    const glm::dmat3 toWorld = glm::transpose(ctx.indexFromWorld[ctx.geometry[index]]);
    const glm::dvec3 gm = e.mask->filteredGradient(q);
    glm::dvec3 g = gm;
    if (e.normal == NormalSource::Colour) {
        const glm::dmat3 gc = e.surfaceField->colourGradient(q);
        glm::dvec3 sum(0.0);
        for (int c = 0; c < 3; ++c) sum += glm::dot(gc[c], gm) < 0.0 ? -gc[c] : gc[c];
        if (glm::length(sum) > 1e-9) g = sum;
    } else if (e.normal == NormalSource::Scalar) {
        const glm::dvec3 gs = e.surfaceField->scalarGradient(q);
        if (glm::length(gs) > 1e-12) g = gs;
    }
    return faceViewer(toWorld * g, dir);
}

double greyOf(const RenderEntry& e, double v) {
    glm::dvec2 w;
    if (e.style.window) {
        w = *e.style.window;
    } else {
        switch (e.surfaceField->type()) {
            case VoxelType::UInt16: w = {0.0, 4095.0}; break;
            case VoxelType::Float32: w = {-1024.0, 3071.0}; break;
            default: w = {0.0, 255.0}; break;
        }
    }
    return w.y > w.x ? std::clamp((v - w.x) / (w.y - w.x), 0.0, 1.0) : 0.5;
}

/// The raw colour of the entry's data at world point x, linear (cut faces).
glm::dvec3 rawColour(const RenderEntry& e, const glm::dvec3& x) {
    if (e.textureField) {
        const glm::dvec3 q = glm::dvec3(e.textureField->voxelFromWorld() * glm::dvec4(x, 1.0));
        return decodeSrgb(e.textureField->colour(q) / 255.0);
    }
    if (e.surfaceField) {
        const glm::dvec3 q = glm::dvec3(e.surfaceField->voxelFromWorld() * glm::dvec4(x, 1.0));
        return decodeSrgb(glm::dvec3(greyOf(e, e.surfaceField->scalar(q))));
    }
    return decodeSrgb(e.style.colour);
}


/// Whether the ray meets the world box within [t0, t1].
bool meetsBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double t0, double t1) {
    for (int a = 0; a < 3; ++a) {
        if (ray.dir[a] == 0.0) {
            if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a]) return false;
            continue;
        }
        double ta = (lo[a] - ray.origin[a]) / ray.dir[a], tb = (hi[a] - ray.origin[a]) / ray.dir[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

/// Per-thread buffers, so that a ray allocates nothing once they have grown.
struct Scratch {
    std::vector<EntryRay> rays;                    ///< per entry that the ray meets
    std::vector<std::pair<double, size_t>> order;  ///< (tStart, entry index), sorted
    std::vector<EntryRay> grids;                   ///< the ray in each distinct grid's index space
    std::vector<Hit> hits;
};

/// The hit's normal and colour: a cut face's raw colour, or the Phong-shaded surface (textured
/// one voxel inside it). `blockyNormal`: the voxel face's normal in blocky mode. Per hit, kept
/// out of the march's loop so that its per-entry work stays inlined there.
[[gnu::noinline]] void shadeHit(const Context& ctx, size_t index, const EntryRay& er, const Ray& ray,
                                const glm::dvec3& cutNormal, const glm::dvec3* blockyNormal, Hit& hit,
                                RenderStats& n) {
    const RenderEntry& e = *er.entry;
    const glm::dvec3 x = ray.origin + hit.t * ray.dir;
    if (hit.cutFace) {
        ++n.cutFaceHits;
        hit.normal = faceViewer(cutNormal, ray.dir);
        hit.colour = rawColour(e, x);
        return;
    }
    const glm::dvec3 q = er.o + hit.t * er.d;
    hit.normal = blockyNormal ? faceViewer(*blockyNormal, ray.dir) : normalAt(ctx, index, er, q, ray.dir);
    glm::dvec3 albedo = decodeSrgb(e.style.colour);
    if (e.style.texture && e.textureField) {
        // One voxel inside the surface: at the surface itself partial volume mixes the
        // tissue with what surrounds it, and the colour comes out washed out.
        const glm::dvec3 inside = x - hit.normal * ctx.textureDepthMm[index];
        const glm::dvec3 qt = glm::dvec3(e.textureField->voxelFromWorld() * glm::dvec4(inside, 1.0));
        albedo = decodeSrgb(e.textureField->colour(qt) / 255.0);
    }
    hit.colour = shadePhong(ctx.scene.light, albedo, hit.normal, ray.dir, hit.t);
}

/// The ray's hits into scratch.hits (ray_hits.h), among the `candidates` (entry_tiles.h; null:
/// every entry): for the whole ray the visible hits, nearest first; for a part of z every hit found in the part (unordered), for deep_image.h to merge.
/// Entries are marched nearest first, each only as far as a hit could still be in front of the
/// nearest opaque hit so far (tOpaque). A hit lies within 2 voxels of its sample's bracket
/// (refine), so a march can stop 1 step and 2 voxels past tOpaque. In a part of z, an opaque
/// hit may not be its entry's first along the whole ray (an earlier part may hold a sample
/// inside it), but the first lies at most 1 step and 4 voxels further (it comes from an earlier
/// sample), so the part's tOpaque is that far behind the hit; and a part keeps every hit it
/// finds, since only the merge knows which is each entry's first.
const std::vector<Hit>& traceHits(const Context& ctx, const Ray& ray, const uint64_t* candidates,
                                  RenderStats& n, Scratch& scratch) {
    std::vector<Hit>& hits = scratch.hits;
    hits.clear();
    const size_t words = (ctx.entries.size() + 63) / 64;
    if (candidates && std::all_of(candidates, candidates + words, [](uint64_t w) { return w == 0; }))
        return hits;
    double t0, t1;
    glm::dvec3 cutNormal = -ray.dir;
    if (!clipToCuts(ctx.scene.cuts, ray, t0, t1, cutNormal)) return hits;
    if (!meetsBox(ray, ctx.reachMin, ctx.reachMax, t0, t1)) return hits;
    const bool blocky = ctx.scene.quality.blocky;
    // The part's samples lie between the t where the ray crosses its planes.
    const bool partial = !ctx.part.whole();
    double tPartIn = -kInf, tPartOut = kInf;
    if (partial) {
        if (ray.dir.z == 0.0) {
            if (!(ray.origin.z >= ctx.part.zLo && ray.origin.z < ctx.part.zHi)) return hits;
        } else {
            tPartIn = (ctx.part.zLo - ray.origin.z) / ray.dir.z;
            tPartOut = (ctx.part.zHi - ray.origin.z) / ray.dir.z;
            if (tPartIn > tPartOut) std::swap(tPartIn, tPartOut);
        }
    }

    // The ray in each distinct grid's index space, once per ray.
    scratch.grids.resize(ctx.voxelFromWorld.size());
    for (size_t g = 0; g < ctx.voxelFromWorld.size(); ++g) {
        EntryRay& gr = scratch.grids[g];
        gr.o = glm::dvec3(ctx.voxelFromWorld[g] * glm::dvec4(ray.origin, 1.0));
        gr.d = ctx.indexFromWorld[g] * ray.dir;
        gr.len = glm::length(gr.d);
        gr.invD = 1.0 / gr.d;
    }
    std::vector<EntryRay>& rays = scratch.rays;
    rays.resize(ctx.entries.size());
    std::vector<std::pair<double, size_t>>& order = scratch.order;
    order.clear();
    for (size_t i = 0; i < ctx.entries.size(); ++i) {
        if (candidates && !((candidates[i / 64] >> (i % 64)) & 1u)) continue;
        const RenderEntry& e = ctx.entries[i];
        if (e.mask->empty()) continue;
        EntryRay& er = rays[i];
        er = scratch.grids[ctx.geometry[i]];
        er.entry = &e;
        if (!(er.len > 0.0) || !std::isfinite(er.len)) continue;
        if (!std::isfinite(er.o.x) || !std::isfinite(er.o.y) || !std::isfinite(er.o.z)) continue;
        // Refined: where the interpolated mask can be non-zero; blocky: the voxel cubes.
        const double pad = blocky ? 0.5 : 1.0;
        const glm::dvec3 lo(double(e.mask->lo()[0]) - pad, double(e.mask->lo()[1]) - pad,
                            double(e.mask->lo()[2]) - pad);
        const glm::dvec3 hi(double(e.mask->hi()[0]) + pad, double(e.mask->hi()[1]) + pad,
                            double(e.mask->hi()[2]) + pad);
        if (slab(er, lo, hi, t0, t1)) order.emplace_back(er.tStart, i);
    }
    std::sort(order.begin(), order.end());

    double tOpaque = t1;
    for (const auto& [tStart, index] : order) {
        if (tStart > tOpaque) break;
        const EntryRay& er = rays[index];
        const RenderEntry& e = *er.entry;
        Hit hit;
        hit.entry = &e;
        glm::dvec3 blockyNormal(0.0);
        double opaqueSlack = 0.0;
        bool found = false;
        if (blocky) {
            bool cut = false;
            if (auto r = marchBlocky(er, tOpaque, cut, n)) {
                found = true;
                hit.t = r->first;
                hit.cutFace = cut;
                if (r->second >= 0) {
                    glm::dvec3 axisNormal(0.0);
                    axisNormal[r->second] = 1.0;
                    blockyNormal = glm::transpose(ctx.indexFromWorld[ctx.geometry[index]]) * axisNormal;
                }
            }
        } else {
            const double w = 1.0 / er.len, h = w / ctx.scene.quality.stepsPerVoxel;
            SampleRange samples;
            if (partial) samples = {sampleAt(er, h, tPartIn), sampleAt(er, h, tPartOut)};
            if (auto r = marchRefined(ctx, er, tOpaque + 1.01 * (h + 2.0 * w), samples, n)) {
                found = true;
                hit = *r;
                hit.entry = &e;
            }
            opaqueSlack = partial ? 1.01 * (h + 4.0 * w) : 0.0;
        }
        if (!found || (!partial && hit.t > tOpaque)) continue;
        ++n.hits;
        shadeHit(ctx, index, er, ray, cutNormal, blocky ? &blockyNormal : nullptr, hit, n);
        hits.push_back(hit);
        if (e.style.opacity >= 1.0) tOpaque = std::min(tOpaque, hit.t + opaqueSlack);
    }
    if (!partial) keepVisible(hits);
    return hits;
}

void validateQuality(const Quality& q, const ImageSpec& image) {
    const int r = int(std::lround(std::sqrt(double(q.raysPerPixel))));
    if (q.raysPerPixel < 1 || q.raysPerPixel > 64 || r * r != q.raysPerPixel)
        throw InputError("quality.rays_per_pixel must be a square in 1..64 (1, 4, 9, 16...), got " +
                         std::to_string(q.raysPerPixel));
    if (!(q.stepsPerVoxel > 0.0 && q.stepsPerVoxel <= 64.0))
        throw InputError("quality.steps_per_voxel must be in (0, 64]");
    if (image.width < 1 || image.height < 1 || image.width > 16384 || image.height > 16384)
        throw InputError("image size must be 1..16384 pixels per side");
}

Context makeContext(const Scene& scene, const std::vector<RenderEntry>& entries) {
    validateQuality(scene.quality, scene.image);
    if (!(scene.light.attenuationMm >= 0.0) || !std::isfinite(scene.light.attenuationMm))
        throw InputError("light.attenuation_mm must be a finite number of mm, 0 or more (0: no "
                         "fall-off)");
    Context ctx{scene, entries, {}, {}, {}, glm::dvec3(0.0), glm::dvec3(0.0), {}, {}};
    for (const RenderEntry& e : entries) {
        if (!e.mask) throw UsageError("entry '" + e.name + "' has no mask");
        if (e.surface == SurfaceSource::Ellipsoids && (e.ellipsoids.empty() || !e.surfaceField))
            throw UsageError("entry '" + e.name + "': sources are not resolved");
        if ((e.surface == SurfaceSource::Threshold || e.normal != NormalSource::Mask) && !e.surfaceField)
            throw UsageError("entry '" + e.name + "': sources are not resolved");
        const glm::dmat4& m = e.mask->voxelFromWorld();
        const auto same = std::find(ctx.voxelFromWorld.begin(), ctx.voxelFromWorld.end(), m);
        ctx.geometry.push_back(size_t(same - ctx.voxelFromWorld.begin()));
        if (same == ctx.voxelFromWorld.end()) {
            ctx.voxelFromWorld.push_back(m);
            ctx.indexFromWorld.push_back(glm::dmat3(m));
        }
        const glm::dvec3 sp = e.textureField ? e.textureField->geometry().spacing : glm::dvec3(0.0);
        ctx.textureDepthMm.push_back(std::min({sp.x, sp.y, sp.z}));
    }
    const Box b = entriesBounds(entries);
    // Interpolation reaches one voxel past the cubes: pad by the largest voxel diagonal.
    double pad = 0.0;
    for (const RenderEntry& e : entries) pad = std::max(pad, 2.0 * glm::length(e.mask->geometry().spacing));
    ctx.reachMin = b.min - pad;
    ctx.reachMax = b.max + pad;
    return ctx;
}

}  // namespace

Box entriesBounds(const std::vector<RenderEntry>& entries) {
    Box b{glm::dvec3(kInf), glm::dvec3(-kInf)};
    for (const RenderEntry& e : entries) {
        if (!e.mask || e.mask->empty()) continue;
        b.min = glm::min(b.min, e.mask->worldMin());
        b.max = glm::max(b.max, e.mask->worldMax());
    }
    return b;
}

RayHit traceRay(const Scene& scene, const std::vector<RenderEntry>& entries, const Ray& ray) {
    const Context ctx = makeContext(scene, entries);
    RenderStats n;
    Scratch scratch;
    const std::vector<Hit>& hits = traceHits(ctx, ray, nullptr, n, scratch);
    RayHit out;
    if (hits.empty()) return out;
    out.hit = true;
    out.t = hits.front().t;
    out.id = hits.front().entry->id;
    out.normal = hits.front().normal;
    out.colour = hits.front().colour;
    out.cutFace = hits.front().cutFace;
    return out;
}

Dims2 passSize(RenderPass pass, int width, int height) {
    if (pass != RenderPass::Coarse) return {width, height};
    return {(width + kCoarseStride - 1) / kCoarseStride, (height + kCoarseStride - 1) / kCoarseStride};
}

namespace {

/// The rows' counters added up, for a trace of `rays` rays.
RenderStats statsOf(const std::vector<RenderStats>& rowCounters, int64_t rays) {
    RenderStats stats;
    for (const RenderStats& c : rowCounters) stats.addCounters(c);
    stats.rays = rays;
    return stats;
}

int raysPerSide(const Scene& scene) {
    return int(std::lround(std::sqrt(double(scene.quality.raysPerPixel))));
}

/// Ray (sx, sy) of pixel (x, y): stratified over the pixel.
Ray pixelRay(const Camera& camera, int x, int y, int sx, int sy, int side) {
    return camera.ray(x + (sx + 0.5) / side, y + (sy + 0.5) / side);
}

}  // namespace

RenderImage blankImage(int width, int height) {
    RenderImage img;
    img.width = width;
    img.height = height;
    const size_t pixels = size_t(width) * size_t(height);
    img.rgb.assign(pixels * 3, 0.0f);
    img.depth.assign(pixels, 0.0f);
    img.id.assign(pixels, 0u);
    img.normal.assign(pixels * 3, 0.0f);
    img.cutFace.assign(pixels, 0u);
    return img;
}

RenderResult renderScene(const Scene& scene, const std::vector<RenderEntry>& entries, bool threaded,
                         const Progress* progress, RenderPass pass, const RenderImage* coarse) {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    const Context ctx = makeContext(scene, entries);
    const int w = scene.image.width, h = scene.image.height;
    const Dims2 coarseSize = passSize(RenderPass::Coarse, w, h);
    if (pass == RenderPass::Rest &&
        (!coarse || coarse->width != coarseSize.width || coarse->height != coarseSize.height))
        throw UsageError("the rest pass of a frame needs the coarse pass of the same frame");
    const Camera camera(scene.camera, entriesBounds(entries), w, h);
    const EntryTiles tiles(camera, entries, w, h);
    const Dims2 size = passSize(pass, w, h);
    RenderImage img = blankImage(size.width, size.height);
    const int side = raysPerSide(scene);
    const glm::dvec3 background = decodeSrgb(scene.image.background);
    std::vector<RenderStats> rowCounters(static_cast<size_t>(size.height));
    std::vector<int64_t> rowPixels(static_cast<size_t>(size.height), 0);
    const auto prepared = Clock::now();

    // The rest pass takes the coarse pass's pixels as they are: they are the same pure function.
    const auto copyCoarsePixel = [&](size_t from, size_t p) {
        for (int c = 0; c < 3; ++c) {
            img.rgb[3 * p + c] = coarse->rgb[3 * from + c];
            img.normal[3 * p + c] = coarse->normal[3 * from + c];
        }
        img.depth[p] = coarse->depth[from];
        img.id[p] = coarse->id[from];
        img.cutFace[p] = coarse->cutFace[from];
    };

    forRows(size.height, threaded, [&](int y0, int y1) {
        PixelComposite pixel;
        Scratch scratch;
        for (int row = y0; row < y1; ++row) {
            RenderStats& n = rowCounters[size_t(row)];
            const int y = pass == RenderPass::Coarse ? row * kCoarseStride : row;
            for (int col = 0; col < size.width; ++col) {
                // Every 16 pixels: a superseded frame stops within milliseconds even when a row
                // of many rays per pixel takes tens of them.
                if (progress && col % 16 == 0) progress->checkCancelled();
                const int x = pass == RenderPass::Coarse ? col * kCoarseStride : col;
                const size_t p = size_t(row) * size.width + col;
                if (pass == RenderPass::Rest && x % kCoarseStride == 0 && y % kCoarseStride == 0) {
                    copyCoarsePixel(size_t(y / kCoarseStride) * coarseSize.width + x / kCoarseStride, p);
                    continue;
                }
                // Pixel (x, y) of the frame into pixel p of img: a pure function of the scene.
                pixel.clear();
                for (int sy = 0; sy < side; ++sy)
                    for (int sx = 0; sx < side; ++sx)
                        pixel.addRay(traceHits(ctx, pixelRay(camera, x, y, sx, sy, side),
                                               tiles.at(x, y), n, scratch),
                                     background);
                pixel.write(img, p);
                ++rowPixels[size_t(row)];
            }
        }
    });

    int64_t traced = 0;
    for (int64_t n : rowPixels) traced += n;
    RenderStats stats = statsOf(rowCounters, traced * side * side);
    stats.prepareSeconds = std::chrono::duration<double>(prepared - start).count();
    stats.traceSeconds = std::chrono::duration<double>(Clock::now() - prepared).count();
    return RenderResult{std::move(img), stats, camera};
}

RenderStats traceFrameHits(const Scene& scene, const std::vector<RenderEntry>& entries,
                           const ZPart& part, bool threaded, const Progress* progress,
                           const RayHitsSink& sink) {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    Context ctx = makeContext(scene, entries);
    if (!(part.zLo <= part.zHi))
        throw UsageError("a part of z needs zLo <= zHi");
    if (!part.whole() && scene.quality.blocky)
        throw InputError("quality.blocky: voxel faces are rendered by one process (cryoatlas "
                         "render), not by parts of z");
    ctx.part = part;
    const int w = scene.image.width, h = scene.image.height;
    const Camera camera(scene.camera, entriesBounds(entries), w, h);
    const EntryTiles tiles(camera, entries, w, h);
    const int side = raysPerSide(scene);
    std::vector<RenderStats> rowCounters(static_cast<size_t>(h));
    const auto prepared = Clock::now();
    forRows(h, threaded, [&](int y0, int y1) {
        Scratch scratch;
        for (int y = y0; y < y1; ++y) {
            RenderStats& n = rowCounters[size_t(y)];
            for (int x = 0; x < w; ++x) {
                if (progress && x % 16 == 0) progress->checkCancelled();
                const size_t first = (size_t(y) * size_t(w) + size_t(x)) * size_t(side * side);
                for (int sy = 0; sy < side; ++sy)
                    for (int sx = 0; sx < side; ++sx)
                        sink(first + size_t(sy * side + sx),
                             traceHits(ctx, pixelRay(camera, x, y, sx, sy, side), tiles.at(x, y),
                                       n, scratch));
            }
        }
    });
    RenderStats stats = statsOf(rowCounters, int64_t(w) * h * side * side);
    stats.prepareSeconds = std::chrono::duration<double>(prepared - start).count();
    stats.traceSeconds = std::chrono::duration<double>(Clock::now() - prepared).count();
    return stats;
}

}  // namespace cryoatlas::render
