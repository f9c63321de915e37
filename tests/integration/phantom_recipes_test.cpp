// The shipped recipes in examples/phantom/ against the phantom's exact ground truth: each must
// recover its object with Dice >= 0.95 (objects thicker than 5 voxels; thin ones are reported;
// 0.99 for the threshold recipes on the CT), and running a recipe must give the same mask bit for
// bit with 1 or 2 threads and on every run.
// Recipes on the RGB source compare with labels.nrrd; recipes on the CT compare with the label of
// the object that owns each CT voxel centre (the painting order, evaluated on the analytic shapes
// at the centre mapped to RGB world), which is the exact ground truth on the CT's own grid.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "ingest/phantom.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"
#include "support/phantom_sources.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

const ingest::Phantom& phantom() {
    static const ingest::Phantom p = ingest::makePhantom(ingest::PhantomOptions{});
    return p;
}

struct Overlap {
    int64_t inter = 0, a = 0, b = 0;
    double dice() const { return a + b ? 2.0 * double(inter) / double(a + b) : 1.0; }
};

/// The phantom's labels on the CT grid: the owner of each CT voxel centre, with the centre taken
/// to RGB world by phantom.json's rgbWorldFromCtScanner.
Volume<uint8_t> ctLabels(const ingest::Phantom& p) {
    const std::vector<ingest::PhantomObject> objects =
        ingest::phantomObjects(p.description["seed"].get<uint64_t>());
    const auto& t = p.description["ct"]["rgbWorldFromCtScanner"];
    glm::dmat4 rgbWorldFromCt(1.0);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) rgbWorldFromCt[c][r] = t[r][c].get<double>();  // column-major
    const glm::dmat4 rgbWorldFromVoxel = rgbWorldFromCt * p.ct.geometry().worldFromVoxel();
    Volume<uint8_t> labels(p.ct.dims(), 0, p.ct.geometry());
    for (int64_t z = 0; z < labels.dim(2); ++z)
        for (int64_t y = 0; y < labels.dim(1); ++y)
            for (int64_t x = 0; x < labels.dim(0); ++x) {
                const glm::dvec4 w = rgbWorldFromVoxel * glm::dvec4(double(x), double(y), double(z), 1.0);
                labels(x, y, z) = uint8_t(ingest::labelAt(objects, glm::dvec3(w)));
            }
    return labels;
}

/// Overlap of the mask with the voxels whose label is one of `truthLabels`.
Overlap overlap(const Mask& m, const Volume<uint8_t>& labels, const std::set<int>& truthLabels) {
    int64_t inter = 0, a = 0, b = 0;
    for (int64_t z = 0; z < labels.dim(2); ++z)
        for (int64_t y = 0; y < labels.dim(1); ++y)
            for (int64_t x = 0; x < labels.dim(0); ++x) {
                const bool in = m.get(x, y, z), truth = truthLabels.count(labels(x, y, z)) > 0;
                a += in;
                b += truth;
                inter += in && truth;
            }
    return {inter, a, b};
}

