// Routes of the curator's loop: the colour triples inside outlines on any plane, the robust fit
// with its kept and rejected triples and the ellipsoid's shadows (what `fit --plot` draws, as
// data), and a recipe previewed up to a step on the visible slices only, as mask overlays.
#include <httplib.h>

#include <algorithm>

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/samples.h"
#include "atlas/core/image_file.h"
#include "atlas/core/stopwatch.h"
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

/// A slice mask as an 8-bit PNG (255 inside) of the box around its set pixels only (most of a
/// large slice is empty, and encoding is the costly part): {"box": [u0, v0, u1, v1] half-open,
/// "png"}; an empty slice has an empty box and no PNG.
nlohmann::json maskOverlay(const Mask& slice) {
    const int64_t w = slice.dim(0), h = slice.dim(1);
    const Volume<uint8_t> bytes = slice.toBytes();
    const uint8_t* p = bytes.data();
    int64_t u0 = w, v0 = h, u1 = 0, v1 = 0;
    for (int64_t v = 0; v < h; ++v) {
        const uint8_t* row = p + v * w;
        const uint8_t* first = std::find(row, row + w, uint8_t(1));
        if (first == row + w) continue;
        int64_t last = w - 1;
        while (row[last] == 0) --last;
        u0 = std::min(u0, int64_t(first - row));
        u1 = std::max(u1, last + 1);
        v0 = std::min(v0, v);
        v1 = v + 1;
    }
    if (u1 <= u0) return {{"box", {0, 0, 0, 0}}};
    const int64_t bw = u1 - u0, bh = v1 - v0;
    std::vector<uint8_t> px(size_t(bw * bh));
    for (int64_t v = 0; v < bh; ++v)
        for (int64_t u = 0; u < bw; ++u) px[size_t(v * bw + u)] = p[(v + v0) * w + u + u0] ? 255 : 0;
    const auto png = encodeImage("png", int(bw), int(bh), 1, px.data(), 1);
    return {{"box", {u0, v0, u1, v1}}, {"png", base64(png.data(), png.size())}};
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
        const Stopwatch t0;
        const nlohmann::json body = api.body(req, "fit");
        const store::Atlas atlas = api.session().reader();
        app::AtlasResolver resolver(atlas, {}, false, api.session().loadedSources());
        const app::SampleSet s = app::sampleOutlines(
            atlas, resolver, Api::name(body["source"], "source"), outlinesOf(body["outlines"]));
        const app::FitReport r = app::fitSamples(s, body["f"].get<double>());
        nlohmann::json doc = app::toJson(r, s, body.value("maxTriples", size_t(20000)));
        doc["seconds"] = t0.seconds();
        Api::reply(res, doc);
    }, false);

    api.post("/api/preview", [&api](const httplib::Request& req, httplib::Response& res) {
        const Stopwatch t0;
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
        const double runSeconds = t0.seconds();
        nlohmann::json slices = nlohmann::json::array();
        for (const auto& s : r.slices)
            slices.push_back({{"axis", segment::axisName(s.plane.axis)},
                              {"slice", s.plane.index},
                              {"width", s.slice.dim(0)},
                              {"height", s.slice.dim(1)},
                              {"voxels", s.slice.count()},
                              {"overlay", maskOverlay(s.slice)}});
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
                         {"seconds", t0.seconds()}});
    }, false);
}

}  // namespace cryoatlas::server
