// Recipes run by z-slabs against the whole-volume run: the same mask hash, stats, component
// count, fits and step reports, and rows that put together are the whole run's mask, for the
// example recipes on the phantom and for step lists that use every step the slab run supports,
// with slabs of 1, 2 and 7 slices (thinner than the halos of the steps), a spiral component that
// crosses every slab, and slabs with nothing in them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/mask_grid.h"
#include "atlas/core/mask_stats.h"
#include "ingest/phantom.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"
#include "segment/recipe_slabs.h"
#include "support/phantom_sources.h"
#include "support/thread_ranks.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

namespace fs = std::filesystem;

using test::phantomSources;
using test::Sources;

const ingest::Phantom& defaultPhantom() {
    static const ingest::Phantom p = ingest::makePhantom(ingest::PhantomOptions{});
    return p;
}

const ingest::Phantom& smallPhantom() {
    static const ingest::Phantom p = [] {
        ingest::PhantomOptions o;
        o.size = {96, 96, 64};
        return ingest::makePhantom(o);
    }();
    return p;
}

/// Runs `r` by slabs of `depth` shared by 2, 3 and 4 processes (threads), and expects rank 0 to
/// receive `expected`'s rows in order and give its hash, stats and reports; every process gives
/// the same step voxel counts and component count.
void expectSameAcrossProcesses(const Recipe& r, RecipeResolver& res, const SlabRunOptions& o,
                               const RecipeResult& expected) {
    const Dims d = expected.mask.dims();
    for (int n : {2, 3, 4}) {
        if (d[2] < n) continue;
        SCOPED_TRACE(std::to_string(n) + " processes");
        Mask joined(d, expected.mask.geometry());
        int64_t next = 0;
        std::vector<RecipeResult> results(static_cast<size_t>(n));
        test::runOnThreadRanks(n, [&](Ranks& ranks) {
            SlabRunOptions shared = o;
            shared.ranks = &ranks;
            MaskRowsSink sink;
            if (ranks.rank() == 0)
                sink = [&](const Mask& rows, int64_t z0) {
                    ASSERT_EQ(z0, next);
                    next = z0 + rows.dim(2);
                    std::copy(rows.words(), rows.words() + rows.wordCount(), joined.row(0, z0));
                };
            results[size_t(ranks.rank())] = runRecipeBySlabs(r, res, sink, shared);
        });
        EXPECT_EQ(next, d[2]);
        EXPECT_TRUE(joined.sameBits(expected.mask))
            << joined.count() << " voxels across processes, " << expected.mask.count() << " whole";
        EXPECT_EQ(results[0].hash, expected.hash);
        EXPECT_EQ(toJson(results[0].stats), toJson(expected.stats));
        for (const RecipeResult& got : results) {
            EXPECT_EQ(got.componentCount, expected.componentCount);
            EXPECT_EQ(toJson(got.ellipsoids), toJson(expected.ellipsoids));
            ASSERT_EQ(got.steps.size(), expected.steps.size());
            for (size_t i = 0; i < got.steps.size(); ++i)
                EXPECT_EQ(got.steps[i].voxels, expected.steps[i].voxels) << "after steps[" << i << "]";
        }
    }
}

/// Runs `r` by slabs shared by n processes (threads) that each expect to fail with an E: each
/// one's message (empty where it did not throw an E).
template <class E>
std::vector<std::string> errorsOnProcesses(int n, const Recipe& r, RecipeResolver& res,
                                           SlabRunOptions o = {}) {
    std::vector<std::string> errors(static_cast<size_t>(n));
    test::runOnThreadRanks(n, [&](Ranks& ranks) {
        SlabRunOptions shared = o;
        shared.ranks = &ranks;
        try {
            runRecipeBySlabs(r, res, nullptr, shared);
        } catch (const E& e) {
            errors[size_t(ranks.rank())] = e.what();
        }
    });
    return errors;
}

