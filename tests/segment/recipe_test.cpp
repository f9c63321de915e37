// Recipe format 2: parsing and the canonical form of every step, the format-1 migration against
// the converted examples, one clear error naming the step and field for each kind of bad input,
// and runs of step lists on analytic volumes (a long bone's marrow filled, classify modes,
// outlines on another source and other planes, entries on other grids, stopping after a step).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/json_file.h"
#include "atlas/core/parallel.h"
#include "schema/recipe_migration.h"
#include "segment/mask_test_support.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"
#include "segment/samples.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

namespace fs = std::filesystem;

const std::string kHash(64, 'a');
const std::string kOtherHash(64, 'b');

nlohmann::json recipeWith(const nlohmann::json& steps, const std::string& source = "ct") {
    return {{"format", "cryoatlas-recipe-2"},
            {"source", {{"name", source}, {"hash", kHash}}},
            {"steps", steps}};
}

std::string errorOf(const nlohmann::json& doc) {
    try {
        recipeFromJson(doc, "recipe r.json");
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

// ---- parsing ------------------------------------------------------------------------------

TEST(RecipeFormat2, EveryStepRoundTripsThroughItsCanonicalForm) {
    const nlohmann::json steps = nlohmann::json::parse(R"([
      {"op": "classify", "threshold": {"lo": 100, "hi": 200}},
      {"op": "classify", "mode": "union", "threshold": {"lo": 300, "hi": 400}},
      {"op": "region", "box": {"min": [1, 2, 3], "max": [10, 20, 30]}},
      {"op": "region", "box": {"min": [-5.5, 0, 1], "max": [10, 20, 30], "unit": "mm"}},
      {"op": "region", "inside": {"name": "body", "version": 2}},
      {"op": "region", "sphere": {"centre": [1, 2, 3], "radius": 4.5}},
      {"op": "region", "cylinder": {"from": [0, 0, 0], "to": [0, 0, 10], "radius": 2}},
      {"op": "close", "radius": 1.5, "unit": "mm", "element": "18"},
      {"op": "erode", "radius": 1},
      {"op": "margin", "distance": -2.5},
      {"op": "hollow", "thickness": 1, "side": "outside"},
      {"op": "fill-holes"},
      {"op": "fill-holes", "axis": "y", "connectivity": 26},
      {"op": "components", "select": "largest"},
      {"op": "components", "select": "n-largest", "count": 3, "connectivity": 6},
      {"op": "components", "select": "seeds", "seeds": [[1, 2, 3]]},
      {"op": "components", "select": "remove-seeds", "seeds": [[1.5, 2, 3]], "seedUnits": "mm"},
      {"op": "components", "select": "min-size", "minSize": 12},
      {"op": "components", "select": "min-size", "minSize": 0.5, "minSizeUnit": "mm3"},
      {"op": "smooth", "method": "median", "radius": 2},
      {"op": "smooth", "method": "gaussian", "sigma": 0.75},
      {"op": "logical", "operation": "subtract", "entry": {"name": "fat", "version": 1}},
      {"op": "edit", "mode": "add", "polygon": {"axis": "x", "slice": 4, "points": [[0, 0], [5, 0], [5, 5]]}},
      {"op": "edit", "mode": "remove", "brush": {"radius": 1.5, "points": [[1, 2, 3], [4, 5, 3]], "axis": "z"}},
      {"op": "edit", "mode": "add", "brush": {"radius": 2, "points": [[1, 2, 3]], "units": "mm"}},
      {"op": "fill-between-slices", "axis": "z"},
      {"op": "fill-between-slices", "axis": "x", "mode": "remove",
       "outlines": [{"slice": 2, "polygon": [[0, 0], [4, 0], [4, 4]]}, {"slice": 9, "polygon": [[1, 1], [3, 1], [3, 3]]}]}
    ])");
    const Recipe r = recipeFromJson(recipeWith(steps), "r");
    ASSERT_EQ(r.steps.size(), steps.size());
    EXPECT_EQ(r.readFormat, 2);
    const nlohmann::json canonical = toJson(r);
    EXPECT_EQ(toJson(recipeFromJson(canonical, "canonical")), canonical);
    // Defaults are written out, so the stored recipe says everything that decides the mask.
    EXPECT_EQ(canonical["steps"][0]["mode"], "replace");
    EXPECT_EQ(canonical["steps"][11]["connectivity"], 6);
    EXPECT_EQ(canonical["steps"][2]["box"]["unit"], "voxel");
    EXPECT_EQ(stepOp(r.steps[7]), "close");
    EXPECT_EQ(stepOp(r.steps[25]), "fill-between-slices");
    EXPECT_EQ(describeStep(r.steps[9]), "margin -2.5 mm");
    EXPECT_EQ(describeStep(r.steps[1]), "classify union: threshold [300, 400]");
    const std::vector<EntryRef> deps = recipeDependencies(r);
    ASSERT_EQ(deps.size(), 2u);
    EXPECT_EQ(deps[0], (EntryRef{"body", 2}));
    EXPECT_EQ(deps[1], (EntryRef{"fat", 1}));
}

TEST(RecipeFormat2, OutlinesOnOtherSourcesArePinned) {
    nlohmann::json doc = recipeWith(nlohmann::json::parse(R"([{"op": "classify", "ellipsoids": {"classes": [
        {"f": 3, "outlines": [{"axis": "y", "slice": 3, "polygon": [[0, 0], [4, 0], [4, 4]], "source": "full"}]}]}}])"),
                                    "rgb");
    EXPECT_NE(errorOf(doc).find("'full' is not pinned in the recipe's sources"), std::string::npos)
        << errorOf(doc);
    doc["sources"] = {{{"name", "full"}, {"hash", kOtherHash}}};
    const Recipe r = recipeFromJson(doc, "r");
    ASSERT_EQ(recipeSources(r).size(), 2u);
    EXPECT_EQ(recipeSources(r)[1].name, "full");
    const auto& outline = std::get<ClassifyStep>(r.steps[0]).classes[0].outlines[0];
    EXPECT_EQ(outline.plane, (SlicePlane{1, 3}));
    EXPECT_EQ(outline.source, "full");
    EXPECT_EQ(toJson(recipeFromJson(toJson(r), "again")), toJson(r));
}

