// Routes for looking at the data: the sources and their geometry, a slice of any source along any
// axis at a zoom (windowed for CT and MRI) as PNG or JPEG, and what lies at a voxel (its value
// and every entry whose mask holds it).
#include <httplib.h>

#include <cmath>

#include "atlas/app/slice_view.h"
#include "atlas/core/image_file.h"
#include "atlas/server/api.h"
#include "atlas/server/api_error.h"

namespace cryoatlas::server {

namespace {

std::string contentType(const std::string& format) {
    return format == "jpeg" ? "image/jpeg" : "image/png";
}

}  // namespace

void addSourceRoutes(Api& api) {
    api.get("/api/sources", [&api](const httplib::Request&, httplib::Response& res) {
        const store::Atlas atlas = api.session().reader();
        nlohmann::json list = nlohmann::json::array();
        for (const auto& s : atlas.sources()) list.push_back(store::sourceToJson(s));
        Api::reply(res, {{"sources", list}});
    });

    // GET /api/sources/NAME/slice?axis=z&slice=K&zoom=1&window=lo,hi&format=png|jpeg&quality=90
    api.get(R"(/api/sources/([^/]+)/slice)", [&api](const httplib::Request& req, httplib::Response& res) {
        app::SliceRequest r;
        r.source = Api::name(req.matches[1], "source");
        r.plane.axis = segment::axisFromName(Api::param(req, "axis", "z"));
        const double k = Api::number(req, "slice", -1);
        if (k < 0 || k != std::floor(k)) throw HttpError{400, "slice must be a whole number >= 0", "slice"};
        r.plane.index = int64_t(k);
        r.zoom = Api::number(req, "zoom", 1.0);
        if (req.has_param("window")) {
            const std::string w = req.get_param_value("window");
            const size_t comma = w.find(',');
            if (comma == std::string::npos) throw HttpError{400, "window is lo,hi", "window"};
            const std::string los = w.substr(0, comma), his = w.substr(comma + 1);
            char* e1 = nullptr;
            char* e2 = nullptr;
            const double lo = std::strtod(los.c_str(), &e1);
            const double hi = std::strtod(his.c_str(), &e2);
            if (los.empty() || his.empty() || *e1 || *e2) throw HttpError{400, "window is lo,hi (numbers)", "window"};
            r.window = glm::dvec2(lo, hi);
        }
        const std::string format = Api::param(req, "format", "png");
        const int quality = int(Api::number(req, "quality", format == "jpeg" ? 90 : 1));
        const app::Image8 img = app::sliceImage(api.session().views(), r);
        const auto bytes = encodeImage(format, img.width, img.height, img.channels,
                                       img.pixels.data(), quality);
        res.set_content(reinterpret_cast<const char*>(bytes.data()), bytes.size(), contentType(format));
        res.set_header("X-Slice-Size", std::to_string(img.width) + "x" + std::to_string(img.height));
    });

    // GET /api/sources/NAME/voxel?x=&y=&z=: the value and the entries that hold the voxel's centre.
    api.get(R"(/api/sources/([^/]+)/voxel)", [&api](const httplib::Request& req, httplib::Response& res) {
        const std::string source = Api::name(req.matches[1], "source");
        std::array<int64_t, 3> v{};
        const char* keys[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
            const double d = Api::number(req, keys[a], -1);
            if (d != std::floor(d)) throw HttpError{400, std::string(keys[a]) + " must be whole", keys[a]};
            v[size_t(a)] = int64_t(d);
        }
        const nlohmann::json value = app::voxelValue(api.session().views(), source, v);
        const store::Atlas atlas = api.session().reader();
        const store::SourceRecord src = atlas.source(source);
        const glm::dvec3 world = glm::dvec3(src.geometry.worldFromVoxel() *
                                            glm::dvec4(double(v[0]), double(v[1]), double(v[2]), 1.0));
        nlohmann::json inside = nlohmann::json::array();
        for (const auto& head : atlas.query(store::EntryQuery{})) {
            if (head.kind != store::VersionKind::Mask) continue;
            const AtlasSession::EntryGrid g = api.session().entryGrid(atlas, head);
            const glm::dvec3 p = glm::dvec3(g.geometry.voxelFromWorld() * glm::dvec4(world, 1.0));
            const openvdb::Coord c(int(std::lround(p.x)), int(std::lround(p.y)), int(std::lround(p.z)));
            if (g.grid->tree().isValueOn(c))
                inside.push_back({{"entry", head.entry}, {"version", head.version}, {"source", head.source}});
        }
        Api::reply(res, {{"source", source},
                         {"voxel", v},
                         {"world", {world.x, world.y, world.z}},
                         {"value", value},
                         {"entries", inside}});
    });
}

}  // namespace cryoatlas::server
