// Generating and writing the phantom, shared by `phantom` and `demo`.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "atlas/cli/context.h"
#include "ingest/phantom.h"

namespace cryoatlas::cli {

struct PhantomRunOptions {
    std::string out;
    uint64_t seed = 1;
    std::string size = "192,192,128";
    int supersample = 3;
    double noise = 2.0;
    bool slabArtefacts = false;
};

struct PhantomRunResult {
    nlohmann::json summary;
    std::string text;
    nlohmann::json description;  ///< phantom.json
};

/// Adds --seed, --size, --supersample, --noise and --slab-artefacts.
void addPhantomOptions(CLI::App& cmd, PhantomRunOptions& o);
/// Generates the phantom and writes it to o.out (which must not exist or be empty); removes
/// o.out again when anything fails.
PhantomRunResult runPhantom(const PhantomRunOptions& o, Context& ctx);

/// Fails with UsageError unless `dir` is absent or an empty directory.
void requireFreshDirectory(const std::string& dir, const std::string& what);

}  // namespace cryoatlas::cli
