#include "atlas/app/demo.h"

#include <cmath>
#include <filesystem>

#include "atlas/app/commit.h"
#include "atlas/app/demo_examples.h"
#include "atlas/app/render.h"
#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/stopwatch.h"
#include "atlas/core/text.h"
#include "ingest/slice_stack.h"
#include "render/image_output.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {

glm::dvec3 vec3(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

/// Reads a phantom slice stack back from disk and stores it, with the grid from phantom.json.
store::SourceRecord ingestStack(store::Atlas& atlas, const Execution& exec, const fs::path& dir,
                                const std::string& name, const std::string& modality,
                                const nlohmann::json& grid) {
    const auto files = ingest::listSliceFiles({dir.string()});
    const auto reader = ingest::openSliceStack(files);
    Geometry g;
    g.spacing = vec3(grid.at("spacing"));
    g.origin = vec3(grid.at("origin"));
    return exec.run([&] {
        return storeSource(atlas, name, modality, *reader, g,
                           {{"kind", "slice-stack"},
                            {"directory", fs::absolute(dir).string()},
                            {"files", files.size()},
                            {"generator", "cryoatlas phantom"}},
                           {}, exec.progress());
    });
}

/// Where each example entry sits in the demo's part-of hierarchy, with its tags and, where the
/// Foundational Model of Anatomy has one, its FMA id.
struct DemoEntry {
    const char* name;
    const char* partOf;
    const char* ontology;
    std::vector<std::string> tags;
};

const std::vector<DemoEntry>& demoEntries() {
    static const std::vector<DemoEntry> entries = {
        {"aorta", "cardiovascular-system", "FMA:3734", {"vessel"}},
        {"fat", "", "", {"tissue"}},
        {"heart", "cardiovascular-system", "FMA:7088", {"organ"}},
        {"heart_ventricle", "heart", "", {"cavity"}},
        {"kidney_left", "urinary-system", "FMA:7205", {"organ", "paired"}},
        {"kidney_left_medulla", "kidney_left", "", {}},
        {"kidney_right", "urinary-system", "FMA:7204", {"organ", "paired"}},
        {"liver", "digestive-system", "FMA:7197", {"organ"}},
        {"muscle_back_left", "musculoskeletal-system", "", {"muscle", "paired"}},
        {"muscle_back_right", "musculoskeletal-system", "", {"muscle", "paired"}},
        {"skin", "", "FMA:7163", {"tissue"}},
        {"stomach", "digestive-system", "FMA:7148", {"organ"}},
        {"stomach_contents", "stomach", "", {}},
        {"vertebra", "musculoskeletal-system", "", {"bone"}},
        {"vertebra_marrow", "vertebra", "", {"bone"}},
        // The whole vertebra (shell and marrow) as the CT's threshold sees it: the renderer takes
        // its surface and normal from the CT and its colour from the registered RGB.
        {"vertebra_ct", "musculoskeletal-system", "FMA:9914", {"bone", "ct"}},
    };
    return entries;
}

/// Commits the groups and the example recipes; returns the number of masks committed, or 0 when
/// the phantom is not the default one the recipes were made for (a recipe's pinned hash differs
/// from its source's: the RGB recipes pin `rgb`, the CT ones `ct`).
int64_t commitExamples(store::Atlas& atlas, const Execution& exec) {
    std::vector<std::pair<std::string, segment::Recipe>> recipes;
    for (const EmbeddedExample& r : demoRecipes())
        recipes.emplace_back(std::string(r.name),
                             segment::recipeFromJson(nlohmann::json::parse(r.json),
                                                     "examples/phantom/" + std::string(r.name) +
                                                         ".recipe.json"));
    bool madeForThis = !recipes.empty();
    for (const auto& [name, recipe] : recipes)
        madeForThis = madeForThis && atlas.hasSource(recipe.source.name) &&
                      atlas.source(recipe.source.name).contentHash == recipe.source.hash;
    if (!madeForThis) {
        exec.info("  skipped: the example recipes are made for the default phantom (seed 1, "
                  "192x192x128)");
        return 0;
    }
    int64_t n = 0;
    for (const char* g : {"cardiovascular-system", "digestive-system", "musculoskeletal-system",
                          "urinary-system"}) {
        store::CommitRequest rq;
        rq.entry = g;
        rq.message = "part-of group of the demo";
        atlas.commitGroup(rq);
    }
    for (auto& [name, recipe] : recipes) {
        store::CommitRequest rq;
        rq.entry = name;
        rq.message = "example recipe examples/phantom/" + name + ".recipe.json";
        for (const DemoEntry& e : demoEntries())
            if (e.name == name) {
                if (*e.partOf) rq.partOf = e.partOf;
                if (*e.ontology) rq.ontology = e.ontology;
                rq.tags = e.tags;
            }
        const CommitOutcome c = commitRecipe(atlas, std::move(recipe), rq, exec);
        exec.info("  committed " + c.version.ref() + " (" + std::to_string(c.version.stats.voxels) +
                  " voxels)");
        ++n;
    }
    return n;
}

/// Renders every example scene (examples/phantom/*.scene.json, embedded) of the committed atlas
/// to DIR/NAME.png; returns, per scene, its file, what it shows and its render time.
nlohmann::json renderGallery(const store::Atlas& atlas, const fs::path& dir, const Execution& exec) {
    fs::create_directories(dir);
    nlohmann::json gallery = nlohmann::json::array();
    for (const EmbeddedExample& e : demoScenes()) {
        const std::string what = "examples/phantom/" + std::string(e.name) + ".scene.json";
        const nlohmann::json doc = nlohmann::json::parse(e.json);
        const render::Scene scene = render::sceneFromJson(doc, what);
        const fs::path file = dir / (std::string(e.name) + ".png");
        const Stopwatch t0;
        const SceneRender r = renderAtlasScene(atlas, scene, exec);
        render::writeRender(r.frame->image, file, {});
        const double secs = t0.seconds();
        exec.info("  " + file.string() + " (" + text::formatNumber(std::round(secs * 100.0) / 100.0) + " s)");
        gallery.push_back({{"scene", what},
                           {"image", file.string()},
                           {"shows", doc.value("description", "")},
                           {"seconds", secs}});
    }
    return gallery;
}

}  // namespace

