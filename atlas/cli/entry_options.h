// The options every command that records an entry version shares (commit, group, rm): the
// message, the metadata (inherited from the previous version when not given) and
// --expect-version, turned into a store::CommitRequest.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "store/atlas.h"

namespace cryoatlas::cli {

struct EntryOptions {
    std::string atlas, name, message;
    std::string ontology, parent;
    std::vector<std::string> tags;
    int64_t expectVersion = -1;
    CLI::Option *ontologyOpt = nullptr, *parentOpt = nullptr, *tagOpt = nullptr,
                *noTagsOpt = nullptr;
    bool noTags = false;

    /// The request with only what was given on the command line set.
    store::CommitRequest request() const;
};

/// Adds ATLAS, --name (or a positional NAME when `positionalName`), -m and --expect-version,
/// and, with `metadata`, --ontology, --parent, --tag and --no-tags.
void addEntryOptions(CLI::App& cmd, EntryOptions& o, bool metadata, bool positionalName);

}  // namespace cryoatlas::cli
