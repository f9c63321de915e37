// The workbench's files (atlas/web), embedded into the binary at build time and served from
// memory: "/" is its page; nothing is read from disk. With `--web-root DIR` they are read from
// DIR on every request instead (an edited file shows on reload).
#include <httplib.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "atlas/server/web_assets.h"

namespace cryoatlas::server {

std::string webContentType(const std::string& path) {
    static const std::pair<const char*, const char*> kTypes[] = {
        {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},   {".svg", "image/svg+xml"},
        {".png", "image/png"},                 {".json", "application/json"}};
    for (const auto& [ext, type] : kTypes)
        if (path.size() >= std::strlen(ext) && path.compare(path.size() - std::strlen(ext), std::string::npos, ext) == 0)
            return type;
    return "application/octet-stream";
}

void addWebRoutes(Api& api) {
    const std::filesystem::path root = api.options().webRoot;
    auto serve = [root](const std::string& path, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        if (!root.empty()) {
            std::ifstream in(root / path, std::ios::binary);
            if (!std::filesystem::is_regular_file(root / path) || !in) throw HttpError{404, "no such file: " + path};
            std::ostringstream bytes;
            bytes << in.rdbuf();
            res.set_content(bytes.str(), webContentType(path));
            return;
        }
        const WebAsset* a = findWebAsset(path);
        if (!a) throw HttpError{404, "no such file: " + path};
        res.set_content(a->bytes.data(), a->bytes.size(), webContentType(path));
    };
    api.get("/", [serve](const httplib::Request&, httplib::Response& res) { serve("index.html", res); });
    api.get(R"(/app/([A-Za-z0-9_./-]+))", [serve](const httplib::Request& req, httplib::Response& res) {
        const std::string path = req.matches[1];
        if (path.find("..") != std::string::npos) throw HttpError{400, "no '..' in a path"};
        serve(path, res);
    });
}

}  // namespace cryoatlas::server
