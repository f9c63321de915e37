// atlas/app as a library, with no binary: the demo pipeline, one Selection for every front end
// (both versions of an entry kept, groups skipped by queries and refused by name, one JSON form),
// an execution context per request (its own thread count, a cancel that writes nothing), renders
// to memory, exports of two versions of one entry, errors that name fields and not flags, and
// the read-only catalog.
#include <gtest/gtest.h>

#include <filesystem>

#include "atlas/app/commit.h"
#include "atlas/app/demo.h"
#include "atlas/app/export.h"
#include "atlas/app/render.h"
#include "atlas/app/selection.h"
#include "atlas/app/slice_view.h"
#include "atlas/app/version_diff.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/image_file.h"
#include "interop/label_file.h"
#include "render/image_output.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

class Workflows : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir = new TempDir;
        app::Execution exec;
        result = new app::DemoResult(app::runDemo({(dir->path() / "d").string(), {}, false}, exec));
    }
    static void TearDownTestSuite() {
        delete result;
        delete dir;
    }
    static fs::path atlasDir() { return dir->path() / "d" / "atlas"; }
    static inline TempDir* dir = nullptr;
    static inline app::DemoResult* result = nullptr;
};

TEST_F(Workflows, TheDemoCommitsReplaysAndRendersItsGallery) {
    EXPECT_EQ(result->committed, 16);
    EXPECT_TRUE(result->replay.allMatched());
    EXPECT_EQ(result->replay.total, 16);
    EXPECT_EQ(result->gallery.size(), 4u);
    for (const auto& g : result->gallery) EXPECT_TRUE(fs::exists(g["image"].get<std::string>()));
    // It refuses to write over itself.
    app::Execution exec;
    try {
        app::runDemo({(dir->path() / "d").string(), {}, false}, exec);
        ADD_FAILURE() << "no error";
    } catch (const UsageError& e) {
        EXPECT_EQ(e.field(), "out");
        EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos) << e.what();
    }
}

TEST_F(Workflows, OneSelectionForEveryFrontEnd) {
    const store::Atlas atlas = store::Atlas::openReadOnly(atlasDir());
    const nlohmann::json j = nlohmann::json::parse(
        R"({"entries": ["liver", "kidney_left@1"], "query": {"tags": ["organ"], "under": "urinary-system"}})");
    const app::Selection s = app::selectionFromJson(j, "test");
    EXPECT_EQ(app::toJson(s), j);
    const auto v = app::resolveSelection(atlas, s, app::SelectionUse::Masks);
    std::vector<std::string> names;
    for (const auto& x : v) names.push_back(x.ref());
    // Named first, then the query's matches, each version once.
    EXPECT_EQ(names, (std::vector<std::string>{"liver@1", "kidney_left@1", "kidney_right@1"}));
    // A query's groups are skipped for masks, listed for ls; a group named is refused for masks,
    // naming the field that would select what is part of it.
    const app::Selection under = app::selectionFromJson(R"({"query": {"under": "urinary-system"}})"_json, "t");
    EXPECT_EQ(app::resolveSelection(atlas, under, app::SelectionUse::Masks).size(), 3u);
    EXPECT_EQ(app::resolveSelection(atlas, under, app::SelectionUse::AnyKind).size(), 4u);
    const app::Selection group = app::selectionFromJson(R"({"entries": ["urinary-system"]})"_json, "t");
    try {
        app::resolveSelection(atlas, group, app::SelectionUse::Masks);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.field(), "under");
        EXPECT_EQ(e.suggestion(), "urinary-system");
    }
    EXPECT_THROW(app::selectionFromJson(R"({"query": {"colour": "red"}})"_json, "t"), InputError);
    EXPECT_THROW(app::selectionFromJson(R"({"query": {"overlaps": [1, 2, 3]}})"_json, "t"), InputError);
}

