// Routes of the teacher's view: a scene (schema/scene.schema.json) rendered by the project's ray
// caster into a PNG or JPEG of the requested size, the render statistics in a header; a render
// superseded by a newer one from the same client (the 3-D view sends one per camera move) stops
// within 16 pixels and answers 409; a frame may come in two passes, coarse then the rest (the
// session keeps each client's coarse pass for the rest to complete). And the download of selected entries as a label file or a mesh.
#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "atlas/app/export.h"
#include "atlas/app/render.h"
#include "atlas/core/image_file.h"
#include "atlas/core/stopwatch.h"
#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "render/image_output.h"

namespace cryoatlas::server {

namespace fs = std::filesystem;

void addRenderRoutes(Api& api) {
    api.post("/api/render", [&api](const httplib::Request& req, httplib::Response& res) {
        const Stopwatch t0;
        const nlohmann::json body = api.body(req, "render");
        render::Scene scene = render::sceneFromJson(body["scene"], "scene");
        if (body.contains("width")) scene.image.width = body["width"];
        if (body.contains("height")) scene.image.height = body["height"];
        const std::string format = body.value("format", std::string("png"));
        const int quality = body.value("quality", format == "jpeg" ? 90 : 1);
        const std::string client = body.value("client", std::string());
        const std::string passName = body.value("pass", std::string("whole"));
        app::FramePass pass;
        pass.pass = passName == "coarse" ? render::RenderPass::Coarse
                    : passName == "rest" ? render::RenderPass::Rest : render::RenderPass::Whole;
        if (pass.pass != render::RenderPass::Whole && client.empty())
            throw HttpError{400, "a progressive pass needs the client it belongs to", "client"};
        pass.frames = &api.session().coarseFrames();
        pass.client = client;
        Progress progress;
        const auto registration = api.session().beginRender(client, progress);
        const auto exec = api.execution(&progress);
        const store::Atlas atlas = api.session().reader();
        app::SceneRender r;
        try {
            r = app::renderAtlasScene(atlas, scene, *exec, &api.session().views(),
                                      &api.session().entryViews(), pass);
        } catch (const CancelledError&) {
            throw HttpError{409, "superseded by a newer render from the same client"};
        }
        const std::vector<uint8_t> px = render::toSrgb8(r.frame->image);
        const auto bytes = encodeImage(format, r.frame->image.width, r.frame->image.height, 3,
                                       px.data(), quality);
        nlohmann::json stats = app::toJson(r);
        stats["seconds"]["total"] =
            t0.seconds();
        stats.erase("sources");
        stats.erase("entries");
        res.set_content(reinterpret_cast<const char*>(bytes.data()), bytes.size(),
                        format == "jpeg" ? "image/jpeg" : "image/png");
        res.set_header("X-Render-Stats", stats.dump());
    }, false);

    // GET /api/export?format=seg.nrrd|nii|nrrd|stl|obj|gltf&entries=a,b@2&name=&tag=&under=...
    api.get("/api/export", [&api](const httplib::Request& req, httplib::Response& res) {
        app::ExportRequest rq;
        rq.format = Api::param(req, "format", "seg.nrrd");
        nlohmann::json sel = nlohmann::json::object();
        const std::string entries = Api::param(req, "entries");
        size_t start = 0;
        while (start < entries.size()) {
            const size_t comma = entries.find(',', start);
            const std::string e = entries.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
            if (!e.empty()) sel["entries"].push_back(Api::name(e, "entries"));
            if (comma == std::string::npos) break;
            start = comma + 1;
        }
        nlohmann::json q = nlohmann::json::object();
        if (req.has_param("name")) q["name"] = req.get_param_value("name");
        for (size_t i = 0; i < req.get_param_value_count("tag"); ++i) q["tags"].push_back(req.get_param_value("tag", i));
        if (req.has_param("under")) q["under"] = Api::name(req.get_param_value("under"), "under");
        if (req.has_param("ontology")) q["ontology"] = req.get_param_value("ontology");
        if (!q.empty()) sel["query"] = q;
        rq.selection = app::selectionFromJson(sel, "export selection");
        if (!app::isLabelFormat(rq.format) && rq.selection.entries.size() != 1)
            throw HttpError{400, "a mesh download holds one entry: name exactly one", "entries"};
        const fs::path dir = fs::temp_directory_path() /
                             ("cryoatlas-download-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
        fs::create_directories(dir);
        const std::string ext = rq.format == "seg.nrrd" ? ".seg.nrrd" : "." + rq.format;
        rq.out = (dir / ("entries" + ext)).string();
        try {
            const store::Atlas atlas = api.session().reader();
            const auto exec = api.execution();
            const app::ExportResult r = app::exportEntries(atlas, rq, *exec);
            std::ifstream in(r.files.front().path, std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            res.set_content(bytes, "application/octet-stream");
            const std::string name = rq.selection.entries.size() == 1
                                         ? store::formatVersionRef(rq.selection.entries[0])
                                         : std::string("entries");
            res.set_header("Content-Disposition", "attachment; filename=\"" + name + ext + "\"");
        } catch (...) {
            std::error_code ec;
            fs::remove_all(dir, ec);
            throw;
        }
        std::error_code ec;
        fs::remove_all(dir, ec);
    });
}

}  // namespace cryoatlas::server
