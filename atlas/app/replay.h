// Replaying entry versions from the raw data, for `replay`, the API's replay job and the demo:
// recipes run through an AtlasResolver whose entries are the replay's own recomputed masks and
// whose sources are hashed again on loading, so a match proves the raw data unchanged too.
#pragma once

#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "store/replay.h"

namespace cryoatlas::app {

struct ReplaySummary {
    std::vector<store::ReplayOutcome> outcomes;
    int64_t matched = 0, total = 0;
    bool allMatched() const { return matched == total; }
};
/// Per version: hashes, match, voxel difference, time; and the counts.
nlohmann::json toJson(const ReplaySummary& s);

/// Replays `targets` (everything when empty) in exec's arena; `onOutcome` sees each version as
/// it is done (exec's progress counts them, and a cancel stops before the next one). Throws
/// NotFoundError for an unknown target. With `slabDepth` > 0, recipes run by z-slabs of that
/// many slices, their sources read in place; the masks that no other replayed version needs are
/// never held whole.
ReplaySummary replayAtlas(const store::Atlas& atlas, const std::vector<store::VersionRef>& targets,
                          const Execution& exec,
                          const std::function<void(const store::ReplayOutcome&)>& onOutcome = {},
                          int64_t slabDepth = 0);

}  // namespace cryoatlas::app