std::vector<fs::path> recipes() {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom"))
        if (e.path().string().ends_with(".recipe.json")) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

/// Recipe objects that are a union of phantom objects (the CT sees the whole vertebra as one
/// bone: its cortical shell and the marrow inside it).
const std::map<std::string, std::vector<std::string>>& unionObjects() {
    static const std::map<std::string, std::vector<std::string>> unions = {
        {"vertebra_ct", {"vertebra", "vertebra_marrow"}},
    };
    return unions;
}

TEST(PhantomRecipes, RecoverEveryObjectWithDiceAtLeast095) {
    const ingest::Phantom& p = phantom();
    test::Sources resolver = test::phantomSources(p);
    const Volume<uint8_t> labelsOnCt = ctLabels(p);
    std::map<std::string, int> labelOf;
    std::map<std::string, bool> thin;
    for (const auto& o : p.description["objects"]) {
        labelOf[o["name"].get<std::string>()] = o["label"].get<int>();
        thin[o["name"].get<std::string>()] = o.value("thin", false);
    }
    const auto files = recipes();
    ASSERT_GE(files.size(), 16u);
    int ctRecipes = 0;
    for (const auto& f : files) {
        const segment::Recipe r = segment::readRecipe(f.string());
        std::set<int> truthLabels;
        if (labelOf.count(r.object)) truthLabels.insert(labelOf[r.object]);
        if (unionObjects().count(r.object))
            for (const std::string& part : unionObjects().at(r.object)) {
                ASSERT_TRUE(labelOf.count(part)) << part;
                truthLabels.insert(labelOf[part]);
            }
        ASSERT_FALSE(truthLabels.empty()) << f << " names no phantom object";
        ASSERT_TRUE(r.source.name == "rgb" || r.source.name == "ct") << f;
        const bool onCt = r.source.name == "ct";
        ctRecipes += onCt;
        const segment::RecipeResult res = segment::runRecipe(r, resolver);
        const Overlap o = overlap(res.mask, onCt ? labelsOnCt : p.labels, truthLabels);
        const double d = o.dice();
        std::printf("  %-22s Dice %.4f  (%lld voxels, truth %lld, missed %lld, extra %lld; %lld "
                    "components before the choice)%s\n",
                    r.object.c_str(), d, static_cast<long long>(o.a), static_cast<long long>(o.b),
                    static_cast<long long>(o.b - o.inter), static_cast<long long>(o.a - o.inter),
                    static_cast<long long>(res.componentCount), thin[r.object] ? "  [thin]" : "");
        // A threshold between bone and fat on the CT (noise 8 HU against a 1300 HU step) misses
        // only partial-volume voxels, so its goal is tighter than the colour classes'.
        if (onCt) {
            EXPECT_GE(d, 0.99) << r.object;
        } else if (!thin[r.object]) {
            EXPECT_GE(d, 0.95) << r.object;  // thin ones are reported only
        } else if (!segment::recipeDependencies(r).empty()) {
            // The skin's colour overlaps fat's: subtracting the fat entry is what lifts it from
            // 0.30 (colour and largest component alone) to 0.68.
            EXPECT_GE(d, 0.65) << r.object;
        }
    }
    EXPECT_GE(ctRecipes, 1) << "no recipe on the CT";
}

TEST(PhantomRecipes, ConvertedExamplesGiveTheMasksOfFormatOne) {
    // The mask hashes the format-1 pipeline gave each example recipe (the demo's atlas as
    // committed before recipes became step lists). The examples are format 2 now; each step list
    // must compute exactly what the fixed pipeline did, and tests/data/recipe-format1 (the same
    // recipes in format 1, migrated on load) too.
    const std::map<std::string, std::string> formatOne = {
        {"aorta", "3342d6858032ab43d276e609c08530f87b7cf96b7c97c88f5f61ea7dac0abab5"},
        {"fat", "88aa8982f823723e109b5ba70f707de81cc113ff8f6bb0091762f2a3824c2e77"},
        {"heart", "81c5b34f2030a01ed07841f03685e4c3741f8a03e09bdb090eb025f789e409db"},
        {"heart_ventricle", "a5c11d28319e71281e63161872b0c520e88c752eda0be0248c5f8d10fd17d10d"},
        {"kidney_left", "8f75951c170465ec83fd7834377674844220c36963e7dcbd4d9722aedf4e276b"},
        {"kidney_left_medulla", "b10ff68e2bd359c41b5b9fe7202b7bd51d512451793916e47fbfa236bf38b660"},
        {"kidney_right", "f87ce7f4a93408d4a54d01d317feefa44e70de2e823f5794382838b8e49ef041"},
        {"liver", "2c2d6ad01f4ff4a63180ed2905c13923c516eeffc8b52e76f0a8efdf152a5d98"},
        {"muscle_back_left", "f78fa874d69e2ff9c024aa98017c5f281a0e93441cd2c5cd712a2f7c65a5d517"},
        {"muscle_back_right", "10be81073740426dac89cceb85940d9ca4d869106934de942f589ad65cf65844"},
        {"skin", "d0a6d048d22091e010076d7fa35ed1d6c96216d8eb7a2b456556daa4238ccb0d"},
        {"stomach", "b3ad1c51e488c25c9ea015c78528a48e2cea92c8492ef6b1ca9892ff0abb3cde"},
        {"stomach_contents", "156a935e92c917cb8b33d5c0f90a85da9dc62aaf3e5e71031177938331b72c01"},
        {"vertebra", "650a5a3c6b1d560c102d2c9d559d0132e8af11a3bc828aed1f1799687cee91ff"},
        {"vertebra_ct", "c52d51edf6e77775d72087d1dd56f6b59161a3e5d71a0ea68e1f60928c19c462"},
        {"vertebra_marrow", "c04d2da83cdb2e4aa3992cad424806c4632fe8e0070f2d7181d08c76d04a42b4"},
    };
    const ingest::Phantom& p = phantom();
    test::Sources resolver = test::phantomSources(p);
    const fs::path old = fs::path(CRYOATLAS_SOURCE_DIR) / "tests" / "data" / "recipe-format1";
    int checked = 0;
    for (const auto& f : recipes()) {
        const segment::Recipe r = segment::readRecipe(f.string());
        ASSERT_EQ(r.readFormat, 2) << f;
        ASSERT_TRUE(formatOne.count(r.object)) << r.object;
        EXPECT_EQ(segment::runRecipe(r, resolver).hash, formatOne.at(r.object)) << r.object;
        const fs::path f1 = old / f.filename();
        ASSERT_TRUE(fs::exists(f1)) << f1;
        const segment::Recipe r1 = segment::readRecipe(f1.string());
        ASSERT_EQ(r1.readFormat, 1);
        EXPECT_EQ(segment::runRecipe(r1, resolver).hash, formatOne.at(r.object)) << f1;
        ++checked;
    }
    EXPECT_EQ(checked, int(formatOne.size()));
}

TEST(PhantomRecipes, RunsAreBitIdenticalAcrossThreadsAndRuns) {
    const ingest::Phantom& p = phantom();
    test::Sources resolver = test::phantomSources(p);
    for (const char* name : {"muscle_back_left", "kidney_left", "skin", "vertebra_ct"}) {
        const auto path = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" /
                          (std::string(name) + ".recipe.json");
        const segment::Recipe r = segment::readRecipe(path.string());
        std::string one, two, again;
        {
            ThreadLimit limit(1);
            one = segment::runRecipe(r, resolver).hash;
        }
        {
            ThreadLimit limit(2);
            two = segment::runRecipe(r, resolver).hash;
            again = segment::runRecipe(r, resolver).hash;
        }
        EXPECT_EQ(one, two) << name;
        EXPECT_EQ(two, again) << name;
    }
}

}  // namespace
}  // namespace cryoatlas
