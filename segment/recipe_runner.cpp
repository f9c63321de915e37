#include "segment/recipe_runner.h"

#include <chrono>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "segment/fill_holes.h"
#include "segment/mask_resample.h"
#include "segment/recipe_step_support.h"
#include "segment/region_shape.h"
#include "segment/samples.h"
#include "segment/slice_interpolation.h"
#include "segment/smoothing.h"

namespace cryoatlas::segment {

namespace {

using Clock = std::chrono::steady_clock;

/// The state a run carries from step to step.
class Run {
public:
    Run(const Recipe& recipe, RecipeResolver& resolver, const RunOptions& options, RecipeResult& out)
        : mRecipe(recipe), mResolver(resolver), mThreaded(options.threaded), mOut(out),
          mFull(&resolver.source(recipe.source)), mSource(mFull) {
        if (options.window) {
            // The run works on the window's voxels only; voxel coordinates of the recipe (boxes,
            // polygons, brush points, seeds) are shifted into it, world ones need nothing.
            mOffset = options.window->begin;
            mCropped = cropVolume(*mFull, options.window->begin, options.window->end);
            mSource = &*mCropped;
        }
        mGeometry = geometryOf(*mSource);
        mDims = dimsOf(*mSource);
        mOut.mask = Mask(mDims, mGeometry);
    }

    /// Runs steps[i]; `next` is the step after it (or null), for work it lets this one skip.
    void step(size_t i, const RecipeStep* next) {
        mIndex = i;
        mNext = next;
        mNote.clear();
        std::visit(*this, mRecipe.steps[i]);
        mOut.mask.geometry() = mGeometry;
    }
    const std::string& note() const { return mNote; }

    void operator()(const ClassifyStep& s) {
        std::optional<VoxelBox> within = boxOfVoxelRegion(mNext, mDims, mOffset);
        Mask c;
        switch (s.kind) {
            case ClassifyStep::Kind::Ellipsoids: c = classifyColour(s, within); break;
            case ClassifyStep::Kind::Threshold: {
                if (voxelTypeOf(*mSource) == VoxelType::Rgb8)
                    throw InputError("a threshold classifies a scalar, but source '" +
                                     mRecipe.source.name + "' is colour; use ellipsoids");
                c = classifyThreshold(*mSource, s.threshold, within, mThreaded);
                break;
            }
            case ClassifyStep::Kind::Imported: {
                c = importedOnGrid(mResolver, s.imported, dimsOf(*mFull), geometryOf(*mFull),
                                   mRecipe.source.name);
                if (mCropped) {
                    c.geometry() = geometryOf(*mFull);
                    c = resampleMask(c, mDims, mGeometry, mThreaded);
                }
                break;
            }
        }
        c.geometry() = mGeometry;
        switch (s.mode) {
            case CombineMode::Replace: mOut.mask = std::move(c); break;
            case CombineMode::Union: combineInPlace(mOut.mask, c, LogicalOp::Union, mThreaded); break;
            case CombineMode::Intersect:
                combineInPlace(mOut.mask, c, LogicalOp::Intersect, mThreaded);
                break;
            case CombineMode::Subtract:
                combineInPlace(mOut.mask, c, LogicalOp::Subtract, mThreaded);
                break;
        }
    }

    void operator()(const RegionStep& s) {
        switch (s.kind) {
            case RegionStep::Kind::VoxelBox:
                mRegion = voxelBoxRegion(mDims, mGeometry, shifted(s.voxelMin), shifted(s.voxelMax));
                break;
            case RegionStep::Kind::WorldBox: mRegion = worldBoxRegion(mDims, mGeometry, s.a, s.b); break;
            case RegionStep::Kind::Sphere:
                mRegion = sphereRegion(mDims, mGeometry, s.a, s.radius);
                break;
            case RegionStep::Kind::Cylinder:
                mRegion = cylinderRegion(mDims, mGeometry, s.a, s.b, s.radius);
                break;
            case RegionStep::Kind::Inside: mRegion = entryOnGrid(s.inside); break;
        }
        combineInPlace(mOut.mask, *mRegion, LogicalOp::Intersect, mThreaded);
    }

    void operator()(const MorphologyStep& s) {
        mOut.mask = applyMorphology(mOut.mask, s.op, s.element, mThreaded);
    }
    void operator()(const MarginStep& s) { mOut.mask = marginMask(mOut.mask, s.distanceMm, mThreaded); }
    void operator()(const HollowStep& s) {
        mOut.mask = hollowMask(mOut.mask, s.thicknessMm, s.side, mThreaded);
    }
    void operator()(const FillHolesStep& s) {
        const Mask* region = mRegion ? &*mRegion : nullptr;
        mOut.mask = s.axis ? fillHolesPerSlice(mOut.mask, *s.axis, s.background, region, mThreaded)
                           : fillHoles(mOut.mask, s.background, region, mThreaded);
    }