TEST(RecipeFormat2, BadInputNamesTheStepAndTheField) {
    struct Case {
        std::string steps;  // JSON
        std::vector<std::string> mentions;
    };
    const std::string t = R"({"op": "classify", "threshold": {"lo": 1, "hi": 2}})";
    const std::vector<Case> cases = {
        {"[" + t + R"(, {"op": "explode"}])", {"[steps][1]", "op"}},
        {"[" + t + R"(, {"op": "open", "radius": -1}])", {"[steps][1]", "radius"}},
        {R"([{"op": "classify", "threshold": {"lo": 5, "hi": 2}}])", {"steps[0] (classify)", "lo"}},
        {R"([{"op": "margin", "distance": "far"}])", {"[steps][0][distance]"}},
        {R"([{"op": "smooth", "method": "gaussian"}])", {"steps[0] (smooth)", "sigma"}},
        {R"([{"op": "smooth", "method": "median", "radius": 1.5}])", {"steps[0] (smooth)", "radius"}},
        {R"([{"op": "components", "select": "n-largest"}])", {"steps[0] (components)", "count"}},
        {R"([{"op": "fill-between-slices", "axis": "z", "mode": "remove"}])",
         {"steps[0] (fill-between-slices)", "outlines"}},
        {R"([{"op": "region", "cylinder": {"from": [1, 2, 3], "to": [1, 2, 3], "radius": 1}}])",
         {"steps[0] (region)", "cylinder"}},
        {R"([{"op": "region", "box": {"min": [1.5, 0, 0], "max": [3, 3, 3]}}])", {"steps[0] (region)", "box"}},
        {R"([{"op": "hollow", "thickness": 0}])", {"[steps][0]", "thickness"}},
        {R"([{"op": "classify", "threshold": {"lo": 1, "hi": 2}, "imported": {"file": "f", "hash": ")" +
             kHash + R"(", "label": 1}}])",
         {"[steps][0]"}},
        {"[]", {"steps"}},
    };
    for (const Case& c : cases) {
        const std::string e = errorOf(recipeWith(nlohmann::json::parse(c.steps)));
        ASSERT_FALSE(e.empty()) << c.steps;
        EXPECT_EQ(e.rfind("recipe r.json: ", 0), 0u) << e;
        for (const std::string& m : c.mentions) EXPECT_NE(e.find(m), std::string::npos) << m << " in: " << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    }
    // A format-2 document carrying format-1 fields was written for the other format.
    nlohmann::json mixed = recipeWith({{{"op", "close"}, {"radius", 1}}});
    mixed["classifier"] = {{"kind", "threshold"}, {"lo", 1}, {"hi", 2}};
    EXPECT_NE(errorOf(mixed).find("'classifier' is a format-1 field"), std::string::npos)
        << errorOf(mixed);
    nlohmann::json unknown = recipeWith({{{"op", "close"}, {"radius", 1}}});
    unknown["format"] = "cryoatlas-recipe-7";
    EXPECT_NE(errorOf(unknown).find("format"), std::string::npos) << errorOf(unknown);
}

