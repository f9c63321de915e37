#include "atlas/server/api.h"

#include <httplib.h>

#include <map>
#include <mutex>

#include "atlas/core/error.h"
#include "atlas/core/json_schema.h"
#include "atlas/server/api_error.h"
#include "schema/json_schemas.h"

namespace cryoatlas::server {

namespace {

/// The text of a schema that is definition `name` of schema/api.schema.json, made once.
const std::string& definitionSchema(const std::string& name) {
    static std::mutex mutex;
    static std::map<std::string, std::string> made;
    std::lock_guard lock(mutex);
    auto it = made.find(name);
    if (it != made.end()) return it->second;
    const nlohmann::json api = nlohmann::json::parse(schema::apiSchema());
    if (!api["definitions"].contains(name)) throw UsageError("no API schema named " + name);
    nlohmann::json wrapper = {{"$schema", api["$schema"]},
                              {"definitions", api["definitions"]},
                              {"allOf", {{{"$ref", "#/definitions/" + name}}}}};
    return made.emplace(name, wrapper.dump()).first->second;
}

}  // namespace

Api::Api(httplib::Server& http, AtlasSession& session, JobTable& jobs, const ServerOptions& options)
    : mHttp(http), mSession(session), mJobs(jobs), mOptions(options) {}

void Api::reply(httplib::Response& res, const nlohmann::json& doc, int status) {
    res.status = status;
    res.set_content(doc.dump(), "application/json");
}

void Api::replyError(httplib::Response& res, const nlohmann::json& error) {
    reply(res, error, error.value("status", 500));
}

void Api::get(const std::string& pattern, Handler h) {
    mHttp.Get(pattern, [h](const httplib::Request& req, httplib::Response& res) {
        try {
            h(req, res);
        } catch (...) {
            replyError(res, errorObject(std::current_exception()));
        }
    });
}

void Api::post(const std::string& pattern, Handler h, bool writes) {
    mHttp.Post(pattern, [this, h, writes](const httplib::Request& req, httplib::Response& res) {
        try {
            if (writes && mOptions.readOnly)
                throw HttpError{403, "the server was started with --read-only; nothing is written"};
            h(req, res);
        } catch (...) {
            replyError(res, errorObject(std::current_exception()));
        }
    });
}

nlohmann::json Api::body(const httplib::Request& req, const std::string& schemaName) const {
    nlohmann::json doc = nlohmann::json::parse(req.body, nullptr, false);
    if (doc.is_discarded())
        throw HttpError{400, "the request body is not valid JSON (" + schemaName + " request)"};
    validateJson(doc, definitionSchema(schemaName), schemaName + " request");
    return doc;
}

std::string Api::name(const std::string& value, const std::string& what) {
    const bool ok = !value.empty() && value.size() <= 128 && value != "." && value != ".." &&
                    value.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                            "0123456789_.@-") == std::string::npos &&
                    value.find("..") == std::string::npos;
    if (!ok)
        throw HttpError{400, what + " '" + value.substr(0, 64) +
                                 "' is not a name (1 to 128 of letters, digits, _ - . @; no '..')",
                        what};
    return value;
}

std::string Api::param(const httplib::Request& req, const std::string& key, const std::string& fallback) {
    return req.has_param(key) ? req.get_param_value(key) : fallback;
}

double Api::number(const httplib::Request& req, const std::string& key, double fallback) {
    if (!req.has_param(key)) return fallback;
    const std::string v = req.get_param_value(key);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(d))
        throw HttpError{400, "parameter " + key + " '" + v.substr(0, 32) + "' is not a number", key};
    return d;
}

std::unique_ptr<app::Execution> Api::execution(Progress* progress) const {
    return std::make_unique<app::Execution>(mOptions.threads, progress);
}

}  // namespace cryoatlas::server
