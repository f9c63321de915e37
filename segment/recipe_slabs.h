// Running a recipe by z-slabs, for sources larger than memory (the full-resolution Visible Human
// is 2048 x 1216 x 5189 colour voxels, 38.8 GB): the mask is never held whole. Its hash, its
// stats and its slabs (to a sink that writes the blob leaf by leaf, core/mask_grid.h's
// MaskGridBuilder) are produced as the slabs pass, and they equal the whole-volume run's
// (runRecipe) bit for bit.
//
// How. Each step becomes a stage of a pull pipeline that produces rows z0 <= z < z1 of the mask
// after that step, on request, in increasing z. A stage keeps the rows it gave last, so the
// overlap of consecutive requests is not computed again, and each row of each stage is computed
// exactly once (its voxel count is the step's report):
//  - pointwise steps (classify, which reads its slab of the source; region; logical with an
//    entry; a polygon edit) work on the requested rows alone;
//  - local steps (morphology, margin, hollow, smoothing, 2-D hole filling in z slices) ask the
//    stage before them for their rows plus a halo of as many rows as the step reaches along z,
//    run the whole-volume function on that, and keep the rows asked for. The halo reaches past
//    every row that the slab's artificial ends can influence, so the kept rows are exact, and at
//    the volume's real ends the slab has the volume's ends, so the border conventions hold;
//  - global steps (connected components, 3-D hole filling) first pull every row of the stage
//    before them in fixed slabs, labelling each and joining labels across slab faces with a
//    union-find (slab_components.h), and write those rows to a scratch spool (core/row_spool.h);
//    then they serve requests from the spool, relabelling each fixed slab once.
// Memory is some slabs per stage plus the union-find's labels that touch slab faces, and the
// spool goes to a file when a scratch directory is given.
//
// Fill-between-slices along z interpolates the rows from its first key slice to its last at once
// (key outlines are known up front; the mask's own keys after a pass over it, as a global
// step). Not by slabs yet (an InputError before any work, naming the step): fill-between-slices
// along x or y and 2-D hole filling in x or y slices, whose planes span every slab. Imported
// label files, and entries on another grid, are read whole.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>

#include "atlas/core/mask.h"
#include "atlas/core/progress.h"
#include "atlas/core/ranks.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"

namespace cryoatlas::segment {

struct SlabRunOptions {
    /// Rows of each slab that the run sweeps (and of each fixed slab of a global step), >= 1.
    int64_t slabDepth = 64;
    /// How much of the source one read takes at most (a whole number of slices, at least one,
    /// dividing slabDepth); the next read is made while this one is classified, and the kernel is
    /// told of the 256 MB after it.
    int64_t readBytes = int64_t(64) << 20;
    /// Stop after steps[until]; none: every step.
    std::optional<size_t> until;
    bool threaded = true;
    /// Where global steps spool their input rows; empty: in memory.
    std::filesystem::path scratchDir;
    /// Told of the slices as the last stage gives them ("slices"), and asked before each slab
    /// whether the run was cancelled (CancelledError).
    Progress* progress = nullptr;
    /// The processes that share the run (null: this one alone). Every process calls
    /// runRecipeBySlabs with the same recipe and options; see below.
    Ranks* ranks = nullptr;
};

/// Runs the recipe by slabs. The result is runRecipe's except that `mask` stays empty (its rows
/// went to `sink`, which may be null, with the rows' sub-grid geometry); hash, stats, component
/// count, fits and step reports are the same (a step's seconds are the time spent in its own
/// stage). Throws as runRecipe, and InputError for the steps listed above and a slab depth < 1.
///
/// Shared by processes (options.ranks): the z range is cut into one part per process
/// (planes nz * r / n .. nz * (r + 1) / n). Each process runs the pipeline for the rows of its
/// part, computing the halo rows that its local steps read from neighbouring parts itself
/// (ghost rows: the halos are a few slices against parts of hundreds), and global steps merge
/// their parts' union-finds (slab_components.h) in one collective each. Rank 0 alone receives
/// every row, in z order: it alone calls `sink`, and its result has the hash and stats of the
/// whole mask (other processes' have an empty hash). Step voxel counts are summed over the
/// parts on every process. A failure on any process is thrown on all of them, with the same
/// message. Refused with several processes: fill-between-slices of the mask's own slices, and
/// fewer slices than processes (UsageError).
RecipeResult runRecipeBySlabs(const Recipe& recipe, RecipeResolver& resolver,
                              const MaskRowsSink& sink, const SlabRunOptions& options = {});

}  // namespace cryoatlas::segment