DemoResult runDemo(const DemoRequest& rq, const Execution& exec) {
    const fs::path out(rq.out);
    for (const char* sub : {"phantom", "atlas", "images"}) {
        std::error_code ec;
        if (rq.force) fs::remove_all(out / sub, ec);
        requireFreshDirectory((out / sub).string(), "demo output");
    }
    try {
        const Stopwatch t0;
        DemoResult r;
        r.phantomDir = (out / "phantom").string();
        r.atlas = (out / "atlas").string();
        exec.info("[1/8] generating the phantom in " + r.phantomDir);
        r.phantom = makePhantom({r.phantomDir, rq.phantom}, exec);
        exec.info("  phantom seed " + std::to_string(r.phantom.seed) + ": RGB " +
                  formatDims(r.phantom.rgbDims) + ", CT " + formatDims(r.phantom.ctDims));

        exec.info("[2/8] creating the atlas and ingesting the RGB and CT slice stacks");
        store::Atlas atlas = store::Atlas::create(r.atlas);
        r.rgb = ingestStack(atlas, exec, out / "phantom" / "rgb", "rgb", "rgb",
                            r.phantom.description.at("rgb"));
        r.ct = ingestStack(atlas, exec, out / "phantom" / "ct", "ct", "ct",
                           r.phantom.description.at("ct"));

        exec.info("[3/8] registering the CT to the RGB from landmarks");
        r.registration = registerWithLandmarks(atlas, r.ct.name, r.rgb.name,
                                               (out / "phantom" / "ct_landmarks.json").string(),
                                               ingest::TransformModel::TranslationScale);
        r.ct = r.registration.updated;

        exec.info("[4/8] committing the example recipes as entries");
        r.committed = commitExamples(atlas, exec);

        exec.info("[5/8] replaying every entry from the raw data");
        r.replay = replayAtlas(atlas, {}, exec);
        const std::string replayed = "replayed " + std::to_string(r.replay.total) + " version(s): " +
                                     std::to_string(r.replay.matched) + " bit-identical, " +
                                     std::to_string(r.replay.total - r.replay.matched) + " differ";
        if (!r.replay.allMatched()) throw VerificationError("demo: " + replayed);
        exec.info("  " + replayed);

        exec.info("[6/8] verifying the atlas");
        const store::VerifyReport verified = atlas.verify();
        if (!verified.ok()) throw VerificationError("demo: verify: " + verified.problems.front());
        r.blobsChecked = verified.blobsChecked;
        exec.info("  ok: " + std::to_string(verified.blobsChecked) + " blob(s) checked");

        exec.info("[7/8] rendering the gallery to " + (out / "gallery").string());
        r.gallery = r.committed > 0 ? renderGallery(atlas, out / "gallery", exec)
                                    : nlohmann::json::array();

        exec.info("[8/8] writing slice images to " + (out / "images").string());
        fs::create_directories(out / "images");
        const AnyVolume rgbVol = loadSource(atlas, atlas.source("rgb"));
        const AnyVolume ctVol = loadSource(atlas, atlas.source("ct"));
        for (double f : {0.3, 0.5, 0.7}) {
            const int64_t z = int64_t(f * double(r.rgb.dims[2] - 1));
            const fs::path p = out / "images" / ("rgb_z" + std::to_string(z) + ".png");
            ingest::writeSliceImage(rgbVol, z, p);
            r.images.push_back(p.string());
        }
        {
            const int64_t z = r.ct.dims[2] / 2;
            const fs::path p = out / "images" / ("ct_z" + std::to_string(z) + ".png");
            ingest::writeSliceImage(ctVol, z, p, 1024.0 - 200.0, 1024.0 + 1200.0);  // HU -200..1200
            r.images.push_back(p.string());
        }
        r.seconds = t0.seconds();
        return r;
    } catch (...) {
        // No partial output: a failed demo removes what it wrote.
        std::error_code ec;
        for (const char* sub : {"phantom", "atlas", "images"}) fs::remove_all(out / sub, ec);
        throw;
    }
}

nlohmann::json toJson(const DemoResult& r) {
    nlohmann::json reg = toJson(r.registration);
    reg.erase("landmarksRecord");
    return {{"atlas", r.atlas},
            {"phantom", r.phantomDir},
            {"sources", {store::sourceToJson(r.rgb), store::sourceToJson(r.ct)}},
            {"registration", reg},
            {"entries", r.committed},
            {"replay", {{"matched", r.replay.matched}, {"total", r.replay.total}}},
            {"gallery", r.gallery},
            {"images", r.images},
            {"seconds", r.seconds}};
}

}  // namespace cryoatlas::app
