#include "atlas/cli/command_line.h"

#include <array>
#include <iostream>

#include "atlas/core/error.h"
#include "atlas/core/log.h"

namespace cryoatlas::cli {

namespace {

constexpr std::array<std::string_view, 6> kWithoutGrids = {"init", "info", "ls", "log", "show",
                                                          "--version"};

}  // namespace

bool runsWithoutGrids(std::string_view argument) {
    for (std::string_view a : kWithoutGrids)
        if (a == argument) return true;
    return false;
}

void configureApp(CLI::App& app) {
    app.description("cryoatlas: anatomical atlases from colour cryosection volumes, CT and MRI");
    app.name("cryoatlas");
    app.require_subcommand(1, 1);
    app.set_version_flag("--version", std::string("cryoatlas 0.1.0"));
}

void addCatalogCommands(CLI::App& app, Context& ctx) {
    addInitCommand(app, ctx);
    addInfoCommand(app, ctx);
    addLogCommand(app, ctx);
    addShowCommand(app, ctx);
    addLsCommand(app, ctx);
}

int runCommandLine(CLI::App& app, Context& ctx, int argc, char** argv) {
    log::setSink([&ctx](log::Level level, const std::string& m) {
        if (!ctx.speaks()) return;
        if (level == log::Level::Warning)
            std::cerr << "cryoatlas: warning: " << m << '\n';
        else if (level == log::Level::Info && !ctx.quiet)
            std::cerr << m << '\n';
    });

    auto fail = [&ctx](int status, const std::string& message) {
        if (ctx.speaks()) std::cerr << "cryoatlas: error: " << message << '\n';
        return status;
    };
    // Library errors name the request field they are about; the CLI names its flag.
    auto failOn = [&](int status, const Error& e) {
        const std::string flag = flagOfField(e.field());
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

}  // namespace cryoatlas::cli
