// The cryoatlas executable: parses the command line with CLI11, runs one sub-command, and turns
// every failure into one line "cryoatlas: error: ..." with the exit status of the contract:
// 1 for bad input or a failed operation, 2 for usage errors, 3 for a failed verification, 4 for
// a conflict with what the atlas holds (a name taken, another writer's newer version).
#include <iostream>

#include <CLI/CLI.hpp>

#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "atlas/core/log.h"

int main(int argc, char** argv) {
    using namespace cryoatlas;
    cli::Context ctx;
    CLI::App app{"cryoatlas: anatomical atlases from colour cryosection volumes, CT and MRI"};
    app.name("cryoatlas");
    app.require_subcommand(1, 1);
    app.set_version_flag("--version", std::string("cryoatlas 0.1.0"));
    cli::addInitCommand(app, ctx);
    cli::addIngestCommand(app, ctx);
    cli::addRegisterCommand(app, ctx);
    cli::addInfoCommand(app, ctx);
    cli::addSliceCommand(app, ctx);
    cli::addPhantomCommand(app, ctx);
    cli::addSampleCommand(app, ctx);
    cli::addFitCommand(app, ctx);
    cli::addSegmentCommand(app, ctx);
    cli::addCommitCommand(app, ctx);
    cli::addGroupCommand(app, ctx);
    cli::addRemoveCommand(app, ctx);
    cli::addLogCommand(app, ctx);
    cli::addShowCommand(app, ctx);
    cli::addDiffCommand(app, ctx);
    cli::addLsCommand(app, ctx);
    cli::addReplayCommand(app, ctx);
    cli::addVerifyCommand(app, ctx);
    cli::addGcCommand(app, ctx);
    cli::addRenderCommand(app, ctx);
    cli::addExportCommand(app, ctx);
    cli::addImportCommand(app, ctx);
    cli::addServeCommand(app, ctx);
    cli::addDemoCommand(app, ctx);

    log::setSink([&ctx](log::Level level, const std::string& m) {
        if (level == log::Level::Warning)
            std::cerr << "cryoatlas: warning: " << m << '\n';
        else if (level == log::Level::Info && !ctx.quiet)
            std::cerr << m << '\n';
    });

    auto fail = [](int status, const std::string& message) {
        std::cerr << "cryoatlas: error: " << message << '\n';
        return status;
    };
    // Library errors name the request field they are about; the CLI names its flag.
    auto failOn = [&](int status, const Error& e) {
        const std::string flag = cli::flagOfField(e.field());
        std::string m = e.what();
        if (!flag.empty() && !e.suggestion().empty())
            m += " (" + flag + " " + e.suggestion() + ")";
        else if (!flag.empty())
            m += " (" + flag + ")";
        return fail(status, m);
    };
    try {
        app.parse(argc, argv);
        return 0;
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        return fail(2, std::string(e.what()) + " (see --help)");
    } catch (const UsageError& e) {
        return failOn(2, e);
    } catch (const VerificationError& e) {
        return failOn(3, e);
    } catch (const ConflictError& e) {
        return failOn(4, e);
    } catch (const Error& e) {
        return failOn(1, e);
    } catch (const std::bad_alloc&) {
        return fail(1, "out of memory");
    } catch (const std::exception& e) {
        return fail(1, e.what());
    }
}
