// Routes of the curator's loop: the colour triples inside outlines on any plane, the robust fit
// with its kept and rejected triples and the ellipsoid's shadows (what `fit --plot` draws, as
// data), and a recipe previewed up to a step on the visible slices only, as mask overlays.
#include <httplib.h>

#include <chrono>

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/samples.h"
#include "atlas/core/image_file.h"
#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "atlas/server/base64.h"
#include "atlas/server/request_recipe.h"
#include "segment/recipe_preview.h"

namespace cryoatlas::server {

namespace {

std::vector<segment::Outline> outlinesOf(const nlohmann::json& list) {
    std::vector<segment::Outline> out;
    for (size_t i = 0; i < list.size(); ++i)
        out.push_back(app::outlineFromJson(list[i], "outlines[" + std::to_string(i) + "]"));
    return out;
}

/// A slice mask as an 8-bit PNG, 255 where set.
std::string maskPng(const Mask& slice) {
    const int w = int(slice.dim(0)), h = int(slice.dim(1));
    std::vector<uint8_t> px(size_t(w) * size_t(h), 0);
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
            if (slice.get(u, v, 0)) px[size_t(v) * size_t(w) + size_t(u)] = 255;
    const auto bytes = encodeImage("png", w, h, 1, px.data(), 1);
    return base64(bytes.data(), bytes.size());
}

}  // namespace

void addSegmentRoutes(Api& api) {
    api.post("/api/samples", [&api](const httplib::Request& req, httplib::Response& res) {
        const nlohmann::json body = api.body(req, "samples");
        const store::Atlas atlas = api.session().reader();
        app::AtlasResolver resolver(atlas, {}, false, api.session().loadedSources());
        const app::SampleSet s = app::sampleOutlines(
            atlas, resolver, Api::name(body["source"], "source"), outlinesOf(body["outlines"]));
        nlohmann::json triples = nlohmann::json::array();
        for (const Rgb8& c : s.triples) triples.push_back({c.r, c.g, c.b});
        Api::reply(res, {{"source", s.source.name}, {"hash", s.source.hash},
                         {"perOutline", s.perOutline}, {"triples", triples}});
    }, false);

    api.post("/api/fit", [&api](const httplib::Request& req, httplib::Response& res) {
        const auto t0 = std::chrono::steady_clock::now();
        const nlohmann::json body = api.body(req, "fit");
        const store::Atlas atlas = api.session().reader();
        app::AtlasResolver resolver(atlas, {}, false, api.session().loadedSources());
        const app::SampleSet s = app::sampleOutlines(
            atlas, resolver, Api::name(body["source"], "source"), outlinesOf(body["outlines"]));
        const app::FitReport r = app::fitSamples(s, body["f"].get<double>());
        nlohmann::json doc = app::toJson(r, s, body.value("maxTriples", size_t(20000)));
        doc["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        Api::reply(res, doc);
    }, false);

    api.post("/api/preview", [&api](const httplib::Request& req, httplib::Response& res) {
        const auto t0 = std::chrono::steady_clock::now();
        const nlohmann::json body = api.body(req, "preview");
        const segment::Recipe recipe = recipeOfRequest(body["recipe"]);
        std::vector<segment::SlicePlane> planes;
        for (const auto& p : body["planes"])
            planes.push_back({segment::axisFromName(p["axis"]), p["slice"].get<int64_t>()});
        segment::RunOptions options;
        if (body.contains("until")) options.until = body["until"].get<size_t>();
        const store::Atlas atlas = api.session().reader();
        app::AtlasResolver resolver(atlas, {}, false, api.session().loadedSources());
        const auto exec = api.execution();
        const segment::PreviewResult r =
            exec->run([&] { return segment::previewRecipe(recipe, resolver, planes, options); });
        const double runSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        nlohmann::json slices = nlohmann::json::array();
        for (const auto& s : r.slices)
            slices.push_back({{"axis", segment::axisName(s.plane.axis)},
                              {"slice", s.plane.index},
                              {"width", s.slice.dim(0)},
                              {"height", s.slice.dim(1)},
                              {"voxels", s.slice.count()},
                              {"png", maskPng(s.slice)}});
        nlohmann::json fits = nlohmann::json::array();
        for (const auto& f : r.fits) {
            nlohmann::json classes = nlohmann::json::array();
            for (const auto& e : f.fits) classes.push_back(segment::toJson(e));
            fits.push_back({{"step", f.step}, {"classes", classes}});
        }
        const char* plan = r.plan == segment::PreviewResult::Plan::Slabs ? "slabs"
                           : r.plan == segment::PreviewResult::Plan::Box ? "box"
                                                                          : "whole-volume";
        nlohmann::json windows = nlohmann::json::array();
        for (const auto& w : r.windows) windows.push_back({{"begin", w.begin}, {"end", w.end}});
        Api::reply(res, {{"plan", plan},
                         {"stepsRun", r.stepsRun},
                         {"windows", windows},
                         {"slices", slices},
                         {"fits", fits},
                         {"runSeconds", runSeconds},
                         {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
    }, false);
}

}  // namespace cryoatlas::server
