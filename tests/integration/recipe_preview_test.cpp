// Previews on chosen slices against the whole-volume run: every plan (slabs for local steps, a
// region's box for global ones, the whole volume otherwise) must give exactly the slices the
// whole run gives, for the example recipes on the phantom and for step lists that reach the
// edges of their windows (erosion at a slab face, dilation after a region, components).
#include <gtest/gtest.h>

#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/phantom.h"
#include "segment/recipe.h"
#include "segment/recipe_preview.h"
#include "segment/recipe_runner.h"
#include "support/phantom_sources.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

namespace fs = std::filesystem;

const ingest::Phantom& phantom() {
    static const ingest::Phantom p = [] {
        ingest::PhantomOptions o;
        o.size = {96, 96, 64};
        return ingest::makePhantom(o);
    }();
    return p;
}

/// The recipe's steps on the small phantom's RGB (hash as it is).
Recipe onPhantom(const nlohmann::json& steps) {
    nlohmann::json doc = {{"format", "cryoatlas-recipe-2"},
                          {"source", {{"name", "rgb"}, {"hash", hashVolume(phantom().rgb)}}},
                          {"steps", steps}};
    return recipeFromJson(doc, "test");
}

void expectSameAsWholeRun(const Recipe& r, RecipeResolver& res, const std::vector<SlicePlane>& planes,
                          std::optional<PreviewResult::Plan> plan, std::optional<size_t> until = {}) {
    RunOptions o;
    o.until = until;
    const RecipeResult whole = runRecipe(r, res, o);
    const PreviewResult p = previewRecipe(r, res, planes, o);
    if (plan) {
        EXPECT_EQ(int(p.plan), int(*plan));
    }
    ASSERT_EQ(p.slices.size(), planes.size());
    for (size_t i = 0; i < planes.size(); ++i) {
        const Mask expected = extractSlice(whole.mask, planes[i]);
        EXPECT_TRUE(p.slices[i].slice.sameBits(expected))
            << "plane " << axisName(planes[i].axis) << "=" << planes[i].index << ": preview "
            << p.slices[i].slice.count() << " voxels, whole run " << expected.count();
    }
}

nlohmann::json fatClass() {
    // A colour class of the phantom's fat, from one outline on the middle slice.
    return {{"op", "classify"},
            {"ellipsoids",
             {{"classes",
               {{{"f", 3.0},
                 {"outlines", {{{"axis", "z"}, {"slice", 32}, {"polygon", {{20, 40}, {26, 40}, {26, 46}, {20, 46}}}}}}}}}}}};
}

TEST(RecipePreview, LocalStepsRunOnSlabsAndMatchTheWholeRun) {
    test::Sources res = test::phantomSources(phantom());
    const std::vector<SlicePlane> planes = {{2, 32}, {1, 40}, {0, 50}, {2, 0}, {0, 95}};
    const Recipe r = onPhantom({fatClass(),
                                {{"op", "erode"}, {"radius", 1}},
                                {{"op", "dilate"}, {"radius", 2}, {"element", "6"}},
                                {{"op", "margin"}, {"distance", 1.5}},
                                {{"op", "smooth"}, {"method", "median"}, {"radius", 1}},
                                {{"op", "close"}, {"radius", 1.2}, {"unit", "mm"}}});
    expectSameAsWholeRun(r, res, planes, PreviewResult::Plan::Slabs);
    expectSameAsWholeRun(r, res, planes, PreviewResult::Plan::Slabs, 1);
}

TEST(RecipePreview, GlobalStepsAfterARegionRunOnItsBox) {
    test::Sources res = test::phantomSources(phantom());
    const std::vector<SlicePlane> planes = {{2, 30}, {1, 45}, {0, 40}};
    const Recipe r = onPhantom({fatClass(),
                                {{"op", "region"}, {"box", {{"min", {10, 20, 15}}, {"max", {60, 70, 45}}}}},
                                {{"op", "open"}, {"radius", 1}},
                                {{"op", "components"}, {"select", "largest"}},
                                {{"op", "fill-holes"}},
                                {{"op", "dilate"}, {"radius", 2}}});
    expectSameAsWholeRun(r, res, planes, PreviewResult::Plan::Box);
}

TEST(RecipePreview, GlobalStepsWithoutARegionRunOnTheWholeVolume) {
    test::Sources res = test::phantomSources(phantom());
    const Recipe r = onPhantom({fatClass(), {{"op", "components"}, {"select", "largest"}}});
    expectSameAsWholeRun(r, res, {{2, 30}}, PreviewResult::Plan::WholeVolume);
}

TEST(RecipePreview, EditsAndBrushesAreShiftedIntoTheirWindows) {
    test::Sources res = test::phantomSources(phantom());
    const std::vector<SlicePlane> planes = {{2, 20}, {1, 30}, {0, 33}};
    const Recipe r = onPhantom(
        {fatClass(),
         {{"op", "edit"}, {"mode", "add"}, {"polygon", {{"axis", "y"}, {"slice", 30}, {"points", {{30, 10}, {40, 10}, {40, 30}}}}}},
         {{"op", "edit"}, {"mode", "remove"}, {"brush", {{"radius", 3.0}, {"points", {{33, 30, 20}, {38, 34, 24}}}}}},
         {{"op", "edit"}, {"mode", "add"}, {"polygon", {{"axis", "z"}, {"slice", 20}, {"points", {{5, 5}, {15, 5}, {15, 15}}}}}},
         {{"op", "close"}, {"radius", 1}}});
    expectSameAsWholeRun(r, res, planes, PreviewResult::Plan::Slabs);
}

TEST(RecipePreview, ExampleRecipesOnTheDefaultPhantom) {
    // The shipped recipes pin the default phantom; each previewed on three slices through its
    // own seed equals the whole run there.
    static const ingest::Phantom full = ingest::makePhantom(ingest::PhantomOptions{});
    test::Sources res = test::phantomSources(full);
    for (const char* name : {"kidney_left", "liver", "vertebra_ct", "skin"}) {
        SCOPED_TRACE(name);
        const fs::path path = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / (std::string(name) + ".recipe.json");
        const Recipe r = readRecipe(path.string());
        const Dims d = dimsOf(res.source(r.source));
        expectSameAsWholeRun(r, res, {{2, d[2] / 2}, {1, d[1] / 2}, {0, d[0] / 2}}, std::nullopt);
    }
}

}  // namespace
