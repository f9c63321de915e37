// The LBL Whole Frog walkthrough on ../shared/data/frog (skips without it). The colour photos are
// ingested with 15.png (a second shot of 16.png's section) skipped, so colour slice k and mask
// slice k show the same section. The lab's label volume (the mask frame, 500x470) is registered
// to the colour photos by one 2-D similarity per zoom segment from examples/frog/landmarks.json,
// resampled onto the colour grid by nearest neighbour, and every organ recipe of examples/frog/
// is scored against it with Dice on the colour grid. The CLI half runs the same walkthrough as a
// curator would (init, ingest, commit, render) and checks that it gives the same masks.
//
// Beside the four organ recipes (the "before"), eyes_outlined.recipe.json segments the eyes from
// outlines drawn on the photos and filled between slices (the "after", scored against the same
// labels), and the liver and the lung are tried with their neighbours' committed entries
// subtracted (logical steps on entries at version 1), which the README reports as not helping.
//
// CRYOATLAS_FROG_OUT=DIR also writes, per organ, overlays of the recipe's mask (green) and the
// registered reference (magenta outline) on a few colour slices, for looking at.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/image_file.h"
#include "ingest/slice_stack.h"
#include "ingest/volume_file.h"
#include "ingest/zoom_segments.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"
#include "support/figures.h"
#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

/// The colour spacing: 0.25 mm between photos (one every 5 sections of 50 um), and in-plane the
/// label volume's own 1 : 1 : 1.5 voxel aspect, so 0.25 / 1.5 mm per pixel (to 4 digits).
constexpr double kPixelMm = 0.1667, kSliceMm = 0.25;
constexpr const char* kSpacing = "0.1667,0.1667,0.25";

/// Each organ recipe, the LBL labels (frogtissue.mhd) that make up the same organ, and the Dice
/// bar its recipe must keep (a little under what it reaches, so that a broken registration or
/// recipe fails).
struct Organ {
    std::string name;
    std::set<uint8_t> labels;
    double minDice;
};
const std::vector<Organ> kOrgans = {
    {"liver", {10}, 0.55},
    {"eyes", {4, 5}, 0.62},  // eye_retina and eye_white: the dark ring and the white lens
    {"heart", {6}, 0.56},
    {"lung", {11}, 0.55},
};

/// Recipes that redo an organ of kOrgans another way, each scored against that organ's labels
/// with its own bar (it reaches 0.869).
struct Improved {
    std::string recipe;  ///< examples/frog/<recipe>.recipe.json
    std::string organ;   ///< the organ of kOrgans it redoes
    std::set<uint8_t> labels;
    double minDice;
};
const std::vector<Improved> kImproved = {
    {"eyes_outlined", "eyes", {4, 5}, 0.84},
};

/// Steps tried at the end of the colour recipes, measured and reported but not held to a bar:
/// subtracting committed neighbours does not help, since the organs share one dark red and each
/// neighbour's recipe takes as much of the organ as the organ's recipe takes of the neighbour
/// (liver 0.600 -> 0.532); filling the eyes per slice gains a little (the lens inside the ring).
segment::RecipeStep subtractStep(const std::string& entry) {
    segment::LogicalStep step;
    step.op = segment::LogicalOp::Subtract;
    step.entry = {entry, 1};
    return step;
}
segment::RecipeStep fillHolesPerZSlice() {
    segment::FillHolesStep step;
    step.axis = 2;
    return step;
}
struct Variant {
    std::string figure;  ///< dice_<figure>
    std::string organ;   ///< the recipe of kOrgans it extends (entries: kOrgans at version 1)
    std::set<uint8_t> labels;
    std::vector<segment::RecipeStep> extra;
};
const std::vector<Variant>& variants() {
    static const std::vector<Variant> v = {
        {"liver_minus_heart_lung", "liver", {10}, {subtractStep("heart"), subtractStep("lung")}},
        {"liver_minus_heart", "liver", {10}, {subtractStep("heart")}},
        {"lung_minus_liver", "lung", {11}, {subtractStep("liver")}},
        {"eyes_fill_holes_z", "eyes", {4, 5}, {fillHolesPerZSlice()}},
    };
    return v;
}

fs::path exampleDir() { return fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "frog"; }

