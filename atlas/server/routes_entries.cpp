// Routes of the versioned atlas: the entries as `ls` finds them (the same query fields, as
// parameters), one version with its recipe in format 2, an entry's log, the diff of two versions
// (with the added and removed voxels of one slice as an overlay), and a commit with
// expectVersion: a conflict is a 409 that names the version that won.
#include <httplib.h>

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/commit.h"
#include "atlas/app/selection.h"
#include "atlas/app/version_diff.h"
#include "atlas/core/error.h"
#include "atlas/core/image_file.h"
#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "atlas/server/base64.h"
#include "atlas/server/request_recipe.h"
#include "segment/slice_plane.h"

namespace cryoatlas::server {

namespace {

/// The selection of the ls parameters: name (glob), tag (repeat), ontology, under, overlaps
/// (x0,y0,z0,x1,y1,z1), asOf, deleted.
app::Selection selectionOfParams(const httplib::Request& req) {
    nlohmann::json q = nlohmann::json::object();
    if (req.has_param("name")) q["name"] = req.get_param_value("name");
    for (size_t i = 0; i < req.get_param_value_count("tag"); ++i)
        q["tags"].push_back(req.get_param_value("tag", i));
    if (req.has_param("ontology")) q["ontology"] = req.get_param_value("ontology");
    if (req.has_param("under")) q["under"] = Api::name(req.get_param_value("under"), "under");
    if (req.has_param("overlaps")) {
        const store::WorldBox b = store::parseWorldBox(req.get_param_value("overlaps"));
        q["overlaps"] = {b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z};
    }
    if (req.has_param("asOf")) q["asOf"] = req.get_param_value("asOf");
    if (req.has_param("deleted")) q["deleted"] = req.get_param_value("deleted") == "true";
    return app::selectionFromJson({{"query", q}}, "query parameters");
}

store::VersionRef refOf(const httplib::Request& req, int match) {
    const std::string name = Api::name(req.matches[size_t(match)], "entry");
    const double v = Api::number(req, "version", 0);
    if (v < 0 || v != std::floor(v)) throw HttpError{400, "version must be a whole number >= 1", "version"};
    return {name, int64_t(v)};
}

/// Version `v` of the recipe shown as format 2 (a format-1 version converted).
nlohmann::json shownVersion(const store::VersionRecord& v) {
    nlohmann::json doc = store::versionToJson(v);
    if (!v.recipe.is_null()) {
        const segment::Recipe r = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
        doc["recipe"] = segment::toJson(r);
        doc["recipeFormat"] = r.readFormat;
    }
    return doc;
}

/// The added (255) and removed (128) voxels of one slice of two masks on one grid, as a PNG.
std::string deltaPng(const Mask& before, const Mask& after, const segment::SlicePlane& plane) {
    const Mask a = segment::extractSlice(before, plane), b = segment::extractSlice(after, plane);
    const int w = int(a.dim(0)), h = int(a.dim(1));
    std::vector<uint8_t> px(size_t(w) * size_t(h), 0);
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
            const bool x = a.get(u, v, 0), y = b.get(u, v, 0);
            px[size_t(v) * size_t(w) + size_t(u)] = y && !x ? 255 : x && !y ? 128 : 0;
        }
    const auto bytes = encodeImage("png", w, h, 1, px.data(), 1);
    return base64(bytes.data(), bytes.size());
}

}  // namespace

void addEntryRoutes(Api& api) {
    api.get("/api/entries", [&api](const httplib::Request& req, httplib::Response& res) {
        const store::Atlas atlas = api.session().reader();
        const auto found = app::resolveSelection(atlas, selectionOfParams(req), app::SelectionUse::AnyKind);
        nlohmann::json list = nlohmann::json::array();
        for (const auto& v : found) list.push_back(store::versionToJson(v));
        Api::reply(res, {{"entries", list}});
    });

    api.get(R"(/api/entries/([^/]+))", [&api](const httplib::Request& req, httplib::Response& res) {
        const store::Atlas atlas = api.session().reader();
        Api::reply(res, shownVersion(atlas.version(refOf(req, 1))));
    });

    api.get(R"(/api/entries/([^/]+)/log)", [&api](const httplib::Request& req, httplib::Response& res) {
        const store::Atlas atlas = api.session().reader();
        const std::string name = Api::name(req.matches[1], "entry");
        nlohmann::json list = nlohmann::json::array();
        const auto history = atlas.history(name);
        for (auto it = history.rbegin(); it != history.rend(); ++it) list.push_back(store::versionToJson(*it));
        Api::reply(res, {{"entry", name}, {"versions", list}});
    });

    // GET /api/diff?from=NAME@V&to=NAME@V[&axis=z&slice=K]
    api.get("/api/diff", [&api](const httplib::Request& req, httplib::Response& res) {
        const store::Atlas atlas = api.session().reader();
        const store::VersionRef a = store::parseVersionRef(Api::name(Api::param(req, "from"), "from"));
        const store::VersionRef b = store::parseVersionRef(Api::name(Api::param(req, "to"), "to"));
        const app::VersionDiff d = app::diffVersions(atlas, a, b);
        nlohmann::json doc = app::toJson(d);
        if (req.has_param("slice") && d.voxels) {
            const segment::SlicePlane plane{segment::axisFromName(Api::param(req, "axis", "z")),
                                            int64_t(Api::number(req, "slice", 0))};
            const Mask ma = atlas.loadMask(d.from), mb = atlas.loadMask(d.to);
            segment::validatePlane(plane, ma.dims(), "diff slice");
            doc["overlay"] = {{"axis", segment::axisName(plane.axis)},
                              {"slice", plane.index},
                              {"added", 255},
                              {"removed", 128},
                              {"png", deltaPng(ma, mb, plane)}};
        }
        Api::reply(res, doc);
    });

    // POST /api/entries/NAME/versions: commit; 201 with the version, 409 naming the one that won.
    api.post(R"(/api/entries/([^/]+)/versions)", [&api](const httplib::Request& req, httplib::Response& res) {
        const std::string name = Api::name(req.matches[1], "entry");
        const nlohmann::json body = api.body(req, "commit");
        const segment::Recipe recipe = recipeOfRequest(body["recipe"]);
        store::CommitRequest rq;
        rq.entry = name;
        rq.message = body.value("message", std::string());
        if (body.contains("partOf")) rq.partOf = body["partOf"].get<std::string>();
        if (body.contains("ontology")) rq.ontology = body["ontology"].get<std::string>();
        if (body.contains("tags")) rq.tags = body["tags"].get<std::vector<std::string>>();
        if (body.contains("expectVersion")) rq.expectVersion = body["expectVersion"].get<int64_t>();
        const auto exec = api.execution();
        try {
            const app::CommitOutcome c = api.session().write([&](store::Atlas& atlas) {
                app::AtlasResolver resolver(atlas, {}, false, api.session().loadedSources());
                return app::commitRecipe(atlas, recipe, rq, *exec, &resolver);
            });
            Api::reply(res, app::toJson(c), 201);
        } catch (const ConflictError& e) {
            nlohmann::json err = errorObject(409, e.what(), e.field());
            try {
                const store::Atlas atlas = api.session().reader();
                err["version"] = store::versionToJson(atlas.version({name, 0}));
            } catch (const Error&) {
            }
            Api::replyError(res, err);
        }
    }, true);
}

}  // namespace cryoatlas::server
