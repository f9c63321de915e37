// The render command's flags as a scene: a scene file (parsed and validated), or the default scene,
// with every given flag applied on top (flags win). Entry flags replace the scene's entries: names
// first (keeping the style the file gives them), then one query of the selection flags.
#include "atlas/cli/render_options.h"

#include <filesystem>
#include <set>
#include <tuple>

#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/text.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSceneFormat = "cryoatlas-scene-1";

glm::dvec3 parseColour(const std::string& text, const std::string& what) {
    glm::dvec3 c;
    try {
        c = text::parseVec3(text, what);
    } catch (const Error& e) {
        throw UsageError(std::string(e.what()) + " (expected R,G,B, each in 0..1)");
    }
    for (int i = 0; i < 3; ++i)
        if (c[i] < 0.0 || c[i] > 1.0)
            throw UsageError(what + " '" + text + "': each of R,G,B must be in 0..1 (sRGB)");
    return c;
}

glm::dvec3 parsePoint(const std::string& text, const std::string& what) {
    try {
        return text::parseVec3(text, what);
    } catch (const Error& e) {
        throw UsageError(std::string(e.what()) + " (expected X,Y,Z in mm)");
    }
}

/// "1024x768": each side 1..8192 pixels.
std::pair<int, int> parseSize(const std::string& text) {
    const std::string t = text::lower(text::trim(text));
    const size_t x = t.find('x');
    auto bad = [&] {
        return UsageError("--size '" + text +
                          "': expected WIDTHxHEIGHT in pixels, each 1 to "
                          "8192, such as 1024x768");
    };
    if (x == std::string::npos) throw bad();
    int64_t w = 0, h = 0;
    try {
        w = text::parseInt(t.substr(0, x), "--size", 1, 8192);
        h = text::parseInt(t.substr(x + 1), "--size", 1, 8192);
    } catch (const Error&) {
        throw bad();
    }
    return {int(w), int(h)};
}

bool anyEntryFlag(const RenderRunOptions& o) {
    return !o.entries.empty() || !o.queryName.empty() || !o.queryTags.empty() ||
           !o.queryOntology.empty() || !o.queryUnder.empty() || !o.queryOverlaps.empty();
}

/// The "entries" array that the entry flags describe, as scene JSON: names keep the style the
/// scene file gives them (when it lists them by name), then one query of the query flags.
nlohmann::json entriesFromFlags(const RenderRunOptions& o, const nlohmann::json& fileDoc) {
    nlohmann::json items = nlohmann::json::array();
    for (const auto& list : o.entries)
        for (const auto& piece : text::split(list, ",")) {
            const std::string ref(text::trim(piece));
            if (ref.empty()) continue;
            const store::VersionRef r = store::parseVersionRef(ref);
            nlohmann::json item = nlohmann::json::object();
            if (fileDoc.is_object() && fileDoc.contains("entries") && fileDoc["entries"].is_array())
                for (const auto& e : fileDoc["entries"])
                    if (e.is_object() && e.value("name", std::string()) == r.entry) {
                        item = e;
                        item.erase("version");
                        break;
                    }
            item["name"] = r.entry;
            if (r.version > 0) item["version"] = r.version;
            items.push_back(item);
        }
    nlohmann::json q = nlohmann::json::object();
    if (!o.queryName.empty()) q["name"] = o.queryName;
    if (!o.queryTags.empty()) q["tags"] = o.queryTags;
    if (!o.queryOntology.empty()) q["ontology"] = o.queryOntology;
    if (!o.queryUnder.empty()) q["under"] = o.queryUnder;
    if (!o.queryOverlaps.empty()) {
        const store::WorldBox b = store::parseWorldBox(o.queryOverlaps);
        q["overlaps"] = {b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z};
    }
    if (!q.empty()) items.push_back({{"query", q}});
    if (items.empty()) throw UsageError("--entries names no entry");
    return items;
}

}  // namespace

void checkRenderOutput(const std::string& out) {
    if (out.empty()) throw UsageError("--out is required: the image to write (IMG.png or IMG.exr)");
    const fs::path p(out);
    const std::string ext = text::lower(p.extension().string());
    static const std::set<std::string> ok = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".exr"};
    if (!ok.count(ext))
        throw UsageError("--out '" + out + "': unknown image extension '" + ext +
                         "'; valid: .png, .tif, .tiff, .jpg, .jpeg (8-bit sRGB) or .exr (linear "
                         "float)");
    const fs::path parent = p.parent_path();
    if (!parent.empty() && !fs::is_directory(parent))
        throw UsageError("--out '" + out + "': the directory " + parent.string() +
                         " does not exist");
}