    void operator()(const ComponentsStep& s) {
        ComponentChoice choice = componentChoiceOf(s, mGeometry.voxelVolumeMm3());
        for (VoxelIndex& seed : choice.seeds) seed = shifted(seed);
        ComponentSelection sel = selectComponentsCounted(mOut.mask, choice, mThreaded);
        mOut.mask = std::move(sel.mask);
        mOut.componentCount = sel.componentCount;
    }

    void operator()(const SmoothStep& s) {
        if (s.method == SmoothStep::Method::Gaussian)
            mOut.mask = gaussianMask(mOut.mask, s.sigmaMm, mThreaded);
        else
            mOut.mask = medianMask(mOut.mask, medianRadius(s.radius, s.unit, mGeometry.spacing),
                                   mThreaded);
    }

    void operator()(const LogicalStep& s) {
        const Mask other = entryOnGrid(s.entry);
        combineInPlace(mOut.mask, other, s.op, mThreaded);
    }

    void operator()(const EditStep& s) {
        if (s.kind == EditStep::Kind::Polygon) {
            // The whole volume checks the polygon against its slice; a window takes its part.
            const Dims full = dimsOf(*mFull);
            const Mask inFull = rasterizePolygon(s.polygon, s.plane, full, "polygon");
            SlicePlane plane = s.plane;
            plane.index -= mOffset[size_t(plane.axis)];
            if (plane.index < 0 || plane.index >= mDims[size_t(plane.axis)]) return;
            Mask slice = inFull;
            if (mCropped) {
                const auto a = planeAxes(plane.axis);
                slice = Mask({mDims[size_t(a[0])], mDims[size_t(a[1])], 1});
                for (int64_t v = 0; v < slice.dim(1); ++v)
                    for (int64_t u = 0; u < slice.dim(0); ++u)
                        if (inFull.get(u + mOffset[size_t(a[0])], v + mOffset[size_t(a[1])], 0))
                            slice.set(u, v, 0, true);
            }
            Mask current = extractSlice(mOut.mask, plane);
            combineInPlace(current, slice, s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract,
                           false);
            insertSlice(mOut.mask, plane, current);
            return;
        }
        BrushStroke stroke = s.brush;
        if (s.brushInMm) {
            const glm::dmat4 voxelFromWorld = mGeometry.voxelFromWorld();
            for (glm::dvec3& p : stroke.points) p = glm::dvec3(voxelFromWorld * glm::dvec4(p, 1.0));
        } else {
            for (glm::dvec3& p : stroke.points)
                p -= glm::dvec3(double(mOffset[0]), double(mOffset[1]), double(mOffset[2]));
        }
        const Mask painted = brushMask(stroke, mDims, mGeometry);
        combineInPlace(mOut.mask, painted, s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract,
                       mThreaded);
    }

    void operator()(const FillBetweenStep& s) {
        if (s.outlines.empty()) {
            const Mask filled = interpolateSlices(mOut.mask, s.axis, mThreaded);
            combineInPlace(mOut.mask, filled, LogicalOp::Union, mThreaded);
            return;
        }
        Mask keys(mDims, mGeometry);
        for (size_t i = 0; i < s.outlines.size(); ++i) {
            const Outline& o = s.outlines[i];
            const Mask slice =
                rasterizePolygon(o.polygon, o.plane, mDims, "outlines[" + std::to_string(i) + "]");
            Mask current = extractSlice(keys, o.plane);
            combineInPlace(current, slice, LogicalOp::Union, false);
            insertSlice(keys, o.plane, current);
        }
        const Mask filled = interpolateSlices(keys, s.axis, mThreaded);
        combineInPlace(mOut.mask, filled,
                       s.mode == EditMode::Add ? LogicalOp::Union : LogicalOp::Subtract, mThreaded);
    }

private:
    VoxelIndex shifted(const VoxelIndex& p) const {
        return {p[0] - mOffset[0], p[1] - mOffset[1], p[2] - mOffset[2]};
    }

    Mask classifyColour(const ClassifyStep& s, const std::optional<VoxelBox>& within) {
        const auto* rgb = std::get_if<Volume<Rgb8>>(mSource);
        if (!rgb)
            throw InputError("ellipsoids classify colour, but source '" + mRecipe.source.name +
                             "' is " + std::string(voxelTypeName(voxelTypeOf(*mSource))) +
                             "; use a threshold");
        StepFits fits = fitColourClasses(s, mIndex, [&](const Outline& o, const std::string& of) {
            return collectSamples(outlineSource(o, of), {o}, of);
        });
        EllipsoidSet set;
        for (const EllipsoidFit& fit : fits.fits) {
            set.ellipsoids.push_back(fit.ellipsoid);
            mOut.ellipsoids.ellipsoids.push_back(fit.ellipsoid);
        }
        mOut.fits.push_back(std::move(fits));
        return classify(*rgb, set, s.method, within, mThreaded);
    }