/// Serves the colour stack as source "colour" (hash-checked), and as entries at version 1 the
/// masks of the organ recipes run so far (what committing them in this order would hold).
class FrogResolver : public segment::RecipeResolver {
public:
    explicit FrogResolver(const AnyVolume& colour) : mColour(colour), mHash(hashVolume(colour)) {}
    const AnyVolume& source(const segment::SourceRef& ref) override {
        if (ref.name != "colour") throw NotFoundError("no source " + ref.name);
        if (ref.hash != mHash)
            throw InputError("the frog colour stack's hash differs from the recipe's: " + mHash);
        return mColour;
    }
    Mask entryMask(const segment::EntryRef& ref) override {
        const auto it = mEntries.find(ref.name);
        if (it == mEntries.end() || ref.version != 1)
            throw NotFoundError("no frog entry " + ref.name + "@" + std::to_string(ref.version));
        return it->second;
    }
    void addEntry(const std::string& name, const Mask& mask) { mEntries[name] = mask; }

private:
    const AnyVolume& mColour;
    std::string mHash;
    std::map<std::string, Mask> mEntries;
};

/// Dice of `mask` against the reference voxels whose label is in `labels`; also the two counts.
struct DiceCount {
    int64_t mask = 0, reference = 0, both = 0;
    double dice() const {
        return mask + reference ? 2.0 * double(both) / double(mask + reference) : 1.0;
    }
};
DiceCount countDice(const Mask& mask, const Volume<uint8_t>& ref, const std::set<uint8_t>& labels) {
    DiceCount c;
    for (int64_t z = 0; z < ref.dim(2); ++z)
        for (int64_t y = 0; y < ref.dim(1); ++y)
            for (int64_t x = 0; x < ref.dim(0); ++x) {
                const bool inRef = labels.count(ref(x, y, z)) != 0, inMask = mask.get(x, y, z);
                c.mask += inMask;
                c.reference += inRef;
                c.both += inMask && inRef;
            }
    return c;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Writes slice z of the colour stack with `mask` tinted green and the reference's outline
/// (reference pixels with a non-reference 4-neighbour) in magenta.
void writeOverlay(const Volume<Rgb8>& colour, const Mask& mask, const Volume<uint8_t>& reference,
                  int64_t z, const fs::path& file) {
    const int64_t w = colour.dim(0), h = colour.dim(1);
    std::vector<uint8_t> px(size_t(w * h * 3));
    for (int64_t y = 0; y < h; ++y)
        for (int64_t x = 0; x < w; ++x) {
            const Rgb8 c = colour(x, y, z);
            uint8_t* p = &px[size_t((y * w + x) * 3)];
            p[0] = c.r;
            p[1] = c.g;
            p[2] = c.b;
            if (mask.get(x, y, z)) {
                p[0] = uint8_t(p[0] / 2);
                p[1] = uint8_t(p[1] / 2 + 127);
                p[2] = uint8_t(p[2] / 2);
            }
            const bool in = reference(x, y, z) != 0;
            const bool edge = in && (x == 0 || y == 0 || x == w - 1 || y == h - 1 ||
                                     !reference(x - 1, y, z) || !reference(x + 1, y, z) ||
                                     !reference(x, y - 1, z) || !reference(x, y + 1, z));
            if (edge) {
                p[0] = 255;
                p[1] = 0;
                p[2] = 255;
            }
        }
    writeImageFile(file, int(w), int(h), 3, 8, px.data());
}

/// What every test of this suite needs, loaded once: the colour stack as ingested, the label
/// volume, the fitted zoom segments and the labels resampled onto the colour grid.
struct FrogData {
    AnyVolume colour;
    std::vector<ingest::ZoomSegment> segments;
    std::vector<ingest::SegmentSimilarity> fits;
    Volume<uint8_t> reference;  ///< LBL labels on the colour grid
    double readSeconds = 0, resampleSeconds = 0;
};

const FrogData& frogData(const fs::path& dataDir) {
    static const FrogData data = [&] {
        FrogData d;
        const auto t0 = std::chrono::steady_clock::now();
        d.colour = ingest::readSliceStack(
            ingest::listSliceFiles({(dataDir / "color").string()}, {"15.png"}));
        Geometry& g = std::get<Volume<Rgb8>>(d.colour).geometry();
        g.spacing = glm::dvec3(kPixelMm, kPixelMm, kSliceMm);
        d.readSeconds = secondsSince(t0);
        d.segments = ingest::readZoomSegmentFile(exampleDir() / "landmarks.json");
        for (const auto& s : d.segments) d.fits.push_back(ingest::fitZoomSegment(s));
        const auto t1 = std::chrono::steady_clock::now();
        const AnyVolume labels = ingest::readVolumeFile(dataDir / "labels" / "frogtissue.mhd");
        d.reference = ingest::resampleZoomSegments(std::get<Volume<uint8_t>>(labels), d.fits,
                                                   dimsOf(d.colour), g);
        d.resampleSeconds = secondsSince(t1);
        return d;
    }();
    return data;
}

TEST(FrogWalkthrough, RegistrationAndDicePerOrgan) {
    CRYOATLAS_REQUIRE_REAL_DATA("frog");
    const FrogData& d = frogData(dataDir);
    ASSERT_EQ(dimsOf(d.colour), (Dims{640, 482, 136}));
    nlohmann::json figures;

    // The zoom segments must tile the whole stack.
    ASSERT_EQ(d.fits.size(), 3u);
    EXPECT_EQ(d.fits.front().firstSlice, 0);
    EXPECT_EQ(d.fits.back().lastSlice, 135);
    for (size_t i = 1; i < d.fits.size(); ++i)
        EXPECT_EQ(d.fits[i].firstSlice, d.fits[i - 1].lastSlice + 1);

    std::printf(
        "\nzoom segment   slices    scale  rot deg   shift px          pairs  RMS px  RMS mm\n");
    for (size_t s = 0; s < d.fits.size(); ++s) {
        const auto& f = d.fits[s];
        std::printf("%-12s %4lld-%-4lld  %6.4f  %7.3f  (%7.2f, %6.2f)  %5zu  %6.2f  %6.3f\n",
                    f.name.c_str(), (long long)f.firstSlice, (long long)f.lastSlice, f.scale,
                    f.rotationDeg, f.translation.x, f.translation.y, f.residualsPx.size(), f.rmsPx,
                    f.rmsPx * kPixelMm);
        for (size_t i = 0; i < f.residualsPx.size(); ++i)
            std::printf("    %-18s slice %3lld  residual %5.2f px  %5.3f mm\n",
                        d.segments[s].pairs[i].name.c_str(),
                        (long long)d.segments[s].pairs[i].slice, f.residualsPx[i],
                        f.residualsPx[i] * kPixelMm);
        const std::string key = f.name;  // zoom-1 ...
        figures["registration_rms_px_" + key.substr(5)] = f.rmsPx;
        figures["registration_rms_mm_" + key.substr(5)] = f.rmsPx * kPixelMm;
        figures["registration_scale_" + key.substr(5)] = f.scale;
        EXPECT_LT(f.rmsPx, 3.0) << f.name;
    }

    FrogResolver resolver(d.colour);
    const fs::path overlays = [] {
        const char* env = std::getenv("CRYOATLAS_FROG_OUT");
        return env && *env ? fs::path(env) : fs::path();
    }();
    std::map<int, double> meanShifted;  // mean Dice over the organs per slice offset
    std::printf("\norgan        labels  voxels (recipe)  voxels (LBL)    Dice   bar   seconds\n");
    for (const Organ& organ : kOrgans) {
        const auto t0 = std::chrono::steady_clock::now();
        const segment::Recipe recipe =
            segment::readRecipe((exampleDir() / (organ.name + ".recipe.json")).string());
        const segment::RecipeResult r = segment::runRecipe(recipe, resolver);
        const double seconds = secondsSince(t0);
        resolver.addEntry(organ.name, r.mask);
        int64_t inter = 0, a = 0, b = 0;
        const Volume<uint8_t>& ref = d.reference;
        Volume<uint8_t> refOrgan(ref.dims(), 0);
        for (int64_t z = 0; z < ref.dim(2); ++z)
            for (int64_t y = 0; y < ref.dim(1); ++y)
                for (int64_t x = 0; x < ref.dim(0); ++x) {
                    const bool inRef = organ.labels.count(ref(x, y, z)) != 0;
                    const bool inMask = r.mask.get(x, y, z);
                    refOrgan(x, y, z) = inRef;
                    a += inMask;
                    b += inRef;
                    inter += inMask && inRef;
                }
        const double dice = a + b ? 2.0 * double(inter) / double(a + b) : 1.0;
        // The slice correspondence: the recipe's slice z against the reference's slice z + o.
        std::map<int, double> shifted;
        for (int o = -2; o <= 2; ++o) {
            int64_t in = 0, rb = 0;  // rb: the reference voxels that the shift keeps
            for (int64_t z = 0; z < ref.dim(2); ++z) {
                const int64_t zr = z + o;
                if (zr < 0 || zr >= ref.dim(2)) continue;
                for (int64_t y = 0; y < ref.dim(1); ++y)
                    for (int64_t x = 0; x < ref.dim(0); ++x) {
                        const bool inRef = refOrgan(x, y, zr) != 0;
                        rb += inRef;
                        in += inRef && r.mask.get(x, y, z);
                    }
            }
            shifted[o] = 2.0 * double(in) / double(a + rb);
        }
        std::string labelText;
        for (uint8_t l : organ.labels)
            labelText += (labelText.empty() ? "" : ",") + std::to_string(l);
        std::printf("%-12s %-6s  %15lld  %12lld  %6.3f  %4.2f  %7.2f\n", organ.name.c_str(),
                    labelText.c_str(), (long long)a, (long long)b, dice, organ.minDice, seconds);
        std::printf("%-12s Dice with the reference %+d..%+d slices off:", "", -2, 2);
        for (const auto& [o, v] : shifted) {
            std::printf(" %+d: %.3f", o, v);
            meanShifted[o] += v / double(kOrgans.size());
        }
        std::printf("\n");
        figures["dice_" + organ.name] = dice;
        EXPECT_GE(dice, organ.minDice) << organ.name;
        if (!overlays.empty()) {
            fs::create_directories(overlays);
            int64_t z0 = ref.dim(2), z1 = -1;
            for (int64_t z = 0; z < ref.dim(2); ++z)
                for (int64_t i = 0; i < ref.strideZ(); ++i)
                    if (refOrgan.slice(z)[i]) {
                        z0 = std::min(z0, z);
                        z1 = std::max(z1, z);
                        break;
                    }
            if (z1 >= 0)
                for (int q = 1; q <= 3; ++q) {
                    const int64_t z = z0 + (z1 - z0) * q / 4;
                    writeOverlay(std::get<Volume<Rgb8>>(d.colour), r.mask, refOrgan, z,
                                 overlays / (organ.name + "_z" + std::to_string(z) + ".png"));
                }
        }
    }
    // The "after": recipes that redo an organ, scored against the same labels.
    std::printf("\nredone       organ   voxels (recipe)  voxels (LBL)    Dice   bar   seconds\n");
    for (const Improved& imp : kImproved) {
        const auto t0 = std::chrono::steady_clock::now();
        const segment::RecipeResult r = segment::runRecipe(
            segment::readRecipe((exampleDir() / (imp.recipe + ".recipe.json")).string()), resolver);
        const double seconds = secondsSince(t0);
        const DiceCount c = countDice(r.mask, d.reference, imp.labels);
        std::printf("%-14s %-6s %15lld  %12lld  %6.3f  %4.2f  %7.2f  (was %.3f)\n",
                    imp.recipe.c_str(), imp.organ.c_str(), (long long)c.mask,
                    (long long)c.reference, c.dice(), imp.minDice, seconds,
                    figures["dice_" + imp.organ].get<double>());
        figures["dice_" + imp.recipe] = c.dice();
        EXPECT_GE(c.dice(), imp.minDice) << imp.recipe;
        if (!overlays.empty()) {
            Volume<uint8_t> refOrgan(d.reference.dims(), 0);
            int64_t z0 = refOrgan.dim(2), z1 = -1;
            for (int64_t z = 0; z < refOrgan.dim(2); ++z)
                for (int64_t y = 0; y < refOrgan.dim(1); ++y)
                    for (int64_t x = 0; x < refOrgan.dim(0); ++x)
                        if (imp.labels.count(d.reference(x, y, z))) {
                            refOrgan(x, y, z) = 1;
                            z0 = std::min(z0, z);
                            z1 = std::max(z1, z);
                        }
            for (int q = 1; q <= 3 && z1 >= 0; ++q) {
                const int64_t z = z0 + (z1 - z0) * q / 4;
                writeOverlay(std::get<Volume<Rgb8>>(d.colour), r.mask, refOrgan, z,
                             overlays / (imp.recipe + "_z" + std::to_string(z) + ".png"));
            }
        }
    }
    // Steps tried on the colour recipes: measured, not held to a bar.
    for (const Variant& var : variants()) {
        segment::Recipe recipe =
            segment::readRecipe((exampleDir() / (var.organ + ".recipe.json")).string());
        recipe.steps.insert(recipe.steps.end(), var.extra.begin(), var.extra.end());
        const DiceCount c =
            countDice(segment::runRecipe(recipe, resolver).mask, d.reference, var.labels);
        std::printf("%-24s %12lld voxels  Dice %.3f (the recipe alone: %.3f)\n", var.figure.c_str(),
                    (long long)c.mask, c.dice(), figures["dice_" + var.organ].get<double>());
        figures["dice_" + var.figure] = c.dice();
    }

    // Mask slice k is colour slice k once 15.png is skipped: no other offset agrees better.
    for (const auto& [o, v] : meanShifted) {
        if (o != 0) {
            EXPECT_LT(v, meanShifted[0]) << "the reference agrees better " << o << " slices off";
        }
    }
    figures["dice_mean_slice_offset_minus1"] = meanShifted[-1];
    figures["dice_mean_slice_offset_0"] = meanShifted[0];
    figures["dice_mean_slice_offset_plus1"] = meanShifted[1];
    figures["colour_read_seconds"] = d.readSeconds;
    test::reportFigures("frog", figures);
}

/// The walkthrough as a curator runs it: an atlas with the colour stack and the label volume as
/// sources, the four organ recipes committed (with the same masks as the library run above), and
/// the cut scene rendered.
TEST(FrogWalkthrough, CuratorCommandsIngestCommitAndRender) {
    CRYOATLAS_REQUIRE_REAL_DATA("frog");
    const FrogData& d = frogData(dataDir);
    test::TempDir dir;
    const std::string atlas = "'" + (dir / "atlas").string() + "'";
    const auto cli = [&](const std::string& args) {
        const test::RunResult r = test::runCli(args, dir.path());
        EXPECT_EQ(r.status, 0) << args << "\n" << r.err;
        return r;
    };
    cli("init " + atlas);
    cli("ingest " + atlas + " --name colour --modality rgb --skip 15.png --spacing " + kSpacing +
        " --quiet '" + (dataDir / "color").string() + "'");
    cli("ingest " + atlas + " --name lbl_labels --modality mri --spacing " + kSpacing +
        " --quiet '" + (dataDir / "labels" / "frogtissue.mhd").string() + "'");
    const auto info = nlohmann::json::parse(cli("info " + atlas + " --json").out);
    ASSERT_EQ(info["sources"].size(), 2u) << info.dump();

    FrogResolver resolver(d.colour);
    for (const Organ& organ : kOrgans) {
        const fs::path recipe = exampleDir() / (organ.name + ".recipe.json");
        const auto r = cli("commit " + atlas + " --recipe '" + recipe.string() + "' --name " +
                           organ.name + " -m 'frog walkthrough' --json --quiet");
        const auto committed = nlohmann::json::parse(r.out);
        const segment::RecipeResult mine =
            segment::runRecipe(segment::readRecipe(recipe.string()), resolver);
        EXPECT_EQ(committed["maskHash"], mine.hash) << organ.name;
        EXPECT_EQ(committed["statistics"]["voxels"], mine.mask.count()) << organ.name;
    }
    for (const Improved& imp : kImproved) {
        const fs::path recipe = exampleDir() / (imp.recipe + ".recipe.json");
        const auto committed = nlohmann::json::parse(
            cli("commit " + atlas + " --recipe '" + recipe.string() + "' --name " + imp.recipe +
                " -m 'frog walkthrough, redone' --json --quiet")
                .out);
        EXPECT_EQ(committed["maskHash"],
                  segment::runRecipe(segment::readRecipe(recipe.string()), resolver).hash)
            << imp.recipe;
    }
    const fs::path image = dir / "cut.png";
    const auto render = nlohmann::json::parse(
        cli("render " + atlas + " --scene '" + (exampleDir() / "cut.scene.json").string() +
            "' --out '" + image.string() + "' --size 320x160 --json --quiet")
            .out);
    EXPECT_TRUE(fs::exists(image));
    EXPECT_GT(render["cutFaceHits"].get<int64_t>(), 0) << "the cut shows no raw colours";
    EXPECT_EQ(render["entries"].size(), kOrgans.size());
}

}  // namespace
}  // namespace cryoatlas
