#include "schema/catalog_schema.h"

namespace cryoatlas::schema {

std::string_view catalogDdl() {
    // Append-only by design: rows of sources, registrations and events are inserted, never
    // updated; the newest registration of a source is its current transform.
    return R"sql(
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE events (
    id      INTEGER PRIMARY KEY AUTOINCREMENT,
    time    TEXT NOT NULL,
    author  TEXT NOT NULL,
    kind    TEXT NOT NULL,
    subject TEXT NOT NULL,
    payload TEXT NOT NULL
);
CREATE TABLE sources (
    id           INTEGER PRIMARY KEY,
    name         TEXT NOT NULL UNIQUE,
    modality     TEXT NOT NULL CHECK (modality IN ('rgb', 'ct', 'mri')),
    voxel_type   TEXT NOT NULL CHECK (voxel_type IN ('uint8', 'uint16', 'float32', 'rgb8')),
    dim_x        INTEGER NOT NULL CHECK (dim_x > 0),
    dim_y        INTEGER NOT NULL CHECK (dim_y > 0),
    dim_z        INTEGER NOT NULL CHECK (dim_z > 0),
    geometry     TEXT NOT NULL,
    content_hash TEXT NOT NULL,
    blob         TEXT NOT NULL,
    provenance   TEXT NOT NULL,
    created_at   TEXT NOT NULL,
    event_id     INTEGER NOT NULL REFERENCES events (id)
);
CREATE TABLE registrations (
    id                 INTEGER PRIMARY KEY,
    source_id          INTEGER NOT NULL REFERENCES sources (id),
    to_source_id       INTEGER NOT NULL REFERENCES sources (id),
    model              TEXT NOT NULL,
    fixed_from_moving  TEXT NOT NULL,
    world_from_scanner TEXT NOT NULL,
    rms_mm             REAL NOT NULL,
    landmarks          TEXT NOT NULL,
    created_at         TEXT NOT NULL,
    event_id           INTEGER NOT NULL REFERENCES events (id)
);
CREATE INDEX registrations_by_source ON registrations (source_id, id);
)sql";
}

const std::vector<std::string_view>& catalogMigrations() {
    static const std::vector<std::string_view> none;
    return none;
}

}  // namespace cryoatlas::schema
