// The workbench's files (atlas/web/), embedded at build time (atlas/server/CMakeLists.txt), so
// that `cryoatlas serve` needs nothing but the binary and no network.
#pragma once

#include <string>
#include <string_view>

namespace cryoatlas::server {

struct WebAsset {
    std::string_view path;   ///< relative to atlas/web, such as "index.html", "js/app.js"
    std::string_view bytes;
};

/// The asset at `path`, or null.
const WebAsset* findWebAsset(const std::string& path);

/// The content type of a workbench file, by its extension.
std::string webContentType(const std::string& path);

}  // namespace cryoatlas::server