// ---- migration ----------------------------------------------------------------------------

fs::path repo() { return fs::path(CRYOATLAS_SOURCE_DIR); }

TEST(RecipeMigration, FormatOneExamplesBecomeTheConvertedExamples) {
    // tests/data/recipe-format1 keeps the phantom's example recipes as they were written in
    // format 1; examples/phantom holds them converted. Both must read as the same recipe.
    int compared = 0;
    for (const auto& f : fs::directory_iterator(repo() / "tests" / "data" / "recipe-format1")) {
        const fs::path converted = repo() / "examples" / "phantom" / f.path().filename();
        ASSERT_TRUE(fs::exists(converted)) << converted;
        const nlohmann::json old = readJsonFile(f.path(), "recipe");
        ASSERT_EQ(schema::recipeFormatOf(old), 1) << f.path();
        const Recipe a = readRecipe(f.path().string());
        const Recipe b = readRecipe(converted.string());
        EXPECT_EQ(a.readFormat, 1);
        EXPECT_EQ(b.readFormat, 2) << converted;
        EXPECT_EQ(toJson(a), toJson(b)) << f.path().filename();
        ++compared;
    }
    EXPECT_GE(compared, 16);
}

TEST(RecipeMigration, FormatOnePipelineBecomesItsSteps) {
    const nlohmann::json f1 = nlohmann::json::parse(R"({
      "format": "cryoatlas-recipe-1", "object": "o", "source": {"name": "ct", "hash": ")" + kHash + R"("},
      "classifier": {"kind": "threshold", "lo": 550, "hi": 3071},
      "region": {"inside": {"name": "body", "version": 2}},
      "morphology": [{"op": "close", "radius": 1.5, "unit": "mm", "element": "18"}],
      "components": {"select": "seeds", "connectivity": 6, "seedUnits": "mm", "seeds": [[1.5, 2, 3]]},
      "logical": [{"op": "subtract", "entry": {"name": "vessels", "version": 1}}],
      "edits": [{"z": 3, "mode": "remove", "polygon": [[0, 0], [4, 0], [4, 4]]}]})");
    const nlohmann::json f2 = schema::migrateRecipe1To2(f1);
    EXPECT_EQ(f2["format"], "cryoatlas-recipe-2");
    std::vector<std::string> ops;
    for (const auto& s : f2["steps"]) ops.push_back(s["op"]);
    EXPECT_EQ(ops, (std::vector<std::string>{"classify", "region", "close", "components", "logical", "edit"}));
    EXPECT_EQ(f2["steps"][5]["polygon"]["axis"], "z");
    EXPECT_EQ(f2["steps"][5]["polygon"]["slice"], 3);
    EXPECT_EQ(f2["steps"][4]["operation"], "subtract");
    const Recipe r = recipeFromJson(f1, "f1");
    EXPECT_EQ(toJson(r), toJson(recipeFromJson(f2, "f2")));
}

// ---- runs ---------------------------------------------------------------------------------

/// Sources and entries held in memory.
class MemoryResolver : public RecipeResolver {
public:
    std::map<std::string, AnyVolume> sources;
    std::map<std::string, Mask> entries;  // "name@version"
    const AnyVolume& source(const SourceRef& ref) override {
        auto it = sources.find(ref.name);
        if (it == sources.end()) throw NotFoundError("no source " + ref.name);
        return it->second;
    }
    Mask entryMask(const EntryRef& ref) override {
        auto it = entries.find(ref.name + "@" + std::to_string(ref.version));
        if (it == entries.end()) throw NotFoundError("no entry " + ref.name);
        return it->second;
    }
};