TEST_F(Workflows, TwoVersionsOfOneEntryAreBothExportedAndRendered) {
    TempDir t;
    fs::copy(atlasDir(), t / "a", fs::copy_options::recursive);
    store::Atlas atlas = store::Atlas::open(t / "a");
    app::Execution exec;
    nlohmann::json recipe = segment::toJson(segment::recipeFromJson(atlas.version({"kidney_left", 1}).recipe, "r"));
    recipe["steps"][0]["ellipsoids"]["classes"][0].erase("ellipsoid");
    recipe["steps"][0]["ellipsoids"]["classes"][0]["f"] = 1.5;
    store::CommitRequest rq;
    rq.entry = "kidney_left";
    rq.message = "tighter";
    app::commitRecipe(atlas, segment::recipeFromJson(recipe, "r"), rq, exec);

    const app::Selection both = app::selectionFromJson(R"({"entries": ["kidney_left@1", "kidney_left@2"]})"_json, "t");
    const app::ExportResult r = app::exportEntries(atlas, {both, "seg.nrrd", (t / "both.seg.nrrd").string(), 1}, exec);
    ASSERT_EQ(r.files.size(), 1u);
    const interop::LabelFile f = interop::readLabelFile(t / "both.seg.nrrd");
    std::set<std::string> segments;
    for (const auto& s : f.segments) segments.insert(s.name);
    EXPECT_EQ(segments, (std::set<std::string>{"kidney_left@1", "kidney_left@2"}));

    render::Scene scene = render::sceneFromJson(
        R"({"format": "cryoatlas-scene-1", "entries": [{"name": "kidney_left", "version": 1}, {"name": "kidney_left", "version": 2}],
            "image": {"width": 64, "height": 48}})"_json,
        "scene");
    const app::SceneRender img = app::renderAtlasScene(atlas, scene, exec);
    ASSERT_EQ(img.entries.size(), 2u);
    EXPECT_EQ(img.frame->image.width, 64);
    // In memory, as PNG and JPEG.
    const auto px = render::toSrgb8(img.frame->image);
    const auto png = encodeImage("png", 64, 48, 3, px.data(), 6);
    const auto jpg = encodeImage("jpeg", 64, 48, 3, px.data(), 90);
    EXPECT_EQ(std::string(png.begin(), png.begin() + 4), "\x89PNG");
    EXPECT_EQ(jpg[0], 0xff);
    EXPECT_EQ(jpg[1], 0xd8);

    const app::VersionDiff d = app::diffVersions(atlas, {"kidney_left", 1}, {"kidney_left", 2});
    ASSERT_TRUE(d.voxels);
    EXPECT_GT(d.voxels->removed, 0);
}

TEST_F(Workflows, AnExecutionHasItsOwnThreadsAndACancelWritesNothing) {
    app::Execution one(1), two(2);
    EXPECT_EQ(one.run([] { return tbb::this_task_arena::max_concurrency(); }), 1);
    EXPECT_EQ(two.run([] { return tbb::this_task_arena::max_concurrency(); }), 2);
    EXPECT_THROW(app::Execution(-1), UsageError);

    TempDir t;
    fs::copy(atlasDir(), t / "a", fs::copy_options::recursive);
    store::Atlas atlas = store::Atlas::open(t / "a");
    const int64_t events = atlas.lastEventId();
    Progress progress;
    progress.cancel();
    app::Execution cancelled(0, &progress);
    const segment::Recipe recipe = segment::recipeFromJson(atlas.version({"liver", 1}).recipe, "r");
    store::CommitRequest rq;
    rq.entry = "liver_copy";
    EXPECT_THROW(app::commitRecipe(atlas, recipe, rq, cancelled), CancelledError);
    EXPECT_EQ(atlas.lastEventId(), events);
    EXPECT_THROW(atlas.version({"liver_copy", 0}), NotFoundError);
}

TEST_F(Workflows, ErrorsNameFieldsNotFlags) {
    TempDir t;
    fs::copy(atlasDir(), t / "a", fs::copy_options::recursive);
    store::Atlas atlas = store::Atlas::open(t / "a");
    const segment::Recipe recipe = segment::recipeFromJson(atlas.version({"liver", 1}).recipe, "r");
    store::CommitRequest rq;
    rq.entry = "liver";
    rq.expectVersion = 0;
    app::Execution exec;
    try {
        app::commitRecipe(atlas, recipe, rq, exec);
        ADD_FAILURE() << "no error";
    } catch (const ConflictError& e) {
        EXPECT_EQ(e.field(), "expectVersion");
        EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos) << e.what();
    }
    try {
        store::parseWorldBox("1,2,3");
        ADD_FAILURE() << "no error";
    } catch (const UsageError& e) {
        EXPECT_EQ(e.field(), "overlaps");
        EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos) << e.what();
    }
}

TEST_F(Workflows, SlicesOfAnyAxisAndTheReadOnlyCatalog) {
    const store::Atlas ro = store::Atlas::openReadOnly(atlasDir());
    EXPECT_TRUE(ro.readOnly());
    app::SourceViews views(ro);
    const app::Image8 z = app::sliceImage(views, {"rgb", {2, 47}, 1.0, std::nullopt});
    EXPECT_EQ(z.width, 192);
    EXPECT_EQ(z.height, 192);
    const app::Image8 x = app::sliceImage(views, {"rgb", {0, 100}, 0.5, std::nullopt});
    EXPECT_EQ(x.width, 96);   // y
    EXPECT_EQ(x.height, 64);  // z
    const app::Image8 ct = app::sliceImage(views, {"ct", {1, 70}, 1.0, glm::dvec2(824, 2224)});
    EXPECT_EQ(ct.width, 144);
    EXPECT_THROW(app::sliceImage(views, {"rgb", {2, 500}, 1.0, std::nullopt}), UsageError);
    // Nothing can be written through a read-only catalog.
    store::Atlas writer = store::Atlas::openReadOnly(atlasDir());
    store::CommitRequest rq;
    rq.entry = "g";
    EXPECT_THROW(writer.commitGroup(rq), UsageError);
}

}  // namespace
}  // namespace cryoatlas::test
