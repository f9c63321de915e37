// The workbench's files (atlas/web), embedded into the binary at build time and served from
// memory: "/" is its page; nothing is read from disk.
#include <httplib.h>

#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "atlas/server/web_assets.h"

namespace cryoatlas::server {

void addWebRoutes(Api& api) {
    auto serve = [](const std::string& path, httplib::Response& res) {
        const WebAsset* a = findWebAsset(path);
        if (!a) throw HttpError{404, "no such file: " + path};
        res.set_content(a->bytes.data(), a->bytes.size(), std::string(a->type));
        res.set_header("Cache-Control", "no-cache");
    };
    api.get("/", [serve](const httplib::Request&, httplib::Response& res) { serve("index.html", res); });
    api.get(R"(/app/([A-Za-z0-9_./-]+))", [serve](const httplib::Request& req, httplib::Response& res) {
        const std::string path = req.matches[1];
        if (path.find("..") != std::string::npos) throw HttpError{400, "no '..' in a path"};
        serve(path, res);
    });
}

}  // namespace cryoatlas::server
