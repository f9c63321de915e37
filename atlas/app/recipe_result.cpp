#include "atlas/app/recipe_result.h"

#include "atlas/core/mask_stats.h"

namespace cryoatlas::app {

nlohmann::json toJson(const segment::RecipeResult& r) {
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& s : r.steps) {
        nlohmann::json j = {{"index", s.index},     {"op", s.op},         {"step", s.step},
                            {"seconds", s.seconds}, {"voxels", s.voxels}, {"volumeMm3", s.volumeMm3}};
        if (!s.note.empty()) j["note"] = s.note;
        steps.push_back(j);
    }
    return {{"hash", r.hash},
            {"statistics", toJson(r.stats)},
            {"componentCount", r.componentCount},
            {"stepsRun", r.stepsRun},
            {"steps", steps}};
}

}  // namespace cryoatlas::app
