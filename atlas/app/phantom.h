// Generating the phantom and writing it to a directory, for `phantom` and the demo: the synthetic
// body with exact ground truth (ingest/phantom.h) as RGB and CT slice stacks, labels.nrrd,
// phantom.json and the CT landmarks.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "ingest/phantom.h"
#include "store/source_record.h"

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

/// A phantom written straight into an atlas as one colour source, slab by slab (no slice images
/// on the way), for sizes up to the full-resolution Visible Human's: memory is a few slabs and
/// the ground truth's sparse grid, never the volume.
struct PhantomIntoRequest {
    std::string atlas;        ///< an existing atlas
    std::string name = "rgb";  ///< the new source's name
    std::string truth;        ///< where to write the ground truth, a mask grid per object (.vdb); "" = none
    ingest::PhantomOptions phantom;
    size_t slabBytes = 0;  ///< bytes generated at a time; 0: SourceStream's default
};
struct PhantomIntoResult {
    store::SourceRecord source;
    std::string truth;      ///< the .vdb written, or ""
    std::string labelHash;  ///< hashVolume of the dense labels (makePhantom's labelHash)
    std::vector<int64_t> voxelsByLabel;
    size_t objects = 0;
    double seconds = 0;
};
nlohmann::json toJson(const PhantomIntoResult& r);

/// Generates the colour volume into a new source of r.atlas (ConflictError when the name is
/// taken; UsageError, field "truth", when the truth file exists). On failure the atlas is as it
/// was and no truth file is left.
PhantomIntoResult makePhantomInto(const PhantomIntoRequest& r, const Execution& exec);

/// Throws UsageError naming `what` and `field` unless `dir` is absent or an empty directory.
void requireFreshDirectory(const std::string& dir, const std::string& what,
                           const std::string& field = "out");

}  // namespace cryoatlas::app
