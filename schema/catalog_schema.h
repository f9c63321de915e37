// The SQL DDL of the atlas catalog (atlas.db) and its format version. A catalog records its
// version in meta('schema_version'); opening a catalog with an unknown version is refused, and
// migrations() lists the statements that lift version N to N + 1.
#pragma once

#include <string_view>
#include <vector>

namespace cryoatlas::schema {

/// The version a new catalog is created at, and the newest this build understands.
constexpr int kCatalogVersion = 1;

/// The statements that create a catalog at kCatalogVersion (run inside one transaction).
std::string_view catalogDdl();

/// migrations()[i] lifts a catalog from version i + 1 to i + 2 (empty while there is one version).
const std::vector<std::string_view>& catalogMigrations();

}  // namespace cryoatlas::schema