/// A long bone on a CT-like grid: a cortical shell (1200) around fatty marrow (-80) in soft
/// tissue (40), along z; the whole bone is the solid cylinder of radius R.
Volume<float> longBone(const Dims& d, double r, double wall) {
    Volume<float> v(d, 40.0f);
    const double cx = double(d[0] - 1) / 2, cy = double(d[1] - 1) / 2;
    for (int64_t z = 2; z < d[2] - 2; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
                const double q = std::hypot(double(x) - cx, double(y) - cy);
                if (q <= r) v(x, y, z) = q > r - wall ? 1200.0f : -80.0f;
            }
    return v;
}

Mask solidCylinder(const Dims& d, double r) {
    Mask m(d);
    const double cx = double(d[0] - 1) / 2, cy = double(d[1] - 1) / 2;
    for (int64_t z = 2; z < d[2] - 2; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x)
                if (std::hypot(double(x) - cx, double(y) - cy) <= r) m.set(x, y, z, true);
    return m;
}

TEST(RecipeRun, LongBoneThresholdThenFillHolesPerSliceIsTheWholeBone) {
    const Dims d{41, 37, 30};
    MemoryResolver res;
    res.sources["ct"] = longBone(d, 12, 2.5);
    // The cortical shell alone is a hollow tube (open at both ends, so 3-D fill-holes cannot
    // close it); per axial slice its marrow is a hole.
    const nlohmann::json steps = nlohmann::json::parse(R"([
      {"op": "classify", "threshold": {"lo": 550, "hi": 3071}},
      {"op": "components", "select": "largest", "connectivity": 6},
      {"op": "fill-holes", "axis": "z"}])");
    const Recipe r = recipeFromJson(recipeWith(steps), "bone");
    const RecipeResult out = runRecipe(r, res);
    ASSERT_EQ(out.steps.size(), 3u);
    EXPECT_LT(out.steps[1].voxels, out.steps[2].voxels);
    EXPECT_TRUE(out.mask.sameBits(solidCylinder(d, 12)));
    EXPECT_EQ(out.componentCount, 1);
    EXPECT_DOUBLE_EQ(out.steps[2].volumeMm3, double(out.steps[2].voxels));

    // 3-D fill-holes leaves the open tube as it is; a capped tube is filled.
    const Recipe threeD = recipeFromJson(
        recipeWith({steps[0], {{"op", "fill-holes"}}}), "bone");
    EXPECT_EQ(runRecipe(threeD, res).mask.count(), out.steps[0].voxels);
}

TEST(RecipeRun, ClassifyModesCombineIntervals) {
    const Dims d{16, 8, 4};
    Volume<uint16_t> v(d, 0);
    for (int64_t i = 0; i < v.size(); ++i) v.data()[i] = uint16_t(i % 100);
    MemoryResolver res;
    res.sources["ct"] = v;
    auto run = [&](const std::string& mode) {
        const Recipe r = recipeFromJson(
            recipeWith({{{"op", "classify"}, {"threshold", {{"lo", 10}, {"hi", 50}}}},
                        {{"op", "classify"}, {"mode", mode}, {"threshold", {{"lo", 40}, {"hi", 80}}}}}),
            "modes");
        return runRecipe(r, res).mask;
    };
    const Mask uni = run("union"), inter = run("intersect"), sub = run("subtract"), rep = run("replace");
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
                const int val = v(x, y, z);
                const bool a = val >= 10 && val <= 50, b = val >= 40 && val <= 80;
                EXPECT_EQ(uni.get(x, y, z), a || b);
                EXPECT_EQ(inter.get(x, y, z), a && b);
                EXPECT_EQ(sub.get(x, y, z), a && !b);
                EXPECT_EQ(rep.get(x, y, z), b);
            }
}

