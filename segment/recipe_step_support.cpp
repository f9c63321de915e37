#include "segment/recipe_step_support.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "segment/mask_resample.h"

namespace cryoatlas::segment {

namespace {

/// The refit must reproduce the recorded ellipsoid; 1e-9 relative allows for nothing but the
/// last bits of a JSON round trip.
bool sameEllipsoid(const Ellipsoid& a, const Ellipsoid& b) {
    auto near = [](double x, double y) { return std::abs(x - y) <= 1e-9 * std::max(1.0, std::abs(x)); };
    for (int i = 0; i < 3; ++i) {
        if (!near(a.centre()[i], b.centre()[i]) || !near(a.sigma2()[i], b.sigma2()[i])) return false;
        for (int k = 0; k < 3; ++k)
            if (!near(std::abs(a.axes()[i][k]), std::abs(b.axes()[i][k]))) return false;
    }
    return near(a.scale(), b.scale());
}

}  // namespace

StepFits fitColourClasses(const ClassifyStep& s, size_t index, const OutlineSamples& samplesOf) {
    StepFits fits{index, {}};
    for (size_t i = 0; i < s.classes.size(); ++i) {
        const ColourClassSpec& spec = s.classes[i];
        const std::string field = "ellipsoids.classes[" + std::to_string(i) + "]";
        std::vector<Rgb8> samples;
        for (size_t o = 0; o < spec.outlines.size(); ++o) {
            const std::vector<Rgb8> part =
                samplesOf(spec.outlines[o], field + ".outlines[" + std::to_string(o) + "]");
            samples.insert(samples.end(), part.begin(), part.end());
        }
        EllipsoidFit fit = fitEllipsoid(samples, spec.f);
        if (spec.recorded && !sameEllipsoid(*spec.recorded, fit.ellipsoid))
            throw InputError(field + ": the recorded ellipsoid differs from the fit of its "
                             "outlines with f = " + std::to_string(spec.f) +
                             "; refit it (cryoatlas fit) or drop the recorded ellipsoid");
        fits.fits.push_back(std::move(fit));
    }
    return fits;
}

std::optional<VoxelBox> boxOfVoxelRegion(const RecipeStep* next, const Dims& dims,
                                         const Dims& offset) {
    const auto* r = next ? std::get_if<RegionStep>(next) : nullptr;
    if (!r || r->kind != RegionStep::Kind::VoxelBox) return std::nullopt;
    VoxelBox b;
    for (size_t a = 0; a < 3; ++a) {
        b.begin[a] = std::clamp<int64_t>(r->voxelMin[a] - offset[a], 0, dims[a]);
        b.end[a] = std::clamp<int64_t>(r->voxelMax[a] + 1 - offset[a], 0, dims[a]);
        b.end[a] = std::max(b.end[a], b.begin[a]);
    }
    return b;
}

ComponentChoice componentChoiceOf(const ComponentsStep& s, double voxelVolumeMm3) {
    ComponentChoice choice = s.choice;
    if (s.minVolumeMm3) {
        // The smallest voxel count whose volume reaches the given one (1e-9 relative slack so a
        // volume of exactly n voxels means n).
        const double n = std::ceil(*s.minVolumeMm3 / voxelVolumeMm3 * (1 - 1e-9));
        choice.minimumSize = int64_t(std::clamp(n, 1.0, 9.0e18));
    }
    return choice;
}

void checkUntil(const Recipe& recipe, const std::optional<size_t>& until) {
    if (until && *until >= recipe.steps.size())
        throw InputError("the recipe has " + std::to_string(recipe.steps.size()) +
                         " steps (steps[0] to steps[" + std::to_string(recipe.steps.size()) +
                         " - 1]); cannot run until steps[" + std::to_string(*until) + "]");
}

Mask entryOnGrid(RecipeResolver& resolver, const EntryRef& ref, const Dims& dims,
                 const Geometry& geometry, bool threaded, std::string& note) {
    Mask m = resolver.entryMask(ref);
    if (sameGrid(m.dims(), m.geometry(), dims, geometry)) {
        m.geometry() = geometry;
        return m;
    }
    note = ref.name + "@" + std::to_string(ref.version) + " resampled from its " +
           formatDims(m.dims()) + " grid (nearest neighbour at voxel centres)";
    return resampleMask(m, dims, geometry, threaded);
}

Mask importedOnGrid(RecipeResolver& resolver, const ImportedLabel& ref, const Dims& dims,
                    const Geometry& geometry, const std::string& sourceName) {
    Mask m = resolver.importedMask(ref, dims, geometry, sourceName);
    if (m.dims() != dims)
        throw InputError("imported " + ref.file + " is on a " + formatDims(m.dims()) +
                         " grid, the source on " + formatDims(dims));
    return m;
}

void rethrowWithPrefix(const std::string& prefix) {
    try {
        throw;
    } catch (const CancelledError&) {
        throw;
    } catch (const NotFoundError& e) {
        throw NotFoundError(prefix + e.what(), e.field());
    } catch (const VerificationError& e) {
        throw VerificationError(prefix + e.what(), e.field());
    } catch (const IoError& e) {
        throw IoError(prefix + e.what(), e.field());
    } catch (const Error& e) {
        throw InputError(prefix + e.what(), e.field());
    }
}

std::string stepPrefix(size_t index, const RecipeStep& step) {
    return "steps[" + std::to_string(index) + "] (" + stepOp(step) + "): ";
}

}  // namespace cryoatlas::segment
