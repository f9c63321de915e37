// Colour samples and their fit, for `sample`, `fit` and the API's samples and fit endpoints: the
// triples inside outlines drawn on slices of any axis of a colour source, and the robust
// ellipsoid fit of them with f, reported as the curator looks at it: kept and rejected triples
// and the ellipsoid's shadow on the three planes of the scatter plot (segment/fit_plot.h).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "segment/ellipsoid.h"
#include "segment/fit_plot.h"
#include "segment/recipe.h"
#include "store/atlas.h"

namespace cryoatlas::app {

class AtlasResolver;

struct SampleSet {
    segment::SourceRef source;
    std::vector<segment::Outline> outlines;
    std::vector<Rgb8> triples;           ///< outline by outline, rows up, u across
    std::vector<int64_t> perOutline;     ///< how many each outline gave
};

/// The triples inside `outlines` on colour source `source` (its voxels through `resolver`, which
/// keeps them loaded across calls). UsageError when the source is not colour; InputError naming
/// the outline when it is off its slice.
SampleSet sampleOutlines(const store::Atlas& atlas, AtlasResolver& resolver,
                         const std::string& source, const std::vector<segment::Outline>& outlines);

struct FitReport {
    segment::EllipsoidFit fit;
    segment::Ellipse2 shadows[3];  ///< on the (R,G), (R,B), (G,B) planes
};
FitReport fitSamples(const SampleSet& samples, double f);

/// The fit for the workbench: summary, the three shadows, and the distinct triples with their
/// counts, kept and rejected (at most maxTriples of each, the most frequent first).
nlohmann::json toJson(const FitReport& r, const SampleSet& s, size_t maxTriples = 20000);

/// An outline as JSON ({"axis", "slice", "polygon"[, "source"]}) and back (InputError naming
/// `what`).
nlohmann::json toJson(const segment::Outline& o);
segment::Outline outlineFromJson(const nlohmann::json& j, const std::string& what);

}  // namespace cryoatlas::app