TEST(RecipeRun, UntilStopsAfterTheStepAndErrorsNameIt) {
    const Dims d{41, 37, 30};
    MemoryResolver res;
    res.sources["ct"] = longBone(d, 12, 2.5);
    const nlohmann::json steps = nlohmann::json::parse(R"([
      {"op": "classify", "threshold": {"lo": 550, "hi": 3071}},
      {"op": "fill-holes", "axis": "z"},
      {"op": "margin", "distance": 2}])");
    const Recipe r = recipeFromJson(recipeWith(steps), "bone");
    const RecipeResult whole = runRecipe(r, res);
    RunOptions o;
    o.until = 1;
    const RecipeResult part = runRecipe(r, res, o);
    EXPECT_EQ(part.stepsRun, 2u);
    ASSERT_EQ(part.steps.size(), 2u);
    EXPECT_EQ(part.mask.count(), whole.steps[1].voxels);
    EXPECT_EQ(part.hash, hashMask(part.mask));
    const Recipe shorter = recipeFromJson(recipeWith({steps[0], steps[1]}), "short");
    EXPECT_EQ(runRecipe(shorter, res).hash, part.hash);
    o.until = 3;
    EXPECT_THROW(runRecipe(r, res, o), InputError);

    // An entry that does not exist: the resolver's error type, with the step named.
    const Recipe missing = recipeFromJson(
        recipeWith({steps[0], nlohmann::json::parse(
                                  R"({"op": "logical", "operation": "subtract", "entry": {"name": "nope", "version": 1}})")}),
        "missing");
    try {
        runRecipe(missing, res);
        ADD_FAILURE() << "no error";
    } catch (const NotFoundError& e) {
        EXPECT_NE(std::string(e.what()).find("steps[1] (logical)"), std::string::npos) << e.what();
    }
    // A polygon edit off its slice.
    const Recipe off = recipeFromJson(
        recipeWith({steps[0], nlohmann::json::parse(R"({"op": "edit", "mode": "add", "polygon":
            {"axis": "y", "slice": 3, "points": [[100, 100], [120, 100], [120, 120]]}})")}),
        "off");
    try {
        runRecipe(off, res);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("steps[1] (edit)"), std::string::npos) << m;
        EXPECT_NE(m.find("off the slice"), std::string::npos) << m;
    }
}

TEST(RecipeRun, EntriesOnOtherGridsAreResampledThroughWorld) {
    // The recipe's source: 1 mm voxels. The entry: the same box drawn on a grid of 0.5 mm voxels
    // shifted by 2 mm, as an entry of a registered CT would lie.
    const Dims d{20, 20, 10};
    MemoryResolver res;
    Volume<uint8_t> src(d, 7);
    res.sources["ct"] = src;
    Geometry fine;
    fine.spacing = {0.5, 0.5, 0.5};
    fine.origin = {2.0, 2.0, 2.0};
    Mask other({40, 40, 20}, fine);
    for (int64_t z = 0; z < 20; ++z)
        for (int64_t y = 0; y < 40; ++y)
            for (int64_t x = 0; x < 40; ++x)  // world x in [4, 8] mm: fine index 4..12
                if (x >= 4 && x <= 12 && y >= 4 && y <= 12 && z >= 4 && z <= 12) other.set(x, y, z, true);
    res.entries["bone@3"] = other;
    const Recipe r = recipeFromJson(
        recipeWith({{{"op", "classify"}, {"threshold", {{"lo", 0}, {"hi", 255}}}},
                    {{"op", "logical"}, {"operation", "intersect"}, {"entry", {{"name", "bone"}, {"version", 3}}}}}),
        "resample");
    const RecipeResult out = runRecipe(r, res);
    EXPECT_NE(out.steps[1].note.find("resampled"), std::string::npos) << out.steps[1].note;
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
                const bool in = x >= 4 && x <= 8 && y >= 4 && y <= 8 && z >= 4 && z <= 8;
                EXPECT_EQ(out.mask.get(x, y, z), in) << x << "," << y << "," << z;
            }
}

Volume<Rgb8> twoColourVolume(const Dims& d, int64_t split, const Geometry& g = {}) {
    Volume<Rgb8> v(d, Rgb8{200, 180, 60}, g);  // "fat"
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < split; ++x)
                v(x, y, z) = Rgb8{uint8_t(120 + (x + y + z) % 7), 30, 40};  // "muscle"
    return v;
}

