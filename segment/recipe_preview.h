// Previewing a recipe on chosen slices, what an interactive editor shows after every change
// (a new outline, another f): the mask after steps[0..until] on a few slices (the axial, coronal
// and sagittal slices in view), exact, but without running the whole volume when it need not.
//
// Every step is either local (its result at a voxel depends only on voxels within a halo:
// classify, region, morphology, margin, hollow, smoothing, logical, edits, with the halo its
// radius needs per axis) or global (components, fill-holes, fill-between-slices). The plan:
//   - only local steps: each slice is computed on a slab around it, as thick as the steps'
//     halos together, so a 2048 x 1216 slice of a 100-slice source costs a few slices;
//   - global steps, with every global step's input confined to a region's box (the mask is empty
//     outside it, as after a region step; classify and the union of entries or edits widen it,
//     morphology grows it by its halo): one run on that box, grown by the halos;
//   - otherwise the whole volume.
// Each plan computes exactly what the whole-volume run computes on those slices (the tests
// compare them); the plan says which it took.
#pragma once

#include <optional>
#include <vector>

#include "segment/recipe_runner.h"
#include "segment/slice_plane.h"

namespace cryoatlas::segment {

/// The halo a local step needs per index axis (voxels), or nullopt for a global step.
std::optional<std::array<int64_t, 3>> stepHalo(const RecipeStep& step, const glm::dvec3& spacing);

struct SlicePreview {
    SlicePlane plane;
    Mask slice;  ///< dims (nu, nv, 1): the plane's voxels of the mask (slice_plane.h)
};

struct PreviewResult {
    enum class Plan { Slabs, Box, WholeVolume } plan = Plan::WholeVolume;
    std::vector<SlicePreview> slices;
    std::vector<VoxelBox> windows;  ///< what was run: one per slice, one box, or the volume
    std::vector<StepFits> fits;     ///< the colour classes' fits (as a whole run gives them)
    size_t stepsRun = 0;
    /// Whole-volume plans only: each step's report, as runRecipe gives it.
    std::vector<StepReport> steps;
};

/// The mask after steps[0..options.until] (every step when unset) on `planes` of the source.
/// Errors as runRecipe; UsageError for a plane outside the source.
PreviewResult previewRecipe(const Recipe& recipe, RecipeResolver& resolver,
                            const std::vector<SlicePlane>& planes, const RunOptions& options = {});

}  // namespace cryoatlas::segment
