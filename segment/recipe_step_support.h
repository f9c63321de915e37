// What the two recipe runners share, so that a step means the same whether the recipe runs on
// the whole volume (recipe_runner.h) or by z-slabs (recipe_slabs.h): the refit of a classify
// step's colour classes and its check against the recorded ellipsoids, the box a classification
// may be limited to, a components step's choice in voxels, and the "steps[i] (op): " prefix of
// a step's errors.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "segment/recipe.h"
#include "segment/recipe_runner.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {

/// The triples inside one outline of a colour class (`field` names it in errors).
using OutlineSamples = std::function<std::vector<Rgb8>(const Outline& outline, const std::string& field)>;

/// Refits every colour class of classify step `s` (steps[index]) from the samples of its
/// outlines, in order; InputError when a class has a recorded ellipsoid that the fit does not
/// reproduce.
StepFits fitColourClasses(const ClassifyStep& s, size_t index, const OutlineSamples& samples);

/// The box of `next` when it is a voxel-box region, shifted by -offset and clipped to `dims`:
/// what the classification before it can be limited to (the region clears the rest).
std::optional<VoxelBox> boxOfVoxelRegion(const RecipeStep* next, const Dims& dims,
                                         const Dims& offset = {0, 0, 0});

/// The step's choice with a minimum volume in mm^3 turned into voxels of `voxelVolumeMm3`.
ComponentChoice componentChoiceOf(const ComponentsStep& s, double voxelVolumeMm3);

/// InputError unless `until` (0-based) names a step of the recipe.
void checkUntil(const Recipe& recipe, const std::optional<size_t>& until);

/// An entry's mask on the source's grid (`dims`, `geometry`): as stored, or resampled from its
/// own grid (nearest neighbour at voxel centres), which `note` then says.
Mask entryOnGrid(RecipeResolver& resolver, const EntryRef& ref, const Dims& dims,
                 const Geometry& geometry, bool threaded, std::string& note);

/// The imported label's mask on the source's grid (`dims`, `geometry`), through the resolver;
/// InputError when the resolver gives it on another grid.
Mask importedOnGrid(RecipeResolver& resolver, const ImportedLabel& ref, const Dims& dims,
                    const Geometry& geometry, const std::string& sourceName);

/// Rethrows the current exception with `prefix` before its message, keeping its type
/// (CancelledError passes unchanged).
[[noreturn]] void rethrowWithPrefix(const std::string& prefix);

/// "steps[i] (op): ".
std::string stepPrefix(size_t index, const RecipeStep& step);

}  // namespace cryoatlas::segment
