// cryoatlas demo OUT: the main job on built-in data. Generates the phantom into OUT/phantom,
// builds the atlas OUT/atlas from its slice stacks exactly as a curator would (ingest the RGB and
// CT stacks from disk, register the CT to the RGB from landmarks), and writes a few slice images
// to OUT/images. Later issues grow it into segmentation, replay and a rendered gallery.
#include <chrono>
#include <cmath>
#include <filesystem>

#include "atlas/cli/context.h"
#include "atlas/cli/phantom_run.h"
#include "atlas/cli/register_run.h"
#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/slice_stack.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

struct DemoOptions {
    PhantomRunOptions phantom;
    std::string out;
    bool force = false;
};

glm::dvec3 vec3(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

/// Reads a phantom slice stack back from disk and stores it, with the grid from phantom.json.
store::SourceRecord ingestStack(store::Atlas& atlas, Context& ctx, const fs::path& dir,
                                const std::string& name, const std::string& modality,
                                const nlohmann::json& grid) {
    const auto files = ingest::listSliceFiles({dir.string()});
    AnyVolume v = ingest::readSliceStack(files, ctx.progress());
    geometryOf(v).spacing = vec3(grid.at("spacing"));
    geometryOf(v).origin = vec3(grid.at("origin"));
    return storeSource(atlas, name, modality, v,
                       {{"kind", "slice-stack"},
                        {"directory", fs::absolute(dir).string()},
                        {"files", files.size()},
                        {"generator", "cryoatlas phantom"}});
}

void run(DemoOptions& o, Context& ctx) {
    ctx.applyThreads();
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path out(o.out);

    o.phantom.out = (out / "phantom").string();
    ctx.info("[1/4] generating the phantom in " + o.phantom.out);
    const PhantomRunResult ph = runPhantom(o.phantom, ctx);
    ctx.info("  " + ph.text.substr(0, ph.text.find('\n')));

    ctx.info("[2/4] creating the atlas and ingesting the RGB and CT slice stacks");
    store::Atlas atlas = store::Atlas::create(out / "atlas");
    const auto rgb = ingestStack(atlas, ctx, out / "phantom" / "rgb", "rgb", "rgb",
                                 ph.description.at("rgb"));
    const auto ct = ingestStack(atlas, ctx, out / "phantom" / "ct", "ct", "ct",
                                ph.description.at("ct"));

    ctx.info("[3/4] registering the CT to the RGB from landmarks");
    const RegisterOutcome reg =
        registerWithLandmarks(atlas, ct.name, rgb.name, (out / "phantom" / "ct_landmarks.json").string(),
                              ingest::TransformModel::TranslationScale);

    ctx.info("[4/4] writing slice images to " + (out / "images").string());
    fs::create_directories(out / "images");
    nlohmann::json images = nlohmann::json::array();
    const AnyVolume rgbVol = loadSource(atlas, atlas.source("rgb"));
    const AnyVolume ctVol = loadSource(atlas, atlas.source("ct"));
    for (double f : {0.3, 0.5, 0.7}) {
        const int64_t z = int64_t(f * double(rgb.dims[2] - 1));
        const fs::path p = out / "images" / ("rgb_z" + std::to_string(z) + ".png");
        ingest::writeSliceImage(rgbVol, z, p);
        images.push_back(p.string());
    }
    {
        const int64_t z = ct.dims[2] / 2;
        const fs::path p = out / "images" / ("ct_z" + std::to_string(z) + ".png");
        ingest::writeSliceImage(ctVol, z, p, 1024.0 - 200.0, 1024.0 + 1200.0);  // HU -200..1200
        images.push_back(p.string());
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::string text = "demo finished in " + text::formatNumber(std::round(secs * 100.0) / 100.0) + " s\n" +
                       "  atlas:  " + (out / "atlas").string() + " (sources rgb " +
                       formatDims(rgb.dims) + ", ct " + formatDims(ct.dims) + ")\n" +
                       "  CT registration RMS " + text::formatNumber(reg.rmsMm) + " mm\n" +
                       "  images:";
    for (const auto& i : images) text += "\n    " + i.get<std::string>();
    ctx.result({{"atlas", (out / "atlas").string()},
                {"phantom", o.phantom.out},
                {"sources", {store::sourceToJson(atlas.source("rgb")), store::sourceToJson(atlas.source("ct"))}},
                {"registration", reg.summary},
                {"images", images},
                {"seconds", secs}},
               text);
}

}  // namespace

void addDemoCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<DemoOptions>();
    auto* cmd = app.add_subcommand("demo", "phantom -> atlas with its sources -> slice images");
    cmd->add_option("out", o->out, "output directory")->required();
    cmd->add_flag("--force", o->force, "replace OUT/phantom, OUT/atlas and OUT/images if present");
    addPhantomOptions(*cmd, o->phantom);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const fs::path out(o->out);
        for (const char* sub : {"phantom", "atlas", "images"}) {
            std::error_code ec;
            if (o->force) fs::remove_all(out / sub, ec);
            requireFreshDirectory((out / sub).string(), "demo output");
        }
        try {
            run(*o, ctx);
        } catch (...) {
            // No partial output: a failed demo removes what it wrote.
            std::error_code ec;
            for (const char* sub : {"phantom", "atlas", "images"}) fs::remove_all(fs::path(o->out) / sub, ec);
            throw;
        }
    });
}

}  // namespace cryoatlas::cli
