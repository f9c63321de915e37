// `cryoatlas serve`: the atlas over HTTP (schema/api.md), on cpp-httplib. Safety:
//   - 127.0.0.1 by default; any other address needs a token (writes and, unless read-only,
//     reads carry "Authorization: Bearer TOKEN") or read-only mode, else the server refuses to
//     start;
//   - writes refuse a cross-site Origin; request bodies have a size limit (413); every JSON body
//     is checked against its schema; names in paths and parameters are checked before they reach
//     the atlas; the server reads no file a request names and runs no shell;
//   - many readers, one writer at a time (session.h); readers open the catalog read-only.
// Errors are one JSON object with a 4xx/5xx status (api_error.h).
#pragma once

#include <memory>
#include <string>

#include "atlas/server/api.h"

namespace httplib {
class Server;
}

namespace cryoatlas::server {

class AtlasServer {
public:
    /// Checks the options (UsageError: a non-loopback address without a token or read-only, a
    /// port outside 0..65535) and opens the atlas (NotFoundError when it is none).
    explicit AtlasServer(ServerOptions options);
    ~AtlasServer();

    /// Binds; the port actually bound (options.port, or a free one for 0). IoError when the
    /// address cannot be bound.
    int bind();
    /// Serves until stop() (blocking).
    void serve();
    void stop();
    /// A URL of the server, http://ADDRESS:PORT.
    std::string url() const;

private:
    bool authorised(const std::string& header, bool write) const;

    ServerOptions mOptions;
    std::unique_ptr<httplib::Server> mHttp;
    std::unique_ptr<AtlasSession> mSession;
    std::unique_ptr<JobTable> mJobs;
    std::unique_ptr<Api> mApi;
    int mPort = -1;
};

/// True for 127.0.0.0/8, ::1 and "localhost".
bool isLoopback(const std::string& address);

}  // namespace cryoatlas::server
