// The command line of both executables. `cryoatlas` runs the commands that only read or create
// the catalog (init, info, ls, log, show) itself, and links no grid code, so that it starts in a
// few milliseconds: loading OpenVDB alone costs 60 ms of symbol relocations. For every other
// command it executes `cryoatlas-full` beside it (the same process id, arguments and streams),
// which has all the commands; both parse and fail the same way (runCommandLine).
#pragma once

#include <string_view>

#include <CLI/CLI.hpp>

#include "atlas/cli/context.h"

namespace cryoatlas::cli {

/// The executable with every command, which `cryoatlas` executes for the others.
constexpr const char* kFullProgram = "cryoatlas-full";

/// Whether `cryoatlas` runs `argument` (the first one) itself: a catalog command or --version.
bool runsWithoutGrids(std::string_view argument);

/// The application's name, description and version flag, and one sub-command required.
void configureApp(CLI::App& app);
/// Registers the catalog commands (init, info, ls, log, show); cryoatlas-full's main registers
/// the others (here they would link into `cryoatlas`).
void addCatalogCommands(CLI::App& app, Context& ctx);

/// Parses the command line and runs the sub-command: info and warnings to stderr, and every
/// failure as one line "cryoatlas: error: ..." with the exit status of the contract (1 bad input
/// or a failed operation, 2 usage, 3 a failed verification, 4 a conflict).
int runCommandLine(CLI::App& app, Context& ctx, int argc, char** argv);

}  // namespace cryoatlas::cli
