// The phantom's flags, shared by `phantom` and `demo`: --seed, --size, --supersample, --noise,
// --slab-artefacts, parsed into the generator's options.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "ingest/phantom.h"

namespace cryoatlas::cli {

struct PhantomFlags {
    uint64_t seed = 1;
    std::string size = "192,192,128";
    int supersample = 3;
    double noise = 2.0;
    bool slabArtefacts = false;
};

/// Adds --seed, --size, --supersample, --noise and --slab-artefacts.
void addPhantomOptions(CLI::App& cmd, PhantomFlags& o);
/// The generator's options; UsageError for a bad --size.
ingest::PhantomOptions phantomOptions(const PhantomFlags& o);

}  // namespace cryoatlas::cli
