// Replay: recompute entry versions from the raw sources and their recipes, and compare with the
// recorded mask hash; a version whose recomputation matches must also have a stored blob that
// decodes to that hash (a damaged or missing blob fails it, with the damage named). The
// targets' dependencies (entries their recipes use, at pinned versions) are recomputed too, and
// a dependent is computed from its dependencies' recomputed masks, never from stored ones, so a
// replay checks the whole chain from raw data. Versions run in commit order, which is a
// topological order, since a dependency is always committed before what uses it; a recomputed
// mask is kept only while a later version still needs it. Store knows nothing of recipes: the
// caller recomputes one version from its recipe and its dependencies' masks.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "atlas/core/mask.h"
#include "store/atlas.h"

namespace cryoatlas::store {

struct ReplayOutcome {
    VersionRecord version;
    bool requested = true;      ///< false for a dependency replayed for a requested version
    bool matched = false;
    std::string recomputedHash;
    int64_t added = 0, removed = 0;  ///< voxels in the recomputed mask only / the stored only
    double seconds = 0.0;
    std::string error;               ///< why it could not be recomputed or compared
};

/// Gives a dependency's recomputed mask.
using DependencyMasks = std::function<const Mask&(const VersionRef& ref)>;
/// Recomputes one mask version (its mask on its source's grid).
using Recompute = std::function<Mask(const VersionRecord& version, const DependencyMasks& deps)>;
/// Recomputes one mask version's hash only, its mask never held whole (a recipe run by slabs).
using RecomputeHash =
    std::function<std::string(const VersionRecord& version, const DependencyMasks& deps)>;

/// Replays `targets` (all mask versions of the atlas when empty; NAME means every version of
/// NAME, NAME@V one version) and their dependencies. `onOutcome` sees each result as it comes.
/// Throws NotFoundError for an unknown target; recompute failures land in outcomes. With
/// `recomputeHash`, the versions that no other replayed version depends on are recomputed by it
/// instead (their masks are needed by nobody); a mismatch then reports no voxel difference.
std::vector<ReplayOutcome> replay(const Atlas& atlas, const std::vector<VersionRef>& targets,
                                  const Recompute& recompute,
                                  const std::function<void(const ReplayOutcome&)>& onOutcome = {},
                                  const RecomputeHash& recomputeHash = {});

}  // namespace cryoatlas::store
