// cryoatlas: parses the command line with CLI11 and runs one sub-command. The catalog commands
// run here; for the others this process becomes cryoatlas-full (command_line.h says why).
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "atlas/cli/command_line.h"

int main(int argc, char** argv) {
    using namespace cryoatlas;
    if (argc < 2 || !cli::runsWithoutGrids(argv[1])) {
        std::error_code ec;
        const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
        const std::filesystem::path full =
            (ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path()) / cli::kFullProgram;
        ::execv(full.c_str(), argv);
        std::cerr << "cryoatlas: error: cannot run " << full.string() << ": " << std::strerror(errno)
                  << '\n';
        return 1;
    }
    cli::Context ctx;
    CLI::App app;
    cli::configureApp(app);
    cli::addCatalogCommands(app, ctx);
    return cli::runCommandLine(app, ctx, argc, argv);
}
