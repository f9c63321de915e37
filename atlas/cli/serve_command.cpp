// cryoatlas serve ATLAS [--bind 127.0.0.1] [--port 8080] [--read-only] [--token-file F] [--web-root DIR]
// The atlas over HTTP (atlas/server, schema/api.md) and the workbench at /. Prints the URL on
// stdout once it listens, then serves until SIGINT or SIGTERM.
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "atlas/server/server.h"

namespace cryoatlas::cli {

void addServeCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, bind = "127.0.0.1", tokenFile, webRoot;
        int port = 8080;
        bool readOnly = false;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("serve", "serve the atlas over HTTP: the API and the workbench");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--bind", o->bind, "address to listen on (other than loopback needs "
                                       "--token-file or --read-only)")
        ->capture_default_str();
    cmd->add_option("--port", o->port, "port (0: any free one; the URL is printed)")
        ->capture_default_str();
    cmd->add_flag("--read-only", o->readOnly, "refuse every write");
    cmd->add_option("--token-file", o->tokenFile,
                    "a file holding a bearer token that writes (and, unless --read-only, reads) "
                    "must carry");
    cmd->add_option("--web-root", o->webRoot,
                    "serve the workbench's files from this directory (atlas/web of a checkout) "
                    "instead of the copy built in, to edit them without a rebuild");
    addCommonOptions(*cmd, ctx, true, false);
    cmd->callback([o, &ctx] {
        server::ServerOptions so;
        so.atlas = o->atlas;
        so.bind = o->bind;
        so.port = o->port;
        so.readOnly = o->readOnly;
        so.threads = ctx.threads;
        if (!o->webRoot.empty()) {
            if (!std::filesystem::is_regular_file(std::filesystem::path(o->webRoot) / "index.html"))
                throw UsageError("--web-root " + o->webRoot + " holds no index.html");
            so.webRoot = o->webRoot;
        }
        if (!o->tokenFile.empty()) {
            std::ifstream in(o->tokenFile);
            if (!in) throw UsageError("--token-file " + o->tokenFile + " cannot be read");
            std::string token((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            so.token = std::string(text::trim(token));
            if (so.token.size() < 16)
                throw UsageError("--token-file " + o->tokenFile + " holds a token of " +
                                 std::to_string(so.token.size()) + " characters; use at least 16");
        }
        // SIGINT and SIGTERM stop the server from a thread of their own (sigwait), not from a
        // signal handler.
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
        server::AtlasServer srv(so);
        srv.bind();
        std::cout << "serving " << o->atlas << " on " << srv.url()
                  << (so.readOnly ? " (read-only)" : "") << std::endl;
        std::thread waiter([&srv, set] {
            int sig = 0;
            sigwait(&set, &sig);
            srv.stop();
        });
        srv.serve();
        if (waiter.joinable()) {
            pthread_kill(waiter.native_handle(), SIGTERM);
            waiter.join();
        }
        ctx.info("stopped");
    });
}

}  // namespace cryoatlas::cli