TEST(RecipeRun, OutlinesOnAnyPlaneAndOnAnotherSource) {
    const Dims d{24, 20, 16};
    MemoryResolver res;
    res.sources["rgb"] = twoColourVolume(d, 10);
    // The same specimen at twice the resolution: the outline samples its voxels.
    Geometry half;
    half.spacing = {0.5, 0.5, 0.5};
    res.sources["full"] = twoColourVolume({48, 40, 32}, 20, half);
    auto recipe = [&](const nlohmann::json& outline, bool other) {
        nlohmann::json doc = recipeWith(
            {{{"op", "classify"},
              {"ellipsoids", {{"classes", {{{"f", 3}, {"outlines", {outline}}}}}}}}},
            "rgb");
        if (other) doc["sources"] = {{{"name", "full"}, {"hash", kOtherHash}}};
        return recipeFromJson(doc, "outline");
    };
    const nlohmann::json onZ = {{"axis", "z"}, {"slice", 5}, {"polygon", {{1, 1}, {8, 1}, {8, 8}, {1, 8}}}};
    const nlohmann::json onX = {{"axis", "x"}, {"slice", 4}, {"polygon", {{1, 1}, {12, 1}, {12, 12}, {1, 12}}}};
    nlohmann::json onFull = {{"axis", "y"}, {"slice", 10}, {"polygon", {{2, 2}, {16, 2}, {16, 24}, {2, 24}}}, {"source", "full"}};
    const RecipeResult z = runRecipe(recipe(onZ, false), res);
    const RecipeResult x = runRecipe(recipe(onX, false), res);
    const RecipeResult full = runRecipe(recipe(onFull, true), res);
    for (const RecipeResult* r : {&z, &x, &full}) {
        // The muscle-coloured half (x < 10) and nothing of the rest.
        EXPECT_EQ(r->mask.count(), 10 * d[1] * d[2]);
        EXPECT_TRUE(r->mask.get(0, 0, 0));
        EXPECT_FALSE(r->mask.get(10, 0, 0));
    }
    ASSERT_EQ(full.fits.size(), 1u);
    // u = x in [2, 16), v = z in [2, 24): 14 x 22 voxel centres of the fine grid.
    EXPECT_EQ(full.fits[0].fits[0].keptCount + full.fits[0].fits[0].rejectedCount, 14 * 22);
    // An outline on a source that holds no colour is refused, naming the outline.
    res.sources["full"] = Volume<uint8_t>({48, 40, 32}, 1);
    try {
        runRecipe(recipe(onFull, true), res);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("outlines[0]"), std::string::npos) << e.what();
    }
}

TEST(RecipeRun, EveryOperationIsIndependentOfThreads) {
    const Dims d{70, 45, 33};
    MemoryResolver res;
    res.sources["ct"] = longBone(d, 14, 3);
    Mask entry(d);
    test::paintSphere(entry, {30, 20, 16}, 9);
    res.entries["e@1"] = entry;
    const nlohmann::json steps = nlohmann::json::parse(R"([
      {"op": "classify", "threshold": {"lo": 550, "hi": 3071}},
      {"op": "classify", "mode": "union", "threshold": {"lo": -100, "hi": -50}},
      {"op": "region", "sphere": {"centre": [35, 22, 16], "radius": 30}},
      {"op": "close", "radius": 1},
      {"op": "margin", "distance": 1.5},
      {"op": "margin", "distance": -1},
      {"op": "fill-holes"},
      {"op": "fill-holes", "axis": "x"},
      {"op": "components", "select": "n-largest", "count": 2},
      {"op": "smooth", "method": "median", "radius": 1},
      {"op": "smooth", "method": "gaussian", "sigma": 1.2},
      {"op": "hollow", "thickness": 2, "side": "centred"},
      {"op": "logical", "operation": "union", "entry": {"name": "e", "version": 1}},
      {"op": "edit", "mode": "remove", "polygon": {"axis": "y", "slice": 20, "points": [[0, 0], [30, 0], [30, 20]]}},
      {"op": "edit", "mode": "add", "brush": {"radius": 3, "points": [[5, 5, 5], [20, 30, 25]]}},
      {"op": "fill-between-slices", "axis": "z", "outlines": [
        {"slice": 3, "polygon": [[50, 5], [65, 5], [65, 20], [50, 20]]},
        {"slice": 20, "polygon": [[55, 10], [60, 10], [60, 15]]}]}])");
    const Recipe r = recipeFromJson(recipeWith(steps), "all");
    std::string one, two;
    {
        ThreadLimit limit(1);
        one = runRecipe(r, res).hash;
    }
    {
        ThreadLimit limit(2);
        two = runRecipe(r, res).hash;
    }
    RunOptions inline1;
    inline1.threaded = false;
    const RecipeResult serial = runRecipe(r, res, inline1);
    EXPECT_EQ(one, two);
    EXPECT_EQ(one, serial.hash);
    EXPECT_EQ(serial.steps.size(), steps.size());
    EXPECT_GT(serial.mask.count(), 0);
}

}  // namespace
