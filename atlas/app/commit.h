// Committing a recipe's result as an entry version, for `commit`, the API's commit job, import and
// the demo: run the recipe against the atlas, record the ellipsoids its outlines gave into the
// stored recipe, and append the version with the entries it used as dependencies. A bad name or
// ontology id is refused before the recipe runs; a cancelled run writes nothing.
#pragma once

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "atlas/core/ranks.h"
#include "segment/recipe.h"
#include "segment/recipe_slabs.h"
#include "store/atlas.h"

namespace cryoatlas::app {

class AtlasResolver;

struct CommitOutcome {
    store::VersionRecord version;
    double seconds = 0.0;  ///< recipe run and commit
};
/// The version (without its recipe) and the time, as `commit --json` and the API print them.
nlohmann::json toJson(const CommitOutcome& c);

/// `request` carries the entry name, message and metadata; source, recipe and dependencies are
/// filled from `recipe`. With `resolver`, several commits share what it loaded (the source
/// volume, an imported label file); without, one is made for this commit. Runs in exec's arena;
/// its progress counts the recipe's steps and may cancel before any is written. With
/// `slabDepth` > 0 the recipe runs by z-slabs of that many slices (segment/recipe_slabs.h), its
/// source read from the blob in place and its mask written to the blob leaf by leaf, never held
/// whole (progress then counts slices); the version is the same.
///
/// Shared by processes (`ranks` of more than one, every process calling this with the same
/// arguments on an atlas they all see): the run by slabs (of 64 slices when slabDepth is 0) is
/// cut into one part of z per process; rank 0 receives every row, writes the blob and alone
/// appends the version. A failure on any process, the commit's included, is thrown on all of
/// them. Only rank 0's outcome has the version.
CommitOutcome commitRecipe(store::Atlas& atlas, segment::Recipe recipe, store::CommitRequest request,
                           const Execution& exec, AtlasResolver* resolver = nullptr,
                           int64_t slabDepth = 0, Ranks* ranks = nullptr);

/// A run by slabs of `depth` slices with the atlas's scratch directory and exec's progress.
segment::SlabRunOptions slabRunOptions(const store::Atlas& atlas, int64_t depth,
                                       const Execution& exec);

/// The entries a recipe uses (segment::recipeDependencies) as the store names versions.
std::vector<store::VersionRef> dependencyVersions(const segment::Recipe& recipe);

}  // namespace cryoatlas::app
