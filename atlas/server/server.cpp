#include "atlas/server/server.h"

#include <chrono>
#include <cstdio>

#include <httplib.h>

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "atlas/server/api_error.h"

namespace cryoatlas::server {

namespace {

/// The request's Accept-Encoding without "br".
void withoutBrotli(httplib::Request& req) {
    const auto it = req.headers.find("Accept-Encoding");
    if (it == req.headers.end()) return;
    std::string kept;
    for (const std::string& coding : text::split(it->second, ",")) {
        const std::string_view c = text::trim(coding);
        if (c.empty() || c.substr(0, 2) == "br") continue;
        if (!kept.empty()) kept += ", ";
        kept += c;
    }
    it->second = kept;
}

thread_local std::chrono::steady_clock::time_point requestStart;

}  // namespace

bool isLoopback(const std::string& a) {
    return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

AtlasServer::AtlasServer(ServerOptions options) : mOptions(std::move(options)) {
    if (mOptions.port < 0 || mOptions.port > 65535)
        throw UsageError("port " + std::to_string(mOptions.port) + " is outside 0..65535", "port");
    if (!isLoopback(mOptions.bind) && mOptions.token.empty() && !mOptions.readOnly)
        throw UsageError("serving on " + mOptions.bind +
                             " (not loopback) needs a token file or read-only mode: anyone who "
                             "reaches the address could write to the atlas",
                         "bind");
    mSession = std::make_unique<AtlasSession>(mOptions.atlas, mOptions.readOnly);
    mJobs = std::make_unique<JobTable>([](std::exception_ptr e) { return errorObject(e); });
    mHttp = std::make_unique<httplib::Server>();
    const int threads = std::max(2, mOptions.httpThreads);
    mHttp->new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
    mHttp->set_payload_max_length(mOptions.maxBodyBytes);
    mHttp->set_keep_alive_max_count(1000);
    mHttp->set_keep_alive_timeout(2);  // an idle connection gives its thread back after 2 s
    // Replies go out at once: without it a reply written in two parts waits for the client's
    // delayed acknowledgement (40 ms on Linux).
    mHttp->set_tcp_nodelay(true);
    mApi = std::make_unique<Api>(*mHttp, *mSession, *mJobs, mOptions);

    // Authorisation and the same-origin rule, before any route.
    mHttp->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
        requestStart = std::chrono::steady_clock::now();
        // No brotli: Debian's cpp-httplib compresses text and JSON replies with brotli at its
        // slowest quality whenever the client accepts "br" (every browser does), 150 ms for the
        // 60 KB of a preview; gzip, which it picks otherwise, takes 1 to 2 ms. The request is
        // the server's own, not const: only the handler's view of it is.
        withoutBrotli(const_cast<httplib::Request&>(req));
        if (req.path.find("..") != std::string::npos) {
            Api::replyError(res, errorObject(400, "a path with '..' is refused: " + req.path.substr(0, 120)));
            return httplib::Server::HandlerResponse::Handled;
        }
        const bool write = req.method != "GET" && req.method != "HEAD";
        if (!authorised(req.get_header_value("Authorization"), write)) {
            res.set_header("WWW-Authenticate", "Bearer");
            Api::replyError(res, errorObject(401, "this request needs 'Authorization: Bearer TOKEN'"));
            return httplib::Server::HandlerResponse::Handled;
        }
        if (write && req.has_header("Origin")) {
            const std::string origin = req.get_header_value("Origin");
            const std::string host = req.get_header_value("Host");
            if (origin != "http://" + host) {
                Api::replyError(res, errorObject(403, "cross-site write refused: Origin " + origin +
                                                          " is not this server (http://" + host + ")"));
                return httplib::Server::HandlerResponse::Handled;
            }
        }
        return httplib::Server::HandlerResponse::Unhandled;
    });
    // The time the server spent on each request (W3C Server-Timing), for clients and benchmarks
    // to tell server time from transfer. A request is handled on one pool thread from start to end.
    mHttp->set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - requestStart).count();
        char v[48];
        std::snprintf(v, sizeof v, "app;dur=%.3f", ms);
        res.set_header("Server-Timing", v);
    });
    // Every error status gets one JSON object, also those httplib makes itself (404, 413).
    mHttp->set_error_handler([](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return;
        const std::string what = res.status == 413   ? "the request body is larger than the limit"
                                 : res.status == 404 ? "no such endpoint: " + req.method + " " + req.path
                                                     : "request failed";
        Api::replyError(res, errorObject(res.status, what));
    });
    mHttp->set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr e) {
        Api::replyError(res, errorObject(e));
    });

    addSourceRoutes(*mApi);
    addSegmentRoutes(*mApi);
    addEntryRoutes(*mApi);
    addJobRoutes(*mApi);
    addRenderRoutes(*mApi);
    addWebRoutes(*mApi);
    mApi->get("/api/health", [this](const httplib::Request&, httplib::Response& res) {
        Api::reply(res, {{"ok", true}, {"atlas", mOptions.atlas.string()}, {"readOnly", mOptions.readOnly}});
    });
}

AtlasServer::~AtlasServer() { stop(); }

bool AtlasServer::authorised(const std::string& header, bool write) const {
    if (mOptions.token.empty()) return true;
    if (!write && mOptions.readOnly) return true;  // a read-only server is public for reading
    return header == "Bearer " + mOptions.token;
}

int AtlasServer::bind() {
    if (mOptions.port == 0)
        mPort = mHttp->bind_to_any_port(mOptions.bind);
    else
        mPort = mHttp->bind_to_port(mOptions.bind, mOptions.port) ? mOptions.port : -1;
    if (mPort < 0)
        throw IoError("cannot listen on " + mOptions.bind + ":" + std::to_string(mOptions.port) +
                      " (in use, or not an address of this machine)");
    return mPort;
}

void AtlasServer::serve() { mHttp->listen_after_bind(); }

void AtlasServer::stop() {
    if (mHttp && mHttp->is_running()) mHttp->stop();
}

std::string AtlasServer::url() const {
    return "http://" + mOptions.bind + ":" + std::to_string(mPort);
}

}  // namespace cryoatlas::server
