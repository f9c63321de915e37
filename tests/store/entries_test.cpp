// Versioned entries at the library level: commits, metadata inheritance, optimistic concurrency,
// the part-of hierarchy, queries over the present and the past, the v1 -> v2 migration, verify,
// gc and the replay orchestration.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "schema/catalog_schema.h"
#include "store/atlas.h"
#include "store/replay.h"
#include "support/test_support.h"

namespace cryoatlas::store {
namespace {

namespace fs = std::filesystem;

const Dims kDims{20, 12, 9};

struct Fixture {
    test::TempDir dir;
    Atlas atlas = Atlas::create(dir / "a");
    Fixture() {
        SourceRecord r;
        r.name = "rgb";
        r.modality = "rgb";
        r.voxelType = VoxelType::Rgb8;
        r.dims = kDims;
        r.geometry.spacing = {0.5, 0.5, 2.0};
        r.geometry.origin = {-10, 0, 100};
        r.contentHash = sha256Hex("rgb voxels");
        r.provenance = {{"kind", "test"}};
        atlas.addSource(r, [](const fs::path& p, SourceRecord&) {
            test::writeFile(p, "rgb voxels");
            return std::string();
        });
    }
    fs::path path() const { return dir / "a"; }
};

/// A box of set voxels [lo, hi) on the source grid.
Mask box(Dims lo, Dims hi) {
    Mask m(kDims);
    for (int64_t z = lo[2]; z < hi[2]; ++z)
        for (int64_t y = lo[1]; y < hi[1]; ++y)
            for (int64_t x = lo[0]; x < hi[0]; ++x) m.set(x, y, z, true);
    return m;
}

CommitRequest request(const std::string& entry, const std::string& message = "") {
    CommitRequest r;
    r.entry = entry;
    r.message = message;
    r.source = "rgb";
    r.recipe = {{"format", "test"}, {"entry", entry}, {"message", message}};
    return r;
}

TEST(Entries, CommitRecordsAVersionItsMaskAndStatistics) {
    Fixture f;
    const Mask m = box({2, 3, 1}, {6, 5, 4});
    CommitRequest rq = request("liver", "first cut");
    rq.ontology = "FMA:7197";
    rq.tags = std::vector<std::string>{"organ", "abdomen"};
    const VersionRecord v = f.atlas.commitMask(rq, m);
    EXPECT_EQ(v.ref(), "liver@1");
    EXPECT_EQ(v.kind, VersionKind::Mask);
    EXPECT_FALSE(v.parentVersion);
    EXPECT_EQ(v.stats.voxels, 4 * 2 * 3);
    EXPECT_DOUBLE_EQ(v.stats.volumeMm3, 24 * 0.5 * 0.5 * 2.0);
    EXPECT_EQ(v.stats.minVoxel, (Dims{2, 3, 1}));
    EXPECT_EQ(v.stats.maxVoxel, (Dims{5, 4, 3}));
    EXPECT_DOUBLE_EQ(v.stats.minMm.x, -10 + 1.5 * 0.5);  // voxel 2's lower face
    EXPECT_DOUBLE_EQ(v.stats.maxMm.z, 100 + 3.5 * 2.0);
    EXPECT_EQ(v.metadata.ontology, "FMA:7197");
    EXPECT_EQ(v.metadata.tags, (std::vector<std::string>{"abdomen", "organ"}));  // sorted
    EXPECT_EQ(v.message, "first cut");
    EXPECT_EQ(v.recipe["entry"], "liver");
    EXPECT_EQ(v.maskHash, hashMask(m));
    EXPECT_TRUE(f.atlas.blobs().contains(v.blob));
    const Mask back = f.atlas.loadMask(v);
    EXPECT_TRUE(back.sameBits(m));
    EXPECT_EQ(back.geometry(), f.atlas.source("rgb").geometry);
    EXPECT_EQ(f.atlas.events().back().kind, "commit");
    EXPECT_EQ(f.atlas.events().back().subject, "liver");
}

TEST(Entries, NewVersionsFollowTheirParentAndInheritMetadata) {
    Fixture f;
    CommitRequest rq = request("liver");
    rq.ontology = "FMA:7197";
    rq.tags = std::vector<std::string>{"organ"};
    f.atlas.commitMask(rq, box({1, 1, 1}, {4, 4, 4}));
    const VersionRecord v2 = f.atlas.commitMask(request("liver", "grown"), box({1, 1, 1}, {5, 5, 5}));
    EXPECT_EQ(v2.version, 2);
    EXPECT_EQ(v2.parentVersion, 1);
    EXPECT_EQ(v2.metadata.ontology, "FMA:7197");
    EXPECT_EQ(v2.metadata.tags, (std::vector<std::string>{"organ"}));
    CommitRequest clear = request("liver");
    clear.tags = std::vector<std::string>{};
    clear.ontology = "";
    const VersionRecord v3 = f.atlas.commitMask(clear, box({1, 1, 1}, {5, 5, 5}));
    EXPECT_TRUE(v3.metadata.tags.empty());
    EXPECT_TRUE(v3.metadata.ontology.empty());
    EXPECT_EQ(v3.maskHash, v2.maskHash);
    EXPECT_EQ(v3.blob, v2.blob);  // the same mask is stored once
    // Old versions are untouched.
    EXPECT_EQ(f.atlas.version({"liver", 1}).stats.voxels, 27);
    EXPECT_EQ(f.atlas.version({"liver", 0}).version, 3);
    EXPECT_EQ(f.atlas.history("liver").size(), 3u);
}

TEST(Entries, ExpectVersionIsOptimisticConcurrency) {
    Fixture f;
    CommitRequest rq = request("liver");
    rq.expectVersion = 0;
    f.atlas.commitMask(rq, box({1, 1, 1}, {3, 3, 3}));
    const size_t events = f.atlas.events().size();
    EXPECT_THROW(f.atlas.commitMask(rq, box({1, 1, 1}, {4, 4, 4})), ConflictError);  // exists
    rq.expectVersion = 1;
    EXPECT_EQ(f.atlas.commitMask(rq, box({1, 1, 1}, {4, 4, 4})).version, 2);
    try {
        f.atlas.commitMask(rq, box({1, 1, 1}, {5, 5, 5}));
        FAIL() << "a stale --expect-version must conflict";
    } catch (const ConflictError& e) {
        EXPECT_NE(std::string(e.what()).find("at version 2, not the expected 1"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(f.atlas.events().size(), events + 1);
    EXPECT_EQ(f.atlas.history("liver").size(), 2u);
}

TEST(Entries, MetadataThatBreaksTheSchemaIsRefusedWithItsMessage) {
    Fixture f;
    const Mask m = box({1, 1, 1}, {3, 3, 3});
    auto refused = [&](CommitRequest rq, const std::string& needle) {
        try {
            f.atlas.commitMask(rq, m);
            ADD_FAILURE() << "accepted " << rq.entry;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    refused(request("bad name!"), "[name]: Failed to match regex");
    refused(request("x@2"), "[name]");
    CommitRequest onto = request("liver");
    onto.ontology = "FMA 7197";
    refused(onto, "[ontology]");
    CommitRequest tag = request("liver");
    tag.tags = std::vector<std::string>{"ok", "not ok"};
    refused(tag, "[tags][1]");
    EXPECT_TRUE(f.atlas.query({}).empty());
    EXPECT_TRUE(f.atlas.blobs().list().size() == 1u);  // only the source
}

TEST(Entries, MasksMustLieOnTheirSourcesGrid) {
    Fixture f;
    Mask wrong({20, 12, 8});
    EXPECT_THROW(f.atlas.commitMask(request("liver"), wrong), InputError);
    CommitRequest rq = request("liver");
    rq.source = "ct";
    EXPECT_THROW(f.atlas.commitMask(rq, box({0, 0, 0}, {1, 1, 1})), NotFoundError);
}

TEST(Entries, DependenciesMustExistAndHaveMasks) {
    Fixture f;
    f.atlas.commitMask(request("liver"), box({1, 1, 1}, {5, 5, 5}));
    CommitRequest g = request("abdomen");
    f.atlas.commitGroup(g);
    CommitRequest rq = request("liver_core");
    rq.dependencies = {{"liver", 2}};
    EXPECT_THROW(f.atlas.commitMask(rq, box({2, 2, 2}, {3, 3, 3})), NotFoundError);
    rq.dependencies = {{"spleen", 1}};
    EXPECT_THROW(f.atlas.commitMask(rq, box({2, 2, 2}, {3, 3, 3})), NotFoundError);
    rq.dependencies = {{"abdomen", 1}};
    EXPECT_THROW(f.atlas.commitMask(rq, box({2, 2, 2}, {3, 3, 3})), InputError);
    rq.dependencies = {{"liver", 1}};
    const VersionRecord v = f.atlas.commitMask(rq, box({2, 2, 2}, {3, 3, 3}));
    EXPECT_EQ(v.dependencies, (std::vector<VersionRef>{{"liver", 1}}));
}

TEST(Entries, PartOfParentsMustExistAndFormNoCycle) {
    Fixture f;
    CommitRequest rq = request("liver");
    rq.partOf = "digestive-system";
    EXPECT_THROW(f.atlas.commitMask(rq, box({1, 1, 1}, {2, 2, 2})), NotFoundError);
    CommitRequest ds = request("digestive-system");
    ds.partOf = "body";
    EXPECT_THROW(f.atlas.commitGroup(ds), NotFoundError);
    f.atlas.commitGroup(request("body"));
    f.atlas.commitGroup(ds);
    f.atlas.commitMask(rq, box({1, 1, 1}, {2, 2, 2}));
    CommitRequest loop = request("body");
    loop.partOf = "liver";  // body -> liver -> digestive-system -> body
    EXPECT_THROW(f.atlas.commitGroup(loop), UsageError);
    CommitRequest self = request("body");
    self.partOf = "body";
    EXPECT_THROW(f.atlas.commitGroup(self), UsageError);
}

TEST(Entries, DeletingAppendsATombstoneAndKeepsHistory) {
    Fixture f;
    f.atlas.commitMask(request("liver"), box({1, 1, 1}, {4, 4, 4}));
    f.atlas.commitMask(request("spleen"), box({8, 1, 1}, {10, 4, 4}));
    const int64_t before = f.atlas.lastEventId();
    const VersionRecord t = f.atlas.removeEntry(request("liver", "wrong organ"));
    EXPECT_EQ(t.kind, VersionKind::Tombstone);
    EXPECT_EQ(t.version, 2);
    EXPECT_THROW(f.atlas.removeEntry(request("liver")), NotFoundError);  // already deleted
    EXPECT_THROW(f.atlas.removeEntry(request("kidney")), NotFoundError);
    EXPECT_THROW(f.atlas.loadMask(t), UsageError);
    auto names = [](const std::vector<VersionRecord>& vs) {
        std::vector<std::string> n;
        for (const auto& v : vs) n.push_back(v.ref());
        return n;
    };
    EXPECT_EQ(names(f.atlas.query({})), (std::vector<std::string>{"spleen@1"}));
    EntryQuery withDeleted;
    withDeleted.includeDeleted = true;
    EXPECT_EQ(names(f.atlas.query(withDeleted)), (std::vector<std::string>{"liver@2", "spleen@1"}));
    EntryQuery past;
    past.asOfEvent = before;
    EXPECT_EQ(names(f.atlas.query(past)), (std::vector<std::string>{"liver@1", "spleen@1"}));
    // Committing again revives it, as version 3.
    EXPECT_EQ(f.atlas.commitMask(request("liver"), box({1, 1, 1}, {3, 3, 3})).version, 3);
    EXPECT_TRUE(f.atlas.loadMask(f.atlas.version({"liver", 1})).count() == 27);
}

TEST(Entries, QueriesByGlobTagOntologySubtreeBoxAndTime) {
    Fixture f;
    auto names = [&](const EntryQuery& q) {
        std::vector<std::string> n;
        for (const auto& v : f.atlas.query(q)) n.push_back(v.entry);
        return n;
    };
    f.atlas.commitGroup(request("body"));
    CommitRequest us = request("urinary");
    us.partOf = "body";
    f.atlas.commitGroup(us);
    CommitRequest kl = request("kidney_left");
    kl.partOf = "urinary";
    kl.tags = std::vector<std::string>{"organ", "paired"};
    kl.ontology = "FMA:7205";
    f.atlas.commitMask(kl, box({0, 0, 0}, {4, 4, 4}));
    const int64_t afterLeft = f.atlas.lastEventId();
    CommitRequest kr = request("kidney_right");
    kr.partOf = "urinary";
    kr.tags = std::vector<std::string>{"organ", "paired"};
    kr.ontology = "FMA:7204";
    f.atlas.commitMask(kr, box({16, 0, 0}, {20, 4, 4}));
    CommitRequest li = request("liver");
    li.tags = std::vector<std::string>{"organ"};
    f.atlas.commitMask(li, box({8, 6, 4}, {12, 10, 8}));

    EntryQuery q;
    q.nameGlob = "kidney_*";
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_left", "kidney_right"}));
    q = {};
    q.tags = {"organ"};
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_left", "kidney_right", "liver"}));
    q.tags = {"organ", "paired"};
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_left", "kidney_right"}));
    q = {};
    q.ontology = "FMA:7204";
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_right"}));
    q = {};
    q.under = "body";
    EXPECT_EQ(names(q), (std::vector<std::string>{"body", "kidney_left", "kidney_right", "urinary"}));
    q.under = "urinary";
    q.nameGlob = "*left";
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_left"}));
    q = {};
    q.under = "nowhere";
    EXPECT_THROW(f.atlas.query(q), NotFoundError);
    // World box: the source's x runs from -10.25 mm in 0.5 mm steps; kidney_right is x 16..19.
    q = {};
    q.overlaps = WorldBox{{-10 + 15.6 * 0.5, -100, -100}, {100, 100, 1000}};
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_right"}));
    q.overlaps = WorldBox{{-100, -100, -100}, {-10 + 0.1, 100, 1000}};  // touches voxel 0 only
    EXPECT_EQ(names(q), (std::vector<std::string>{"kidney_left"}));
    // The past: by event, and by time.
    q = {};
    q.asOfEvent = afterLeft;
    EXPECT_EQ(names(q), (std::vector<std::string>{"body", "kidney_left", "urinary"}));
    q.asOfEvent = f.atlas.resolveAsOf("1970-01-01");
    EXPECT_EQ(*q.asOfEvent, 0);
    EXPECT_TRUE(names(q).empty());
    EXPECT_EQ(f.atlas.resolveAsOf("2999-01-01T00:00Z"), f.atlas.lastEventId());
    EXPECT_EQ(f.atlas.resolveAsOf(std::to_string(afterLeft)), afterLeft);
    EXPECT_EQ(f.atlas.resolveAsOf(f.atlas.events().at(size_t(afterLeft - 1)).time), afterLeft);
    for (const char* bad : {"yesterday", "2026-13-01", "2026-12-12T25:00", "99999", "0", ""})
        EXPECT_THROW(f.atlas.resolveAsOf(bad), UsageError) << bad;
    EXPECT_THROW(parseWorldBox("1,2,3"), UsageError);
    EXPECT_THROW(parseWorldBox("0,0,0,-1,1,1"), UsageError);
}

TEST(Entries, VersionRefsParseStrictly) {
    EXPECT_EQ(parseVersionRef("liver"), (VersionRef{"liver", 0}));
    EXPECT_EQ(parseVersionRef("liver@12"), (VersionRef{"liver", 12}));
    for (const char* bad : {"", "@1", "liver@", "liver@0", "liver@-1", "liver@1x", "liver@@1"})
        EXPECT_THROW(parseVersionRef(bad), UsageError) << bad;
}

TEST(Entries, AVersionOneCatalogMigratesAndKeepsItsSources) {
    test::TempDir dir;
    const fs::path a = dir / "old";
    fs::create_directories(a / "objects" / "tmp");
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((a / "atlas.db").c_str(), &db), SQLITE_OK);
    const std::string ddl = std::string(schema::catalogBaseDdl()) +
                            "INSERT INTO meta VALUES ('schema_version', '1');"
                            "INSERT INTO events (time, author, kind, subject, payload) VALUES "
                            "('2026-01-01T00:00:00.000Z', 'old', 'init', 'old', '{}');";
    ASSERT_EQ(sqlite3_exec(db, ddl.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
    {
        Atlas atlas = Atlas::open(a);
        EXPECT_EQ(atlas.schemaVersion(), schema::kCatalogVersion);
        ASSERT_EQ(atlas.events().size(), 2u);
        EXPECT_EQ(atlas.events()[1].kind, "migrate");
        EXPECT_EQ(atlas.events()[1].payload["from"], 1);
        EXPECT_TRUE(atlas.query({}).empty());
        EXPECT_TRUE(atlas.verify().ok());
    }
    EXPECT_EQ(Atlas::open(a).events().size(), 2u);  // migrated once
    EXPECT_EQ(schema::catalogMigrations().size(), size_t(schema::kCatalogVersion - 1));
}

TEST(Entries, VerifyNamesDamageAndGcRemovesOnlyWhatNothingReferences) {
    Fixture f;
    const VersionRecord liver = f.atlas.commitMask(request("liver"), box({1, 1, 1}, {6, 6, 6}));
    const VersionRecord spleen = f.atlas.commitMask(request("spleen"), box({8, 1, 1}, {12, 6, 6}));
    VerifyReport ok = f.atlas.verify();
    EXPECT_TRUE(ok.ok()) << (ok.problems.empty() ? "" : ok.problems[0]);
    EXPECT_EQ(ok.versions, 2);
    EXPECT_EQ(ok.blobsChecked, 3);

    // An unreferenced blob and an abandoned temp are gc's business, not damage; a temp whose
    // writer still holds it is left alone.
    TempBlob orphan = f.atlas.blobs().newTemp();
    test::writeFile(orphan.path(), "orphan");
    f.atlas.blobs().adopt(orphan);
    test::writeFile(f.atlas.blobs().dir() / "tmp" / "blob-dead", "half");
    TempBlob live = f.atlas.blobs().newTemp();
    const VerifyReport r = f.atlas.verify();
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.unreferencedBlobs.size(), 1u);
    EXPECT_EQ(r.abandonedTemps, 1);
    const GcReport g = f.atlas.gc();
    EXPECT_EQ(g.blobsRemoved, 1);
    EXPECT_EQ(g.bytesRemoved, 6);
    EXPECT_EQ(g.tempsRemoved, 1);
    EXPECT_EQ(g.blobsKept, 3);
    EXPECT_TRUE(fs::exists(live.path()));
    EXPECT_EQ(f.atlas.events().back().kind, "gc");

    // Damage: a flipped byte in liver's blob, spleen's blob gone.
    const fs::path lp = f.atlas.blobs().pathOf(liver.blob);
    std::string bytes = test::readFile(lp);
    bytes[bytes.size() / 2] ^= 0x5a;
    fs::permissions(lp, fs::perms::owner_write, fs::perm_options::add);
    test::writeFile(lp, bytes);
    fs::remove(f.atlas.blobs().pathOf(spleen.blob));
    const VerifyReport bad = f.atlas.verify();
    ASSERT_EQ(bad.problems.size(), 2u);
    EXPECT_NE(bad.problems[0].find("liver@1"), std::string::npos) << bad.problems[0];
    EXPECT_NE(bad.problems[0].find("damaged"), std::string::npos) << bad.problems[0];
    EXPECT_NE(bad.problems[1].find("spleen@1"), std::string::npos) << bad.problems[1];
    EXPECT_NE(bad.problems[1].find("missing"), std::string::npos) << bad.problems[1];
    EXPECT_THROW(f.atlas.loadMask(spleen), VerificationError);
}

TEST(Entries, ReplayRecomputesDependenciesFirstAndCountsTheDifference) {
    Fixture f;
    const Mask liver1 = box({1, 1, 1}, {6, 6, 6});
    f.atlas.commitMask(request("liver"), liver1);
    f.atlas.commitMask(request("liver"), box({1, 1, 1}, {7, 7, 7}));
    CommitRequest core = request("core");
    core.dependencies = {{"liver", 1}};
    f.atlas.commitMask(core, box({2, 2, 2}, {5, 5, 5}));
    f.atlas.commitGroup(request("abdomen"));

    // A recompute that reproduces everything but liver@2, which gains two voxels.
    std::vector<std::string> order;
    auto recompute = [&](const VersionRecord& v, const DependencyMasks& deps) {
        order.push_back(v.ref());
        if (v.entry == "core") {
            EXPECT_TRUE(deps({"liver", 1}).sameBits(liver1));
            return box({2, 2, 2}, {5, 5, 5});
        }
        if (v.version == 1) return liver1;
        Mask m = box({1, 1, 1}, {7, 7, 7});
        m.set(10, 10, 8, true);
        m.set(11, 10, 8, true);
        return m;
    };
    const auto all = replay(f.atlas, {}, recompute);
    EXPECT_EQ(order, (std::vector<std::string>{"liver@1", "liver@2", "core@1"}));
    ASSERT_EQ(all.size(), 3u);
    EXPECT_TRUE(all[0].matched);
    EXPECT_FALSE(all[1].matched);
    EXPECT_EQ(all[1].added, 2);
    EXPECT_EQ(all[1].removed, 0);
    EXPECT_TRUE(all[2].matched);

    order.clear();
    const auto one = replay(f.atlas, {{"core", 1}}, recompute);
    EXPECT_EQ(order, (std::vector<std::string>{"liver@1", "core@1"}));
    EXPECT_FALSE(one[0].requested);
    EXPECT_TRUE(one[1].requested);

    // A failing dependency fails its dependents with a reason, not an exception.
    auto broken = [&](const VersionRecord& v, const DependencyMasks& deps) -> Mask {
        if (v.entry == "liver") throw InputError("source unreadable");
        return recompute(v, deps);
    };
    const auto failed = replay(f.atlas, {{"core", 1}}, broken);
    EXPECT_NE(failed[0].error.find("source unreadable"), std::string::npos);
    EXPECT_NE(failed[1].error.find("could not be replayed"), std::string::npos);
    EXPECT_THROW(replay(f.atlas, {{"abdomen", 1}}, recompute), UsageError);
    EXPECT_THROW(replay(f.atlas, {{"kidney", 0}}, recompute), NotFoundError);
}

}  // namespace
}  // namespace cryoatlas::store
