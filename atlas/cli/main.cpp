// cryoatlas-full: every command (command_line.h). `cryoatlas` runs it for the commands that read
// grids; it can be run directly too.
#include "atlas/cli/command_line.h"

int main(int argc, char** argv) {
    using namespace cryoatlas;
    cli::Context ctx;
    CLI::App app;
    cli::configureApp(app);
    cli::addCatalogCommands(app, ctx);
    cli::addIngestCommand(app, ctx);
    cli::addRegisterCommand(app, ctx);
    cli::addSliceCommand(app, ctx);
    cli::addPhantomCommand(app, ctx);
    cli::addSampleCommand(app, ctx);
    cli::addFitCommand(app, ctx);
    cli::addSegmentCommand(app, ctx);
    cli::addCommitCommand(app, ctx);
    cli::addGroupCommand(app, ctx);
    cli::addRemoveCommand(app, ctx);
    cli::addDiffCommand(app, ctx);
    cli::addReplayCommand(app, ctx);
    cli::addVerifyCommand(app, ctx);
    cli::addGcCommand(app, ctx);
    cli::addRenderCommand(app, ctx);
    cli::addExportCommand(app, ctx);
    cli::addImportCommand(app, ctx);
    cli::addServeCommand(app, ctx);
    cli::addDemoCommand(app, ctx);
    return cli::runCommandLine(app, ctx, argc, argv);
}