/// Runs `r` whole and by slabs of `depth` (in one process, and shared by processes unless
/// `acrossProcesses` is false), and expects the same results; the slabs, put together, and the
/// grid built from them, must be the whole mask's.
void expectSameAsWholeRun(const Recipe& r, RecipeResolver& res, int64_t depth,
                          std::optional<size_t> until = {}, bool acrossProcesses = true) {
    SCOPED_TRACE("slabs of " + std::to_string(depth));
    RunOptions whole;
    whole.until = until;
    const RecipeResult expected = runRecipe(r, res, whole);
    std::string counts;
    for (const StepReport& s : expected.steps) counts += " " + std::to_string(s.voxels);
    SCOPED_TRACE("voxels after each step:" + counts);
    EXPECT_GT(expected.stats.voxels, 0) << "a test recipe that keeps nothing shows little";

    const Dims d = expected.mask.dims();
    Mask joined(d, expected.mask.geometry());
    MaskGridBuilder grid(d, expected.mask.geometry());
    int64_t next = 0;
    SlabRunOptions o;
    o.slabDepth = depth;
    o.until = until;
    // Reads of 1 to 3 slices: blocks of the source smaller than the slabs (the largest divisor
    // of the depth that fits).
    const int64_t sliceBytes = d[0] * d[1] * int64_t(voxelBytes(res.sourceSlabs(r.source)->type()));
    o.readBytes = 3 * sliceBytes;
    const RecipeResult got = runRecipeBySlabs(
        r, res,
        [&](const Mask& rows, int64_t z0) {
            ASSERT_EQ(z0, next);
            ASSERT_EQ(rows.dims()[0], d[0]);
            ASSERT_EQ(rows.dims()[1], d[1]);
            next = z0 + rows.dim(2);
            std::copy(rows.words(), rows.words() + rows.wordCount(), joined.row(0, z0));
            grid.add(rows, z0);
        },
        o);
    EXPECT_EQ(next, d[2]);
    EXPECT_TRUE(joined.sameBits(expected.mask))
        << joined.count() << " voxels by slabs, " << expected.mask.count() << " whole";
    EXPECT_EQ(got.hash, expected.hash);
    EXPECT_EQ(toJson(got.stats), toJson(expected.stats));
    EXPECT_EQ(got.componentCount, expected.componentCount);
    EXPECT_EQ(got.stepsRun, expected.stepsRun);
    EXPECT_EQ(toJson(got.ellipsoids), toJson(expected.ellipsoids));
    ASSERT_EQ(got.steps.size(), expected.steps.size());
    for (size_t i = 0; i < got.steps.size(); ++i) {
        EXPECT_EQ(got.steps[i].voxels, expected.steps[i].voxels) << "after steps[" << i << "]";
        EXPECT_EQ(got.steps[i].step, expected.steps[i].step);
        EXPECT_EQ(got.steps[i].note, expected.steps[i].note);
    }
    // The grid from the slabs is the canonical one of the whole mask.
    const openvdb::MaskGrid::Ptr built = grid.finish();
    const openvdb::MaskGrid::Ptr canonical = gridFromMask(expected.mask);
    EXPECT_EQ(built->tree().leafCount(), canonical->tree().leafCount());
    EXPECT_EQ(built->tree().activeTileCount(), canonical->tree().activeTileCount());
    EXPECT_TRUE(maskFromGrid(*built, d, expected.mask.geometry()).sameBits(expected.mask));
    o.readBytes = SlabRunOptions{}.readBytes;
    if (acrossProcesses) expectSameAcrossProcesses(r, res, o, expected);
}

SlabRunOptions slabsOf(int64_t depth) {
    SlabRunOptions o;
    o.slabDepth = depth;
    return o;
}

Recipe onSource(const std::string& name, const AnyVolume& v, const nlohmann::json& steps) {
    nlohmann::json doc = {{"format", "cryoatlas-recipe-2"},
                          {"source", {{"name", name}, {"hash", hashVolume(v)}}},
                          {"steps", steps}};
    return recipeFromJson(doc, "test");
}

nlohmann::json fatClass(const std::string& mode = "replace") {
    return {{"op", "classify"},
            {"mode", mode},
            {"ellipsoids",
             {{"classes",
               {{{"f", 3.0},
                 {"outlines",
                  {{{"axis", "z"},
                    {"slice", 32},
                    {"polygon", {{20, 40}, {26, 40}, {26, 46}, {20, 46}}}}}}}}}}}};
}

