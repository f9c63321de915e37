#include "schema/catalog_schema.h"

namespace cryoatlas::schema {

std::string_view catalogBaseDdl() {
    // Version 1. Append-only by design: rows of sources, registrations and events are inserted,
    // never updated; the newest registration of a source is its current transform.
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
    static const std::vector<std::string_view> migrations = {
        // 1 -> 2: versioned entries. An entry is a name; each commit appends an immutable
        // version row carrying the recipe, the mask's hash and blob, its statistics and the
        // entry's metadata at that version (ontology id, part-of parent, tags), so any past state
        // of the atlas is the newest version of each entry up to an event. Deleting appends a
        // 'tombstone' version; 'group' versions are part-of nodes without a mask.
        R"sql(
CREATE TABLE entries (
    id         INTEGER PRIMARY KEY,
    name       TEXT NOT NULL UNIQUE,
    created_at TEXT NOT NULL,
    event_id   INTEGER NOT NULL REFERENCES events (id)
);
CREATE TABLE versions (
    id             INTEGER PRIMARY KEY,
    entry_id       INTEGER NOT NULL REFERENCES entries (id),
    version        INTEGER NOT NULL CHECK (version > 0),
    kind           TEXT NOT NULL CHECK (kind IN ('mask', 'group', 'tombstone')),
    parent_version INTEGER CHECK (parent_version IS NULL OR parent_version = version - 1),
    source_id      INTEGER REFERENCES sources (id),
    recipe         TEXT,
    dependencies   TEXT NOT NULL,
    mask_hash      TEXT,
    blob           TEXT,
    voxels         INTEGER NOT NULL CHECK (voxels >= 0),
    volume_mm3     REAL NOT NULL,
    bounds_voxel   TEXT,
    min_x REAL, min_y REAL, min_z REAL, max_x REAL, max_y REAL, max_z REAL,
    ontology       TEXT,
    part_of        TEXT,
    author         TEXT NOT NULL,
    created_at     TEXT NOT NULL,
    message        TEXT NOT NULL,
    event_id       INTEGER NOT NULL REFERENCES events (id),
    UNIQUE (entry_id, version),
    CHECK ((kind = 'mask') = (blob IS NOT NULL AND mask_hash IS NOT NULL AND recipe IS NOT NULL
                              AND source_id IS NOT NULL))
);
CREATE INDEX versions_by_event ON versions (event_id);
CREATE INDEX versions_by_blob ON versions (blob);
CREATE TABLE version_tags (
    version_id INTEGER NOT NULL REFERENCES versions (id),
    tag        TEXT NOT NULL,
    PRIMARY KEY (version_id, tag)
) WITHOUT ROWID;
CREATE INDEX version_tags_by_tag ON version_tags (tag, version_id);
)sql",
    };
    return migrations;
}

}  // namespace cryoatlas::schema
