// What every sub-command shares: the common options (--threads, --quiet, --json), the progress
// bar on stderr, and how results reach stdout. The CLI is the only place that prints.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "atlas/core/progress.h"
#include "atlas/core/ranks.h"

namespace cryoatlas::cli {

struct Context {
    int threads = 0;     ///< 0 = all cores
    bool quiet = false;  ///< no progress bar, no info messages
    bool json = false;   ///< one JSON document on stdout and nothing else there
    /// The processes that share the command (cryoatlas-mpi), or null. Only rank 0 prints.
    Ranks* ranks = nullptr;

    /// Whether this process prints (results, messages, errors): rank 0 only.
    bool speaks() const { return !ranks || ranks->rank() == 0; }

    /// The progress reporter for this run: a terminal bar when stderr is a terminal and not
    /// --quiet, else silent.
    Progress& progress();
    /// The command's execution context: --threads, the progress bar, info() as its log (made on
    /// first use, once the options are parsed).
    app::Execution& execution();
    /// Human message to stderr (dropped under --quiet).
    void info(const std::string& message) const;
    /// Prints a result: the JSON document under --json, else the text.
    void result(const nlohmann::json& doc, const std::string& text) const;

private:
    std::unique_ptr<Progress> mProgress;
    std::unique_ptr<app::Execution> mExecution;
};

/// The flag that sets a library request field ("expectVersion" -> "--expect-version"), or empty
/// when the field has none.
std::string flagOfField(const std::string& field);

/// Adds --threads (when `computes`), --quiet and --json to a sub-command.
void addCommonOptions(CLI::App& command, Context& ctx, bool computes, bool json = true);

/// Makes a list option take one value per use (repeat the option) or a comma-separated list, so
/// that it never swallows the positional arguments after it (`ingest --skip 15.png DIR`).
CLI::Option* listOption(CLI::Option* option);

/// Registers each sub-command on the application.
void addInitCommand(CLI::App& app, Context& ctx);
void addIngestCommand(CLI::App& app, Context& ctx);
void addRegisterCommand(CLI::App& app, Context& ctx);
void addInfoCommand(CLI::App& app, Context& ctx);
void addSliceCommand(CLI::App& app, Context& ctx);
void addPhantomCommand(CLI::App& app, Context& ctx);
void addDemoCommand(CLI::App& app, Context& ctx);
void addSampleCommand(CLI::App& app, Context& ctx);
void addFitCommand(CLI::App& app, Context& ctx);
void addSegmentCommand(CLI::App& app, Context& ctx);
void addCommitCommand(CLI::App& app, Context& ctx);
void addGroupCommand(CLI::App& app, Context& ctx);
void addRemoveCommand(CLI::App& app, Context& ctx);
void addLogCommand(CLI::App& app, Context& ctx);
void addShowCommand(CLI::App& app, Context& ctx);
void addDiffCommand(CLI::App& app, Context& ctx);
void addLsCommand(CLI::App& app, Context& ctx);
void addReplayCommand(CLI::App& app, Context& ctx);
void addVerifyCommand(CLI::App& app, Context& ctx);
void addGcCommand(CLI::App& app, Context& ctx);
void addRenderCommand(CLI::App& app, Context& ctx);
void addExportCommand(CLI::App& app, Context& ctx);
void addImportCommand(CLI::App& app, Context& ctx);
void addServeCommand(CLI::App& app, Context& ctx);

}  // namespace cryoatlas::cli