TEST(RecipeSlabs, ExampleRecipesOnTheDefaultPhantom) {
    Sources res = phantomSources(defaultPhantom());
    for (const auto& file :
         fs::directory_iterator(fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom")) {
        const std::string name = file.path().filename().string();
        if (name.find(".recipe.json") == std::string::npos) continue;
        SCOPED_TRACE(name);
        const Recipe r = readRecipe(file.path().string());
        expectSameAsWholeRun(r, res, 7);
    }
    for (const char* name : {"liver", "skin", "vertebra_ct"}) {
        SCOPED_TRACE(name);
        const Recipe r = readRecipe((fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" /
                                     (std::string(name) + ".recipe.json"))
                                        .string());
        expectSameAsWholeRun(r, res, 1);
        expectSameAsWholeRun(r, res, 2);
    }
}

TEST(RecipeSlabs, EveryLocalStepWithHalosWiderThanTheSlabs) {
    Sources res = phantomSources(smallPhantom());
    const Recipe r = onSource("rgb", smallPhantom().rgb,
                              {fatClass(),
                               {{"op", "erode"}, {"radius", 1}},
                               {{"op", "dilate"}, {"radius", 2}, {"element", "6"}},
                               {{"op", "margin"}, {"distance", 1.5}},
                               {{"op", "margin"}, {"distance", -1.0}},
                               {{"op", "smooth"}, {"method", "median"}, {"radius", 1}},
                               {{"op", "close"}, {"radius", 1.2}, {"unit", "mm"}},
                               {{"op", "dilate"}, {"radius", 2}},
                               {{"op", "smooth"}, {"method", "gaussian"}, {"sigma", 2.0}},
                               {{"op", "hollow"}, {"thickness", 4.0}, {"side", "centred"}},
                               {{"op", "fill-holes"}, {"axis", "z"}}});
    for (int64_t depth : {1, 2, 7, 64, 100}) expectSameAsWholeRun(r, res, depth);
    expectSameAsWholeRun(r, res, 3, 4);
}

TEST(RecipeSlabs, RegionsEditsLogicalAndCombinedClassifications) {
    Sources res = phantomSources(smallPhantom());
    // World points around the volume's centre voxel, and the voxel size, from its geometry.
    const Geometry& g = smallPhantom().rgb.geometry();
    auto world = [&](double x, double y, double z) {
        const glm::dvec3 p(g.worldFromVoxel() * glm::dvec4(x, y, z, 1.0));
        return nlohmann::json{p.x, p.y, p.z};
    };
    const double mm = g.spacing.x;
    const Recipe r = onSource(
        "rgb", smallPhantom().rgb,
        {fatClass(),
         {{"op", "region"}, {"sphere", {{"centre", world(48, 48, 32)}, {"radius", 30 * mm}}}},
         fatClass("union"),
         {{"op", "region"},
          {"cylinder",
           {{"from", world(40, 40, 3)}, {"to", world(55, 50, 60)}, {"radius", 33 * mm}}}},
         {{"op", "edit"},
          {"mode", "add"},
          {"polygon", {{"axis", "y"}, {"slice", 30}, {"points", {{30, 10}, {40, 10}, {40, 30}}}}}},
         {{"op", "edit"},
          {"mode", "add"},
          {"polygon", {{"axis", "x"}, {"slice", 50}, {"points", {{10, 5}, {60, 5}, {60, 50}}}}}},
         {{"op", "edit"},
          {"mode", "remove"},
          {"polygon", {{"axis", "z"}, {"slice", 20}, {"points", {{5, 5}, {55, 5}, {55, 55}}}}}},
         {{"op", "edit"},
          {"mode", "add"},
          {"brush", {{"radius", 4.0}, {"points", {{33, 30, 2}, {38, 34, 24}, {60, 70, 40}}}}}},
         {{"op", "edit"},
          {"mode", "remove"},
          {"brush",
           {{"radius", 3.0}, {"units", "mm"}, {"points", {world(40, 40, 20), world(44, 41, 30)}}}}},
         fatClass("subtract"),
         {{"op", "region"}, {"box", {{"min", {4, 6, 3}}, {"max", {90, 88, 61}}}}},
         {{"op", "fill-holes"}},
         {{"op", "region"},
          {"box", {{"min", world(5, 8, 4)}, {"max", world(88, 80, 58)}, {"unit", "mm"}}}}});
    for (int64_t depth : {1, 2, 7}) expectSameAsWholeRun(r, res, depth);
}

nlohmann::json quad(double x0, double y0, double size) {
    return {{x0, y0}, {x0 + size, y0}, {x0 + size, y0 + size * 0.7}, {x0, y0 + size}};
}
/// A key outline of fill-between-slices (on the step's axis).
nlohmann::json key(int64_t slice, double x0, double y0, double size) {
    return {{"slice", slice}, {"polygon", quad(x0, y0, size)}};
}
/// A polygon edit on a z slice.
nlohmann::json zEdit(int64_t slice, double x0, double y0, double size) {
    return {{"op", "edit"},
            {"mode", "add"},
            {"polygon", {{"axis", "z"}, {"slice", slice}, {"points", quad(x0, y0, size)}}}};
}

TEST(RecipeSlabs, FillBetweenSlicesAlongZFromOutlinesAndFromTheMask) {
    Sources res = phantomSources(smallPhantom());
    const Recipe outlines = onSource(
        "rgb", smallPhantom().rgb,
        {fatClass(),
         {{"op", "fill-between-slices"},
          {"axis", "z"},
          {"mode", "add"},
          {"outlines", {key(12, 20, 20, 30), key(30, 30, 25, 20), key(51, 22, 40, 35)}}},
         {{"op", "fill-between-slices"},
          {"axis", "z"},
          {"mode", "remove"},
          {"outlines", {key(20, 25, 25, 10), key(26, 28, 27, 8)}}}});
    const Recipe fromMask = onSource(
        "rgb", smallPhantom().rgb,
        {zEdit(9, 10, 10, 40), zEdit(25, 30, 20, 25), zEdit(26, 35, 22, 20), zEdit(44, 20, 45, 30),
         {{"op", "fill-between-slices"}, {"axis", "z"}},
         {{"op", "close"}, {"radius", 1}}});
    for (int64_t depth : {1, 2, 7, 64}) {
        expectSameAsWholeRun(outlines, res, depth);
        expectSameAsWholeRun(fromMask, res, depth, std::nullopt, false);
    }
    // The mask's own key slices span every process's part: refused there, before any work.
    const std::vector<std::string> errors = errorsOnProcesses<InputError>(2, fromMask, res);
    EXPECT_EQ(errors[0].rfind("steps[4] (fill-between-slices): fill-between-slices of the mask's "
                              "own slices is not run across processes yet",
                              0),
              0u)
        << errors[0];
    EXPECT_EQ(errors[1], errors[0]);
}

TEST(RecipeSlabs, ComponentsAndHolesOnTheCt) {
    Sources res = phantomSources(smallPhantom());
    const AnyVolume& ct = smallPhantom().ct;
    for (const char* select : {"largest", "min-size"}) {
        SCOPED_TRACE(select);
        nlohmann::json comps = {{"op", "components"}, {"connectivity", 26}, {"select", select}};
        if (std::string(select) == "min-size") comps["minSize"] = 20;
        const Recipe r =
            onSource("ct", ct,
                     {{{"op", "classify"}, {"threshold", {{"lo", 1000}, {"hi", 4095}}}},
                      {{"op", "open"}, {"radius", 1}},
                      comps,
                      {{"op", "fill-holes"}, {"connectivity", 26}},
                      {{"op", "close"}, {"radius", 1}}});
        for (int64_t depth : {1, 2, 7}) expectSameAsWholeRun(r, res, depth);
    }
}

/// A scalar volume: a helix tube from z = 0 to the top (one component crossing every slab) and
/// small balls around it; with a gap, slices 30 .. 44 hold nothing (whole slabs are empty).
Volume<uint8_t> helixVolume(bool gap = false) {
    Volume<uint8_t> v({48, 40, 72}, 0);
    v.geometry().spacing = {0.5, 0.6, 1.0};
    for (int64_t z = 0; z < v.dim(2); ++z)
        for (int64_t y = 0; y < v.dim(1); ++y)
            for (int64_t x = 0; x < v.dim(0); ++x) {
                const double t = double(z) * 0.35;
                const double cx = 24 + 13 * std::cos(t), cy = 20 + 12 * std::sin(t);
                const bool inGap = gap && z >= 30 && z < 45;
                const bool helix = !inGap && std::hypot(double(x) - cx, double(y) - cy) < 3.2;
                const bool ball = !inGap && (x * 7 + y * 13 + z * 3) % 97 == 0;
                if (helix) v(x, y, z) = 200;
                if (ball) v(x, y, z) = 150;
            }
    return v;
}

TEST(RecipeSlabs, ASpiralCrossingEverySlabAndEmptySlabs) {
    for (bool gap : {false, true}) {
        SCOPED_TRACE(gap ? "with empty slices" : "one helix");
        Sources res;
        res.add("ct", helixVolume(gap));
        const AnyVolume& v = res.source({"ct", ""});
        const Recipe r = onSource(
            "ct", v,
            {{{"op", "classify"}, {"threshold", {{"lo", 100}, {"hi", 255}}}},
             {{"op", "components"}, {"connectivity", 6}, {"select", "largest"}},
             {{"op", "fill-holes"}},
             {{"op", "dilate"}, {"radius", 1}},
             {{"op", "components"}, {"connectivity", 18}, {"select", "n-largest"}, {"count", 3}}});
        for (int64_t depth : {1, 2, 7, 15, 72}) expectSameAsWholeRun(r, res, depth);
    }
}

TEST(RecipeSlabs, SeedsAndTheirErrorsAreTheWholeRuns) {
    Sources res;
    res.add("ct", helixVolume());
    const AnyVolume& v = res.source({"ct", ""});
    auto withSeed = [&](nlohmann::json seed) {
        return onSource("ct", v,
                        {{{"op", "classify"}, {"threshold", {{"lo", 100}, {"hi", 255}}}},
                         {{"op", "components"}, {"select", "seeds"}, {"seeds", {seed}}}});
    };
    const int64_t z = 35;
    const int64_t x = int64_t(std::lround(24 + 13 * std::cos(0.35 * z)));
    const int64_t y = int64_t(std::lround(20 + 12 * std::sin(0.35 * z)));
    expectSameAsWholeRun(withSeed({x, y, z}), res, 4);
    const Recipe onBackground = withSeed({0, 39, 10});
    std::string wholeError, slabError;
    try {
        runRecipe(onBackground, res);
    } catch (const InputError& e) {
        wholeError = e.what();
    }
    try {
        runRecipeBySlabs(onBackground, res, nullptr, slabsOf(3));
    } catch (const InputError& e) {
        slabError = e.what();
    }
    EXPECT_FALSE(wholeError.empty());
    EXPECT_EQ(slabError, wholeError);
    // Shared by processes, only the one whose part holds the seed finds it on background; every
    // process throws its error, and none waits for ever.
    for (int n : {2, 3, 4}) {
        const std::vector<std::string> errors =
            errorsOnProcesses<InputError>(n, onBackground, res, slabsOf(3));
        for (const std::string& e : errors) EXPECT_EQ(e, wholeError) << n << " processes";
    }
}

TEST(RecipeSlabs, ProcessesNeedASliceEachAndTheirErrorsReachAll) {
    Sources res;
    Volume<uint8_t> thin({8, 8, 3}, 200);
    res.add("ct", thin);
    const Recipe r = onSource("ct", res.source({"ct", ""}),
                              {{{"op", "classify"}, {"threshold", {{"lo", 100}, {"hi", 255}}}},
                               {{"op", "components"}, {"select", "largest"}}});
    const std::vector<std::string> errors = errorsOnProcesses<UsageError>(4, r, res);
    EXPECT_NE(errors[0].find("needs at least 4 slices, one per process"), std::string::npos)
        << errors[0];
    for (const std::string& e : errors) EXPECT_EQ(e, errors[0]);
    // Three processes on three slices: parts of one slice each.
    Volume<uint8_t> three({8, 8, 3}, 0);
    for (int64_t z = 0; z < 3; ++z) three(1 + z, 2, z) = 200;  // one diagonal component
    res.add("ct3", three);
    const Recipe diagonal = onSource("ct3", res.source({"ct3", ""}),
                                     {{{"op", "classify"}, {"threshold", {{"lo", 100}, {"hi", 255}}}},
                                      {{"op", "components"}, {"connectivity", 26}, {"select", "largest"}}});
    const RecipeResult whole = runRecipe(diagonal, res);
    EXPECT_EQ(whole.componentCount, 1);
    expectSameAcrossProcesses(diagonal, res, slabsOf(1), whole);
}

TEST(RecipeSlabs, StepsNotRunBySlabsAreRefusedBeforeAnyWork) {
    Sources res = phantomSources(smallPhantom());
    int sinkCalls = 0;
    const MaskRowsSink sink = [&](const Mask&, int64_t) { ++sinkCalls; };
    const Recipe between =
        onSource("rgb", smallPhantom().rgb, {fatClass(), {{"op", "fill-between-slices"}, {"axis", "x"}}});
    try {
        runRecipeBySlabs(between, res, sink);
        ADD_FAILURE() << "fill-between-slices along x ran by slabs";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(
                      "steps[1] (fill-between-slices): fill-between-slices along x is not run by slabs", 0),
                  0u)
            << e.what();
    }
    const Recipe xHoles =
        onSource("rgb", smallPhantom().rgb, {fatClass(), {{"op", "fill-holes"}, {"axis", "x"}}});
    EXPECT_THROW(runRecipeBySlabs(xHoles, res, sink), InputError);
    EXPECT_EQ(sinkCalls, 0);
    EXPECT_THROW(
        runRecipeBySlabs(onSource("rgb", smallPhantom().rgb, {fatClass()}), res, sink, slabsOf(0)),
        InputError);
}

}  // namespace
