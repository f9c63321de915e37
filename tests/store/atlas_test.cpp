#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "schema/catalog_schema.h"
#include "store/atlas.h"
#include "support/test_support.h"

namespace cryoatlas::store {
namespace {

namespace fs = std::filesystem;

SourceRecord record(const std::string& name) {
    SourceRecord r;
    r.name = name;
    r.modality = "ct";
    r.voxelType = VoxelType::UInt16;
    r.dims = {4, 5, 6};
    r.geometry.spacing = {0.5, 0.5, 1.0};
    r.geometry.origin = {1, 2, 3};
    r.contentHash = sha256Hex(name);
    r.provenance = {{"kind", "test"}};
    return r;
}

auto writer(const std::string& bytes) {
    return [bytes](const fs::path& p, SourceRecord&) {
        test::writeFile(p, bytes);
        return std::string();
    };
}

size_t countBlobs(const fs::path& atlas) {
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(atlas / "objects"))
        if (e.is_regular_file()) ++n;
    return n;
}

TEST(Atlas, CreateOpenAndSchemaVersion) {
    test::TempDir dir;
    const fs::path a = dir / "atlas";
    { Atlas::create(a); }
    EXPECT_TRUE(fs::exists(a / "atlas.db"));
    EXPECT_TRUE(fs::is_directory(a / "objects"));
    const Atlas atlas = Atlas::open(a);
    EXPECT_EQ(atlas.schemaVersion(), schema::kCatalogVersion);
    EXPECT_TRUE(atlas.sources().empty());
    ASSERT_EQ(atlas.events().size(), 1u);
    EXPECT_EQ(atlas.events()[0].kind, "init");
    EXPECT_THROW(Atlas::create(a), UsageError);             // exists and not empty
    EXPECT_THROW(Atlas::open(dir / "nowhere"), NotFoundError);
}

TEST(Atlas, AddSourceStoresBlobRowAndEvent) {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    const SourceRecord s = atlas.addSource(record("ct"), writer("voxels"));
    EXPECT_EQ(s.blob, sha256Hex("voxels"));
    EXPECT_TRUE(atlas.blobs().contains(s.blob));
    EXPECT_EQ(test::readFile(atlas.blobs().pathOf(s.blob)), "voxels");
    const SourceRecord back = atlas.source("ct");
    EXPECT_EQ(back.dims, (Dims{4, 5, 6}));
    EXPECT_EQ(back.geometry, s.geometry);
    EXPECT_EQ(back.voxelType, VoxelType::UInt16);
    EXPECT_EQ(back.provenance["kind"], "test");
    EXPECT_EQ(atlas.events().back().kind, "ingest");
    EXPECT_EQ(atlas.events().back().subject, "ct");
}

TEST(Atlas, SameContentSharesOneBlob) {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    const auto a = atlas.addSource(record("one"), writer("same bytes"));
    const auto b = atlas.addSource(record("two"), writer("same bytes"));
    EXPECT_EQ(a.blob, b.blob);
    EXPECT_EQ(countBlobs(dir / "a"), 1u);
}

TEST(Atlas, DuplicateNameIsAConflictAndChangesNothing) {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    atlas.addSource(record("ct"), writer("first"));
    const size_t events = atlas.events().size();
    bool wrote = false;
    EXPECT_THROW(atlas.addSource(record("ct"), [&](const fs::path&, SourceRecord&) {
                     wrote = true;
                     return std::string();
                 }),
                 ConflictError);
    EXPECT_FALSE(wrote);  // the name is checked before any bytes are written
    EXPECT_EQ(atlas.events().size(), events);
    EXPECT_EQ(atlas.sources().size(), 1u);
}

TEST(Atlas, FailingBlobWriterLeavesNoTraceAndNoRow) {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    const size_t events = atlas.events().size();
    EXPECT_THROW(atlas.addSource(record("ct"),
                                 [](const fs::path& p, SourceRecord&) -> std::string {
                                     test::writeFile(p, "half");
                                     throw InputError("reader failed half way");
                                 }),
                 InputError);
    EXPECT_EQ(countBlobs(dir / "a"), 0u);
    EXPECT_TRUE(atlas.sources().empty());
    EXPECT_EQ(atlas.events().size(), events);
}

TEST(Atlas, RegistrationComposesWithTheFixedSourcesWorld) {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    atlas.addSource(record("rgb"), writer("rgb"));
    atlas.addSource(record("ct"), writer("ct"));
    atlas.addSource(record("mri"), writer("mri"));
    glm::dmat4 ctToRgb(1.0);
    ctToRgb[3] = {10, 0, 0, 1};
    atlas.addRegistration("ct", "rgb", "translation-scale", ctToRgb, 0.1, {{"pairs", 4}});
    glm::dmat4 mriToCt(1.0);
    mriToCt[3] = {0, 5, 0, 1};
    const SourceRecord mri = atlas.addRegistration("mri", "ct", "affine", mriToCt, 0.2, {});
    const glm::dvec4 p = mri.geometry.registration * glm::dvec4(0, 0, 0, 1);
    EXPECT_DOUBLE_EQ(p.x, 10.0);
    EXPECT_DOUBLE_EQ(p.y, 5.0);
    ASSERT_TRUE(mri.registration);
    EXPECT_EQ(mri.registration->toSource, "ct");
    // A newer registration supersedes (appends; nothing is rewritten).
    ctToRgb[3] = {20, 0, 0, 1};
    const SourceRecord ct = atlas.addRegistration("ct", "rgb", "translation-scale", ctToRgb, 0.1, {});
    EXPECT_DOUBLE_EQ((ct.geometry.registration * glm::dvec4(0, 0, 0, 1)).x, 20.0);
    EXPECT_THROW(atlas.addRegistration("ct", "nope", "affine", ctToRgb, 0, {}), NotFoundError);
    EXPECT_THROW(atlas.addRegistration("ct", "ct", "affine", ctToRgb, 0, {}), UsageError);
}

TEST(Atlas, UnknownSchemaVersionIsRefused) {
    test::TempDir dir;
    { Atlas::create(dir / "a"); }
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "a" / "atlas.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "UPDATE meta SET value = '99' WHERE key = 'schema_version'", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
    EXPECT_THROW(Atlas::open(dir / "a"), VerificationError);
}

TEST(Atlas, GarbageCatalogIsRefusedClearly) {
    test::TempDir dir;
    { Atlas::create(dir / "a"); }
    test::writeFile(dir / "a" / "atlas.db", std::string(4096, 'x'));
    fs::remove(dir / "a" / "atlas.db-wal");
    fs::remove(dir / "a" / "atlas.db-shm");
    EXPECT_THROW(Atlas::open(dir / "a"), Error);
}

}  // namespace
}  // namespace cryoatlas::store
