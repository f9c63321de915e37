// cryoatlas render ATLAS --scene SCENE.json --out IMG.png [--aov depth,id,normal] [--json];
// a fly-through: --path PATH.json --out DIR/ writes DIR/frame_0000.png, ... (atlas/app/
// fly_through.h); or, for quick looks, the same from flags: --entries liver,kidney_left --cut "z>120"
// --view anterior --size 1024x768 ... Flags override the scene file's values. The work is in
// atlas/app/render.h (shared with the API and the demo); this file wires the options, writes the
// files and says what was done.
#include <chrono>
#include <cmath>
#include <optional>

#include "atlas/app/fly_through.h"
#include "atlas/app/render.h"
#include "atlas/cli/context.h"
#include "atlas/cli/render_options.h"
#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/text.h"
#include "render/camera_path.h"

namespace cryoatlas::cli {

namespace {

std::string formatSeconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, s < 10 ? "%.3g s" : "%.1f s", s);
    return buf;
}

std::string formatBytes(double b) {
    char buf[32];
    if (b >= 1e6)
        std::snprintf(buf, sizeof buf, "%.3g MB", b / 1e6);
    else if (b >= 1e3)
        std::snprintf(buf, sizeof buf, "%.3g kB", b / 1e3);
    else
        std::snprintf(buf, sizeof buf, "%.0f B", b);
    return buf;
}

}  // namespace

std::string pathText(const app::PathRender& r, const std::string& outDir) {
    const std::string first = r.files.front().filename().string(),
                      last = r.files.back().filename().string();
    return "wrote " + std::to_string(r.files.size()) + " frame" + (r.files.size() == 1 ? "" : "s") +
           " to " + outDir + " (" + first + (r.files.size() > 1 ? " .. " + last : "") + ")\n" +
           std::to_string(r.width) + "x" + std::to_string(r.height) + ", " +
           std::to_string(r.entries) + " entr" + (r.entries == 1 ? "y" : "ies") + ", a path of " +
           text::formatNumber(std::round(10.0 * r.lengthMm) / 10.0) + " mm; read " +
           formatBytes(double(r.gridBytesRead)) + " of grids; " +
           formatSeconds(r.renderSeconds + r.writeSeconds);
}

std::string renderText(const app::SceneRender& r, const nlohmann::json& doc) {
    std::string files;
    for (const auto& f : doc["files"]) files += (files.empty() ? "" : ", ") + f.get<std::string>();
    const double grids = double(r.gridBytesRead), frac = doc["gridBytesFraction"].get<double>();
    return "wrote " + files + "\n" + std::to_string(r.frame->image.width) + "x" +
           std::to_string(r.frame->image.height) + ", " + std::to_string(r.entries.size()) + " entr" +
           (r.entries.size() == 1 ? "y" : "ies") + ", " + std::to_string(r.frame->stats.rays) +
           " rays, " + std::to_string(r.frame->stats.hits) + " hits; read " + formatBytes(grids) +
           " of grids (" + text::formatNumber(std::round(1000.0 * frac) / 10.0) +
           "% of the atlas) and " + formatBytes(doc["sourceBytesTouched"].get<double>()) +
           " of sources; " + formatSeconds(doc["seconds"]["total"].get<double>()) + " (trace " +
           formatSeconds(r.frame->stats.traceSeconds) + ")";
}

void addRenderCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<RenderRunOptions>();
    auto* cmd = app.add_subcommand(
        "render", "render atlas entries as an image (a scene file, flags, or both; flags win)");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--scene", o->scene, "scene file (schema/scene.schema.json)");
    cmd->add_option("--out,-o", o->out,
                    "image to write: .png (8-bit sRGB; also .tif, .jpg) or .exr (linear float); "
                    "AOVs go beside it as NAME.depth.exr, NAME.id.png, NAME.normal.exr; with "
                    "--path, the directory the frames go to")
        ->required();
    cmd->add_option("--aov", o->aovs, "extra images: any of depth,id,normal");
    cmd->add_option("--path", o->path,
                    "a fly-through: PATH.json (schema/path.schema.json), a polyline of eye "
                    "points and a frame count; --out is then the directory the frames "
                    "frame_0000.png, ... go to");

    const std::string sel = "Entries (replace the scene's)";
    listOption(cmd->add_option("--entries,-e", o->entries,
                               "entries by NAME or NAME@VERSION, comma-separated (repeatable)"))
        ->group(sel);
    cmd->add_option("--glob,--query-name", o->queryName,
                    "a query: entry names as a glob, 'kidney_*' (--query-name: the old spelling)")
        ->group(sel);
    listOption(cmd->add_option("--tag,--query-tag", o->queryTags,
                               "a query: entries with this tag (repeat: all; --query-tag: the old "
                               "spelling)"))
        ->group(sel);
    cmd->add_option("--ontology", o->queryOntology, "a query: entries with this ontology id")
        ->group(sel);
    cmd->add_option("--under", o->queryUnder,
                    "a query: this entry or group and everything part of it")
        ->group(sel);
    cmd->add_option("--overlaps", o->queryOverlaps,
                    "a query: masks meeting this box, minX,minY,minZ,maxX,maxY,maxZ (mm)")
        ->group(sel);

    const std::string look = "Overrides of the scene";
    cmd->add_option("--cut", o->cuts,
                    "cut plane shorthand, such as \"z>120\" (removes z > 120 mm); repeatable; "
                    "replaces the scene's cuts")
        ->allow_extra_args(false)
        ->group(look);
    cmd->add_flag("--no-cuts", o->noCuts, "drop the scene's cuts")->group(look);
    cmd->add_option("--view", o->view,
                    "named view framing the entries: anterior, posterior, left, right, superior, "
                    "inferior")
        ->group(look);
    auto* eye = cmd->add_option("--eye", o->eye, "camera position X,Y,Z (mm); needs --look-at")
                    ->group(look);
    auto* lookAt = cmd->add_option("--look-at", o->lookAt, "point the camera looks at, X,Y,Z (mm)")
                       ->group(look);
    eye->needs(lookAt);
    lookAt->needs(eye);
    cmd->add_option("--up", o->up, "camera up direction X,Y,Z")->group(look);
    cmd->add_option("--projection", o->projection, "perspective or orthographic")->group(look);
    cmd->add_option("--fov", o->fov, "vertical field of view in degrees (perspective)")
        ->group(look);
    cmd->add_option("--zoom", o->zoom, "named views: > 1 moves closer")->group(look);
    cmd->add_option("--near", o->nearMm,
                    "near plane, mm in front of the eye: rays start there (0: at the eye)")
        ->group(look);
    cmd->add_option("--attenuation", o->attenuationMm,
                    "headlight fall-off distance in mm: light falls as 1 / (1 + (d / MM)^2) "
                    "(0: none)")
        ->group(look);
    cmd->add_option("--size", o->size, "image size WIDTHxHEIGHT, such as 1024x768")->group(look);
    cmd->add_option("--background", o->background, "background sRGB R,G,B, each 0..1")->group(look);
    cmd->add_option("--rays", o->rays, "rays per pixel: 1, 4, 9 or 16")->group(look);
    cmd->add_option("--steps", o->steps, "samples per voxel along each ray, in (0, 64]")
        ->group(look);
    cmd->add_flag("--blocky", o->blocky, "voxel faces without interpolation (the baseline)")
        ->group(look);
    cmd->add_flag("--no-refine", o->noRefine,
                  "stop at the first inside sample instead of locating the surface inside it")
        ->group(look);
    cmd->add_option("--colour,--color", o->colour,
                    "every entry's colour: texture (the real colour) or R,G,B (each 0..1)")
        ->group(look);
    cmd->add_option("--opacity", o->opacity, "every entry's opacity, in (0, 1]")->group(look);

    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const auto t0 = std::chrono::steady_clock::now();
        if (!o->path.empty()) {
            if (ctx.ranks && ctx.ranks->size() > 1)
                throw UsageError("--path: a fly-through is rendered by one process (cryoatlas "
                                 "render)");
            if (!o->aovs.empty())
                throw UsageError("--aov: a fly-through (--path) writes colour frames only");
            const render::Scene scene = sceneFromOptions(*o);
            const render::CameraPath path =
                render::cameraPathFromJson(readJsonFile(o->path, "path"), o->path);
            const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
            const app::PathRender r =
                app::renderAtlasPath(atlas, scene, path, o->out, ctx.execution());
            ctx.result(app::toJson(r), pathText(r, o->out));
            return;
        }
        if (!ctx.ranks || ctx.ranks->size() == 1) {
            checkRenderOutput(o->out);
            const render::Scene scene = sceneFromOptions(*o);
            const std::vector<render::Aov> aovs = render::parseAovs(o->aovs);
            const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
            const double openSeconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            app::SceneRender r = app::renderAtlasScene(atlas, scene, ctx.execution());
            r.openSeconds += openSeconds;
            const auto tWrite = std::chrono::steady_clock::now();
            std::vector<std::string> files;
            for (const auto& f : render::writeRender(r.frame->image, o->out, aovs))
                files.push_back(f.string());
            const double write =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - tWrite).count();
            const nlohmann::json doc = app::toJson(r, files, write);
            ctx.result(doc, renderText(r, doc));
            return;
        }
        // Across processes: every process calls the same collectives, so a failure of one alone
        // (an output folder or an atlas that only some can see) goes into the next collective
        // rather than leaving the others waiting. Only rank 0 writes the image.
        Ranks& ranks = *ctx.ranks;
        std::exception_ptr failure;
        std::optional<render::Scene> scene;
        std::vector<render::Aov> aovs;
        std::optional<store::Atlas> atlas;
        try {
            if (ranks.rank() == 0) checkRenderOutput(o->out);
            scene = sceneFromOptions(*o);
            aovs = render::parseAovs(o->aovs);
            atlas.emplace(store::Atlas::openForReading(o->atlas));
        } catch (...) {
            failure = std::current_exception();
        }
        agree(ranks, "", failure);
        const double openSeconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::optional<app::SceneRender> r;
        try {
            r.emplace(app::renderAtlasScene(*atlas, *scene, ctx.execution(), nullptr, nullptr, {}, &ranks));
        } catch (...) {
            failure = std::current_exception();
        }
        const auto tWrite = std::chrono::steady_clock::now();
        std::vector<std::string> files;
        if (r && r->frame) {
            try {
                for (const auto& f : render::writeRender(r->frame->image, o->out, aovs))
                    files.push_back(f.string());
            } catch (...) {
                failure = std::current_exception();
            }
        }
        agree(ranks, "", failure);  // rank 0's frame written, or the first failure, on all
        if (!r || !r->frame) return;
        r->openSeconds += openSeconds;
        const double write =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - tWrite).count();
        const nlohmann::json doc = app::toJson(*r, files, write);
        ctx.result(doc, renderText(*r, doc));
    });
}

}  // namespace cryoatlas::cli
