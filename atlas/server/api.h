// The plumbing every route of the HTTP API shares (routes_*.cpp add the routes): JSON replies and
// errors, request bodies parsed and checked against their schema (schema/api.schema.json), names
// in paths and parameters checked before they reach the atlas (a name is letters, digits and
// _ - . @ only: a path traversal is a 400 before anything is opened), and the execution context
// of a request (its thread count, its progress and cancel).
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "atlas/server/jobs.h"
#include "atlas/server/session.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace cryoatlas::server {

struct ServerOptions {
    std::filesystem::path atlas;
    std::string bind = "127.0.0.1";
    int port = 8080;                    ///< 0: any free port
    bool readOnly = false;
    std::string token;                  ///< empty: none
    size_t maxBodyBytes = 16u << 20;
    int threads = 0;                    ///< per request's parallel work; 0 = all cores
    /// Threads answering connections: each open (keep-alive) connection holds one while it waits,
    /// so this bounds the clients served at once; the CPU work of a request runs in its TBB arena,
    /// which shares the cores with every other request.
    int httpThreads = 64;
    /// The workbench's files read from this directory on each request instead of the copy
    /// embedded at build time (for editing them without a rebuild); empty: the embedded copy.
    std::filesystem::path webRoot;
};

class Api {
public:
    using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

    Api(httplib::Server& http, AtlasSession& session, JobTable& jobs, const ServerOptions& options);

    AtlasSession& session() { return mSession; }
    JobTable& jobs() { return mJobs; }
    const ServerOptions& options() const { return mOptions; }

    /// Registers a route; the handler's exceptions become one JSON error object. Writes are
    /// refused in read-only mode before the handler runs.
    void get(const std::string& pattern, Handler h);
    void post(const std::string& pattern, Handler h, bool writes);

    /// The body as JSON, checked against definition `schema` of schema/api.schema.json.
    nlohmann::json body(const httplib::Request& req, const std::string& schema) const;
    /// Path match `i` (or a parameter) as a name: HttpError 400 unless it is 1..128 of
    /// [A-Za-z0-9_.@-] and not "." or "..".
    static std::string name(const std::string& value, const std::string& what);
    static std::string param(const httplib::Request& req, const std::string& key,
                             const std::string& fallback = "");
    static double number(const httplib::Request& req, const std::string& key, double fallback);

    static void reply(httplib::Response& res, const nlohmann::json& doc, int status = 200);
    static void replyError(httplib::Response& res, const nlohmann::json& error);

    /// An execution context for one request (threads from the options, `progress` its cancel).
    std::unique_ptr<app::Execution> execution(Progress* progress = nullptr) const;

private:
    httplib::Server& mHttp;
    AtlasSession& mSession;
    JobTable& mJobs;
    const ServerOptions& mOptions;
};

void addSourceRoutes(Api& api);
void addSegmentRoutes(Api& api);
void addEntryRoutes(Api& api);
void addJobRoutes(Api& api);
void addRenderRoutes(Api& api);
void addWebRoutes(Api& api);

}  // namespace cryoatlas::server
