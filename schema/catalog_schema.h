// The SQL DDL of the atlas catalog (atlas.db) and its format version. A catalog records its
// version in meta('schema_version'); opening a catalog with an unknown version is refused, and
// catalogMigrations() lists the statements that lift version N to N + 1. A new catalog is made
// the same way an old one is upgraded: the version 1 DDL, then every migration in turn, so the
// migration path is exercised by every atlas ever created.
#pragma once

#include <string_view>
#include <vector>

namespace cryoatlas::schema {

/// The version a new catalog is created at, and the newest this build understands.
constexpr int kCatalogVersion = 2;

/// The statements that create a catalog at version 1 (run inside one transaction).
std::string_view catalogBaseDdl();

/// catalogMigrations()[i] lifts a catalog from version i + 1 to i + 2; there are
/// kCatalogVersion - 1 of them.
const std::vector<std::string_view>& catalogMigrations();

}  // namespace cryoatlas::schema