render::Scene sceneFromOptions(const RenderRunOptions& o) {
    nlohmann::json fileDoc;
    render::Scene scene;
    const bool flagsSelect = anyEntryFlag(o);
    if (!o.scene.empty()) {
        fileDoc = readJsonFile(o.scene, "scene");
        scene = render::sceneFromJson(fileDoc, o.scene);
    } else if (!flagsSelect) {
        throw UsageError(
            "nothing to render: give --scene SCENE.json, or --entries NAME,... or a "
            "query (--glob, --tag, --ontology, --under, --overlaps)");
    }
    if (flagsSelect) {
        // Through the scene parser, so that flag entries get the file's defaults and styles and
        // the same validation as a file.
        nlohmann::json doc = {{"format", kSceneFormat}, {"entries", entriesFromFlags(o, fileDoc)}};
        if (fileDoc.is_object() && fileDoc.contains("defaults"))
            doc["defaults"] = fileDoc["defaults"];
        scene.entries = render::sceneFromJson(doc, "--entries").entries;
    }

    if (o.noCuts) scene.cuts.clear();
    if (!o.cuts.empty()) {
        scene.cuts.clear();
        for (const auto& c : o.cuts) scene.cuts.push_back(render::parseCut(c));
    }

    auto& cam = scene.camera;
    if (!o.projection.empty()) {
        const std::string p = text::lower(o.projection);
        if (p == "perspective")
            cam.projection = render::Projection::Perspective;
        else if (p == "orthographic" || p == "ortho")
            cam.projection = render::Projection::Orthographic;
        else
            throw UsageError("--projection '" + o.projection +
                             "'; valid: perspective, orthographic");
    }
    if (!o.view.empty()) cam.view = render::parseView(o.view);
    if (!o.eye.empty()) {
        if (!o.view.empty()) throw UsageError("--view and --eye exclude each other");
        cam.view = render::View::None;
        cam.eye = parsePoint(o.eye, "--eye");
        cam.lookAt = parsePoint(o.lookAt, "--look-at");
        if (cam.eye == cam.lookAt) throw UsageError("--eye and --look-at must differ");
    }
    if (!o.up.empty()) cam.up = parsePoint(o.up, "--up");
    if (o.fov) {
        if (!(*o.fov > 0.0 && *o.fov < 170.0))
            throw UsageError("--fov " + text::formatNumber(*o.fov) + ": valid: (0, 170) degrees");
        cam.fovYDeg = *o.fov;
    }
    if (o.zoom) {
        if (!(*o.zoom > 0.0 && *o.zoom <= 1e6))
            throw UsageError("--zoom " + text::formatNumber(*o.zoom) + ": valid: (0, 1e6]");
        cam.zoom = *o.zoom;
    }
    if (o.nearMm) {
        if (!(*o.nearMm >= 0.0 && *o.nearMm <= 1e9))
            throw UsageError("--near " + text::formatNumber(*o.nearMm) +
                             ": valid: 0 to 1e9 mm in front of the eye");
        cam.nearMm = *o.nearMm;
    }
    if (o.attenuationMm) {
        if (!(*o.attenuationMm >= 0.0 && *o.attenuationMm <= 1e9))
            throw UsageError("--attenuation " + text::formatNumber(*o.attenuationMm) +
                             ": valid: 0 (none) to 1e9 mm");
        if (*o.attenuationMm > 0.0 && glm::length(scene.light.direction) > 0.0)
            throw UsageError("--attenuation needs a headlight; the scene's light has a direction");
        scene.light.attenuationMm = *o.attenuationMm;
    }

    if (!o.size.empty()) std::tie(scene.image.width, scene.image.height) = parseSize(o.size);
    if (!o.background.empty()) scene.image.background = parseColour(o.background, "--background");
    if (o.rays) {
        if (*o.rays != 1 && *o.rays != 4 && *o.rays != 9 && *o.rays != 16)
            throw UsageError("--rays " + std::to_string(*o.rays) +
                             ": valid: 1, 4, 9, 16 (n x n "
                             "stratified rays per pixel)");
        scene.quality.raysPerPixel = *o.rays;
    }
    if (o.steps) {
        if (!(*o.steps > 0.0 && *o.steps <= 64.0))
            throw UsageError("--steps " + text::formatNumber(*o.steps) +
                             ": valid: (0, 64] samples per voxel");
        scene.quality.stepsPerVoxel = *o.steps;
    }
    if (o.blocky) scene.quality.blocky = true;
    if (o.noRefine) scene.quality.refine = false;

    if (!o.colour.empty()) {
        const bool texture = text::lower(text::trim(o.colour)) == "texture";
        const glm::dvec3 c = texture ? glm::dvec3(0.0) : parseColour(o.colour, "--colour");
        for (auto& e : scene.entries) {
            e.style.texture = texture;
            if (!texture) e.style.colour = c;
        }
    }
    if (o.opacity) {
        if (!(*o.opacity > 0.0 && *o.opacity <= 1.0))
            throw UsageError("--opacity " + text::formatNumber(*o.opacity) + ": valid: (0, 1]");
        for (auto& e : scene.entries) e.style.opacity = *o.opacity;
    }
    return scene;
}

}  // namespace cryoatlas::cli
