// The shipped recipes in examples/phantom/ against the phantom's exact ground truth: each must
// recover its object with Dice >= 0.95 (objects thicker than 5 voxels; thin ones are reported),
// and running a recipe must give the same mask bit for bit with 1 or 2 threads and on every run.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "ingest/phantom.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

/// Serves the phantom's RGB volume as source "rgb" (with its content hash checked).
class PhantomResolver : public segment::RecipeResolver {
public:
    explicit PhantomResolver(const ingest::Phantom& p)
        : mRgb(p.rgb), mHash(hashVolume(mRgb)) {}
    const AnyVolume& source(const segment::SourceRef& ref) override {
        if (ref.name != "rgb") throw NotFoundError("no source " + ref.name);
        if (ref.hash != mHash) throw InputError("phantom hash differs from the recipe's: " + mHash);
        return mRgb;
    }
    Mask entryMask(const segment::EntryRef& ref) override {
        throw NotFoundError("no entry " + ref.name);
    }
    const std::string& hash() const { return mHash; }

private:
    AnyVolume mRgb;
    std::string mHash;
};

const ingest::Phantom& phantom() {
    static const ingest::Phantom p = ingest::makePhantom(ingest::PhantomOptions{});
    return p;
}

struct Overlap {
    int64_t inter = 0, a = 0, b = 0;
    double dice() const { return a + b ? 2.0 * double(inter) / double(a + b) : 1.0; }
};

Overlap overlap(const Mask& m, const Volume<uint8_t>& labels, int label) {
    int64_t inter = 0, a = 0, b = 0;
    for (int64_t z = 0; z < labels.dim(2); ++z)
        for (int64_t y = 0; y < labels.dim(1); ++y)
            for (int64_t x = 0; x < labels.dim(0); ++x) {
                const bool in = m.get(x, y, z), truth = labels(x, y, z) == label;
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

TEST(PhantomRecipes, RecoverEveryObjectWithDiceAtLeast095) {
    const ingest::Phantom& p = phantom();
    PhantomResolver resolver(p);
    std::map<std::string, int> labelOf;
    std::map<std::string, bool> thin;
    for (const auto& o : p.description["objects"]) {
        labelOf[o["name"].get<std::string>()] = o["label"].get<int>();
        thin[o["name"].get<std::string>()] = o.value("thin", false);
    }
    const auto files = recipes();
    ASSERT_GE(files.size(), 10u);
    for (const auto& f : files) {
        const segment::Recipe r = segment::readRecipe(f.string());
        ASSERT_TRUE(labelOf.count(r.object)) << f << " names no phantom object";
        const segment::RecipeResult res = segment::runRecipe(r, resolver);
        const Overlap o = overlap(res.mask, p.labels, labelOf[r.object]);
        const double d = o.dice();
        std::printf("  %-22s Dice %.4f  (%lld voxels, truth %lld, missed %lld, extra %lld; %lld "
                    "components before the choice)%s\n",
                    r.object.c_str(), d, static_cast<long long>(o.a), static_cast<long long>(o.b),
                    static_cast<long long>(o.b - o.inter), static_cast<long long>(o.a - o.inter),
                    static_cast<long long>(res.componentCount), thin[r.object] ? "  [thin]" : "");
        if (!thin[r.object]) {
            EXPECT_GE(d, 0.95) << r.object;  // thin ones are reported only
        }
    }
}

TEST(PhantomRecipes, RunsAreBitIdenticalAcrossThreadsAndRuns) {
    const ingest::Phantom& p = phantom();
    PhantomResolver resolver(p);
    for (const char* name : {"muscle_back_left", "kidney_left", "skin"}) {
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
