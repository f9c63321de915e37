// Generating the phantom and writing it to a directory, for `phantom` and the demo: the synthetic
// body with exact ground truth (ingest/phantom.h) as RGB and CT slice stacks, labels.nrrd,
// phantom.json and the CT landmarks.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "ingest/phantom.h"

namespace cryoatlas::app {

struct PhantomRequest {
    std::string out;  ///< must not exist, or be an empty directory
    ingest::PhantomOptions phantom;
};

struct PhantomResult {
    std::string out;
    uint64_t seed = 1;
    Dims rgbDims{}, ctDims{}, labelDims{};
    std::string rgbHash, ctHash, labelHash;
    size_t objects = 0;
    double generateSeconds = 0, writeSeconds = 0;
    nlohmann::json description;  ///< phantom.json
};
nlohmann::json toJson(const PhantomResult& r);

/// Generates the phantom and writes it to r.out; removes what it wrote when anything fails.
/// Throws UsageError (field "out") when r.out is not fresh.
PhantomResult makePhantom(const PhantomRequest& r, const Execution& exec);

/// Throws UsageError naming `what` and `field` unless `dir` is absent or an empty directory.
void requireFreshDirectory(const std::string& dir, const std::string& what,
                           const std::string& field = "out");

}  // namespace cryoatlas::app
