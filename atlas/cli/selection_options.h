// The selection flags, spelt one way for every command that picks entries (ls, render, export):
// entries named NAME or NAME@V, and one query of --glob, --tag (repeat: all must match),
// --ontology, --under, --overlaps, --as-of, --deleted (ls only). Older spellings stay as aliases:
// ls's positional GLOB, render's --query-name and --query-tag.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "atlas/app/selection.h"

namespace cryoatlas::cli {

struct SelectionFlags {
    std::vector<std::string> entries;  ///< NAME or NAME@V (comma-separated lists allowed)
    std::string glob, ontology, under, overlaps, asOf;
    std::vector<std::string> tags;
    bool deleted = false;

    bool anyQuery() const {
        return !glob.empty() || !tags.empty() || !ontology.empty() || !under.empty() ||
               !overlaps.empty() || !asOf.empty() || deleted;
    }
};

/// Adds the query flags (--glob, --tag, --ontology, --under, --overlaps, --as-of; --deleted with
/// `deleted`) to `cmd`, in `group` when given.
void addQueryOptions(CLI::App& cmd, SelectionFlags& f, bool deleted = false,
                     const std::string& group = "");

/// The selection the flags describe: the named entries, then one query when any query flag is
/// set (or always, with `queryAlways`: ls lists everything by default). UsageError for a bad name
/// or box.
app::Selection selectionOf(const SelectionFlags& f, bool queryAlways = false);

}  // namespace cryoatlas::cli