    const Volume<Rgb8>& outlineSource(const Outline& o, const std::string& field) {
        if (o.source.empty() || o.source == mRecipe.source.name) return std::get<Volume<Rgb8>>(*mFull);
        for (const SourceRef& ref : mRecipe.sources)
            if (ref.name == o.source) {
                const AnyVolume& v = mResolver.source(ref);
                const auto* rgb = std::get_if<Volume<Rgb8>>(&v);
                if (!rgb)
                    throw InputError(field + ": source '" + o.source + "' is " +
                                     std::string(voxelTypeName(voxelTypeOf(v))) +
                                     ", not colour; outlines sample colour triples");
                return *rgb;
            }
        throw InputError(field + ": source '" + o.source + "' is not pinned in the recipe's sources");
    }

    Mask entryOnGrid(const EntryRef& ref) {
        return segment::entryOnGrid(mResolver, ref, mDims, mGeometry, mThreaded, mNote);
    }

    const Recipe& mRecipe;
    RecipeResolver& mResolver;
    bool mThreaded;
    RecipeResult& mOut;
    const AnyVolume* mFull;                ///< the recipe's source
    std::optional<AnyVolume> mCropped;     ///< its window, when the run has one
    const AnyVolume* mSource;              ///< what the steps work on: mFull or mCropped
    Dims mOffset{0, 0, 0};                 ///< the window's first voxel in the source
    Geometry mGeometry;
    Dims mDims;
    std::optional<Mask> mRegion;  ///< the last region, the border 3-D fill-holes does not cross
    size_t mIndex = 0;
    const RecipeStep* mNext = nullptr;
    std::string mNote;
};

}  // namespace

MaskRows RecipeResolver::entryRows(const EntryRef& ref, const Dims& dims, const Geometry& geometry,
                                   bool threaded, std::string& note) {
    auto mask = std::make_shared<const Mask>(entryOnGrid(*this, ref, dims, geometry, threaded, note));
    return [mask](int64_t z0, int64_t z1) { return maskRows(*mask, z0, z1); };
}

std::unique_ptr<SlabReader> RecipeResolver::sourceSlabs(const SourceRef& ref) {
    return memoryReader(source(ref));
}

Mask RecipeResolver::importedMask(const ImportedLabel& ref, const Dims&, const Geometry&,
                                  const std::string& sourceName) {
    throw InputError("the recipe imports " + ref.file + " onto source '" + sourceName +
                     "', but this caller cannot read label files");
}

RecipeResult runRecipe(const Recipe& recipe, RecipeResolver& resolver, const RunOptions& options) {
    checkUntil(recipe, options.until);
    RecipeResult out;
    Run run(recipe, resolver, options, out);
    const size_t count = options.until ? *options.until + 1 : recipe.steps.size();
    const double voxelVolume = geometryOf(resolver.source(recipe.source)).voxelVolumeMm3();
    Progress& progress = options.progress ? *options.progress : Progress::none();
    progress.begin("recipe", int64_t(count), "steps");
    for (size_t i = 0; i < count; ++i) {
        progress.checkCancelled();
        const RecipeStep& s = recipe.steps[i];
        const auto t0 = Clock::now();
        try {
            run.step(i, i + 1 < recipe.steps.size() ? &recipe.steps[i + 1] : nullptr);
        } catch (const Error&) {
            rethrowWithPrefix(stepPrefix(i, s));
        }
        StepReport r;
        r.index = i;
        r.op = stepOp(s);
        r.step = describeStep(s);
        r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        r.voxels = out.mask.count();
        r.volumeMm3 = double(r.voxels) * voxelVolume;
        r.note = run.note();
        out.steps.push_back(std::move(r));
        out.stepsRun = i + 1;
        progress.advance();
    }
    progress.end();
    out.hash = hashMask(out.mask);
    out.stats = maskStats(out.mask, options.threaded);
    return out;
}

void recordFits(Recipe& recipe, const RecipeResult& result) {
    for (const StepFits& f : result.fits) {
        auto* c = std::get_if<ClassifyStep>(&recipe.steps[f.step]);
        if (!c) continue;
        for (size_t i = 0; i < c->classes.size() && i < f.fits.size(); ++i)
            c->classes[i].recorded = f.fits[i].ellipsoid;
    }
}

}  // namespace cryoatlas::segment
