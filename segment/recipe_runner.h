// Running a recipe: a pure function of (raw volumes, recipe). The steps run in the recipe's order
// on a mask that starts empty, each timed and counted; a run may stop after any step (what an
// interactive editor previews). Sources and other entries come through a RecipeResolver that the
// caller provides (atlas/app backs it with the atlas), so segment never links store. An entry
// mask on another grid than the source's (a CT entry used by a colour recipe) is resampled onto
// the source's grid through world coordinates, nearest neighbour at voxel centres. Every step is
// deterministic and independent of the thread count, so the mask, and its hash, are bit-identical
// across runs, machines and threads: what replay checks.
//
// Work a step does not need is skipped: a classification followed by a voxel-box region is
// computed inside the box only (the same mask, since the region then clears the rest).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/mask.h"
#include "atlas/core/mask_stats.h"
#include "atlas/core/progress.h"
#include "atlas/core/slab_reader.h"
#include "atlas/core/volume.h"
#include "segment/recipe.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {

/// Rows z0 <= z < z1 of a mask of the whole volume, as a mask of those rows (a run by slabs asks
/// for each row once, in increasing z).
using MaskRows = std::function<Mask(int64_t z0, int64_t z1)>;

/// Supplies what a recipe names. Implementations throw NotFoundError for unknown names and
/// InputError when a source's recorded content hash differs from the recipe's.
class RecipeResolver {
public:
    virtual ~RecipeResolver() = default;
    /// A source volume (with its geometry), the recipe's or one its outlines use; the reference
    /// stays valid during the run.
    virtual const AnyVolume& source(const SourceRef& ref) = 0;
    /// The same source read by z-slabs, which is how a run by slabs (recipe_slabs.h) reads it,
    /// so that a source larger than memory is never loaded whole. The default reads source()
    /// in memory; atlas/app reads the blob in place. Errors as source().
    virtual std::unique_ptr<SlabReader> sourceSlabs(const SourceRef& ref);
    /// The mask of another entry at a pinned version, with its own geometry (any grid).
    virtual Mask entryMask(const EntryRef& ref) = 0;
    /// The same entry's mask on the grid (dims, geometry) by rows, for a run by slabs. The
    /// default loads entryMask whole (resampled when on another grid, which `note` then says, as
    /// entryOnGrid does); atlas/app reads only the rows' blocks of the stored sparse grid.
    virtual MaskRows entryRows(const EntryRef& ref, const Dims& dims, const Geometry& geometry,
                               bool threaded, std::string& note);
    /// The mask an imported label file holds for `ref`, on the grid (dims, geometry) of the
    /// source named `sourceName`. Implementations re-read the file and throw InputError when its
    /// content hash is not ref.hash or its grid is not the source's. segment reads no files
    /// itself, so the default refuses.
    virtual Mask importedMask(const ImportedLabel& ref, const Dims& dims, const Geometry& geometry,
                              const std::string& sourceName);
};

/// What one step did.
struct StepReport {
    size_t index = 0;         ///< 0-based, as in the recipe's "steps" (steps[index])
    std::string op;           ///< "classify", "open", "margin", ...
    std::string step;         ///< describeStep: "open ball r=1 vox", ...
    double seconds = 0;       ///< wall time
    int64_t voxels = 0;       ///< set voxels after the step
    double volumeMm3 = 0;     ///< their volume
    std::string note;         ///< e.g. "fat@1 resampled from source ct (nearest neighbour)"
};

/// The ellipsoid fits of one classify step, one per colour class.
struct StepFits {
    size_t step = 0;
    std::vector<EllipsoidFit> fits;
};

struct RunOptions {
    /// Stop after steps[until] (0-based); none: run every step.
    std::optional<size_t> until;
    bool threaded = true;
    /// Run on this box of the source only (half-open voxel indices): every step sees the box as
    /// its volume, with the recipe's voxel coordinates shifted into it. Exact inside the box
    /// wherever the box holds everything a step reads (recipe_preview.h plans such boxes).
    std::optional<VoxelBox> window;
    /// Told of each step as it finishes ("steps", one unit a step) and asked before each step
    /// whether the run was cancelled (CancelledError then; the partial mask is dropped).
    Progress* progress = nullptr;
};

struct RecipeResult {
    Mask mask;                   ///< on the source's grid, with its geometry
    std::string hash;            ///< hashMask(mask)
    MaskStats stats;
    int64_t componentCount = 0;  ///< components before the last choice (0 when there is none)
    EllipsoidSet ellipsoids;     ///< every colour class as refitted, in step order
    std::vector<StepFits> fits;
    std::vector<StepReport> steps;
    size_t stepsRun = 0;         ///< steps that ran (all, or until + 1)
};

/// Runs the recipe. Throws InputError "steps[i] (op): ..." for a recipe that does not fit its
/// sources (wrong modality, outlines off their slice, a recorded ellipsoid that its outlines no
/// longer give, an `until` beyond the last step); the resolver's errors keep their type and get
/// the step prefixed.
RecipeResult runRecipe(const Recipe& recipe, RecipeResolver& resolver, const RunOptions& options = {});

/// Writes the fits of `result` into the recipe's colour classes as their recorded ellipsoids
/// (what a commit stores, so that replay also checks the fit).
void recordFits(Recipe& recipe, const RecipeResult& result);

}  // namespace cryoatlas::segment
