// Scene documents (format "cryoatlas-scene-1") to and from render::Scene. The schema
// (schema/scene.schema.json) checks shapes, ranges and names first, so every structural mistake
// gets the same kind of message as a recipe's; this file then checks what a schema cannot: NaN
// or Inf placed into a document built in memory, zero vectors (normals are normalised here, once,
// so the renderer can trust them), lo < hi and min <= max pairs, and a camera placement that has
// no view direction or no up, and light attenuation without a headlight. Errors name the field as "entries[2].opacity", "camera.up" and so on.
// toJson writes the canonical form: every section in full, each entry with only the style fields
// that differ from the built-in defaults (so "defaults" never appears), and it parses back to the
// same Scene.
#include "render/scene.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/json_schema.h"
#include "atlas/core/text.h"
#include "schema/json_schemas.h"

namespace cryoatlas::render {

namespace {

using nlohmann::json;

constexpr const char* kFormat = "cryoatlas-scene-1";

[[noreturn]] void fail(const std::string& what, const std::string& path, const std::string& why) {
    throw InputError(what + ": " + path + ": " + why);
}

std::string vecText(const glm::dvec3& v) {
    return "[" + text::formatNumber(v.x) + ", " + text::formatNumber(v.y) + ", " +
           text::formatNumber(v.z) + "]";
}

/// Nesting deeper than any scene needs (it needs 4) is refused before anything recurses into it:
/// a document thousands of levels deep would otherwise overflow the stack.
constexpr int kMaxDepth = 32;

/// Rejects NaN and Inf anywhere, which JSON text cannot hold but a document built in memory (from
/// command-line flags, say) can; valijson's range checks let NaN through.
void requireFinite(const json& j, const std::string& path, const std::string& what,
                   int depth = 0) {
    if (j.is_number_float() && !std::isfinite(j.get<double>()))
        fail(what, path.empty() ? "<root>" : path, "is not a finite number");
    if ((j.is_object() || j.is_array()) && depth >= kMaxDepth)
        fail(what, path.empty() ? "<root>" : path,
             "is nested deeper than " + std::to_string(kMaxDepth) + " levels");
    if (j.is_object()) {
        for (const auto& [key, value] : j.items())
            requireFinite(value, path.empty() ? key : path + "." + key, what, depth + 1);
    } else if (j.is_array()) {
        for (size_t i = 0; i < j.size(); ++i)
            requireFinite(j[i], path + "[" + std::to_string(i) + "]", what, depth + 1);
    }
}

glm::dvec3 vec3(const json& j) {
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

json toJson3(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }

/// A unit vector along `v`, scaled first so tiny components do not underflow; nullopt for zero.
std::optional<glm::dvec3> normalised(const glm::dvec3& v) {
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(m > 0.0) || !std::isfinite(m)) return std::nullopt;
    return glm::normalize(v / m);
}

glm::dvec3 unitFromJson(const json& j, const std::string& what, const std::string& path) {
    const glm::dvec3 v = vec3(j);
    const auto u = normalised(v);
    if (!u) fail(what, path, "is the zero vector; give a direction with a non-zero component");
    return *u;
}

SurfaceSource surfaceFromName(const std::string& s) {
    if (s == "ellipsoids") return SurfaceSource::Ellipsoids;
    if (s == "threshold") return SurfaceSource::Threshold;
    if (s == "mask") return SurfaceSource::Mask;
    return SurfaceSource::Auto;  // the schema admits nothing else
}

NormalSource normalFromName(const std::string& s) {
    if (s == "colour") return NormalSource::Colour;
    if (s == "scalar") return NormalSource::Scalar;
    if (s == "mask") return NormalSource::Mask;
    return NormalSource::Auto;
}


/// Overlays the style fields present in `j` (an entry or "defaults") onto `style`.
void applyStyle(const json& j, EntryStyle& style, const std::string& what,
                const std::string& path) {
    if (j.contains("surface")) style.surface = surfaceFromName(j["surface"].get<std::string>());
    if (j.contains("normal")) style.normal = normalFromName(j["normal"].get<std::string>());
    if (j.contains("colour")) {
        const json& c = j["colour"];
        if (c.is_string()) {
            style.texture = true;
            style.colour = EntryStyle{}.colour;
        } else {
            style.texture = false;
            style.colour = vec3(c);
        }
    }
    if (j.contains("texture_source")) style.textureSource = j["texture_source"].get<std::string>();
    if (j.contains("opacity")) style.opacity = j["opacity"].get<double>();
    if (j.contains("window")) {
        const glm::dvec2 w(j["window"][0].get<double>(), j["window"][1].get<double>());
        if (!(w.x < w.y))
            fail(what, path + ".window",
                 "[" + text::formatNumber(w.x) + ", " + text::formatNumber(w.y) +
                     "] is empty; give [lo, hi] with lo < hi");
        style.window = w;
    }
}

/// The style fields that differ from the built-in defaults, added to `j`.
void styleToJson(const EntryStyle& s, json& j) {
    const EntryStyle d;
    if (s.surface != d.surface) j["surface"] = surfaceSourceName(s.surface);
    if (s.normal != d.normal) j["normal"] = normalSourceName(s.normal);
    if (!s.texture) j["colour"] = toJson3(s.colour);
    if (!s.textureSource.empty()) j["texture_source"] = s.textureSource;
    if (s.opacity != d.opacity) j["opacity"] = s.opacity;
    if (s.window) j["window"] = json::array({s.window->x, s.window->y});
}

EntrySelector entryFromJson(const json& j, const EntryStyle& defaults, const std::string& what,
                            const std::string& path) {
    EntrySelector e;
    if (j.contains("name")) {
        e.name = j["name"].get<std::string>();
        if (j.contains("version")) e.version = j["version"].get<int64_t>();
    } else {
        e.query = j["query"];
        if (e.query.contains("overlaps")) {
            const json& b = e.query["overlaps"];
            for (size_t a = 0; a < 3; ++a)
                if (!(b[a].get<double>() <= b[a + 3].get<double>()))
                    fail(what, path + ".query.overlaps",
                         "min must be <= max on every axis: give [x0, y0, z0, x1, y1, z1] with "
                         "x0 <= x1, y0 <= y1 and z0 <= z1");
        }
    }
    e.style = defaults;
    applyStyle(j, e.style, what, path);
    return e;
}

void checkCamera(const CameraSpec& c, const std::string& what) {
    if (c.view != View::None) return;
    const auto forward = normalised(c.lookAt - c.eye);
    const double scale = std::max({1.0, glm::length(c.eye), glm::length(c.lookAt)});
    if (!forward || glm::length(c.lookAt - c.eye) <= 1e-12 * scale)
        fail(what, "camera.look_at",
             "equals camera.eye " + vecText(c.eye) + "; the camera must look at another point");
    const auto side = normalised(glm::cross(*forward, c.up));
    if (!side || glm::length(glm::cross(*forward, c.up)) < 1e-9)
        fail(what, "camera.up",
             vecText(c.up) + " is parallel to the view direction " + vecText(*forward) +
                 " (look_at - eye); give an up vector across it");
}

CameraSpec cameraFromJson(const json& j, const std::string& what) {
    CameraSpec c;
    if (j.contains("projection"))
        c.projection =
            j["projection"] == "orthographic" ? Projection::Orthographic : Projection::Perspective;
    if (j.contains("view") && j.contains("eye"))
        fail(what, "camera",
             "give either \"view\" (a named view that frames the entries) or \"eye\" and "
             "\"look_at\", not both");
    if (j.contains("view")) c.view = parseView(j["view"].get<std::string>());
    if (j.contains("eye")) {
        c.view = View::None;
        c.eye = vec3(j["eye"]);
        c.lookAt = vec3(j["look_at"]);
        if (j.contains("up")) c.up = unitFromJson(j["up"], what, "camera.up");
    }
    if (j.contains("fov_deg")) c.fovYDeg = j["fov_deg"].get<double>();
    if (j.contains("height_mm")) c.heightMm = j["height_mm"].get<double>();
    if (j.contains("zoom")) c.zoom = j["zoom"].get<double>();
    if (j.contains("near_mm")) c.nearMm = j["near_mm"].get<double>();
    checkCamera(c, what);
    return c;
}

}  // namespace

Scene sceneFromJson(const nlohmann::json& document, const std::string& what) {
    requireFinite(document, "", what);
    validateJson(document, schema::sceneSchema(), what);
    Scene s;
    try {
        EntryStyle defaults;
        if (document.contains("defaults"))
            applyStyle(document["defaults"], defaults, what, "defaults");
        const json& entries = document["entries"];
        for (size_t i = 0; i < entries.size(); ++i)
            s.entries.push_back(
                entryFromJson(entries[i], defaults, what, "entries[" + std::to_string(i) + "]"));

        if (document.contains("cuts")) {
            const json& cuts = document["cuts"];
            for (size_t i = 0; i < cuts.size(); ++i) {
                const std::string path = "cuts[" + std::to_string(i) + "]";
                if (cuts[i].is_string()) {
                    try {
                        s.cuts.push_back(parseCut(cuts[i].get<std::string>()));
                    } catch (const InputError& e) {
                        fail(what, path, e.what());
                    }
                } else {
                    CutPlane c;
                    c.point = vec3(cuts[i]["point"]);
                    c.normal = unitFromJson(cuts[i]["normal"], what, path + ".normal");
                    s.cuts.push_back(c);
                }
            }
        }

        if (document.contains("camera")) s.camera = cameraFromJson(document["camera"], what);

        if (document.contains("light")) {
            const json& l = document["light"];
            if (l.contains("direction"))
                s.light.direction = unitFromJson(l["direction"], what, "light.direction");
            s.light.ambient = l.value("ambient", s.light.ambient);
            s.light.diffuse = l.value("diffuse", s.light.diffuse);
            s.light.specular = l.value("specular", s.light.specular);
            s.light.shininess = l.value("shininess", s.light.shininess);
            s.light.attenuationMm = l.value("attenuation_mm", s.light.attenuationMm);
            if (s.light.attenuationMm > 0.0 && l.contains("direction"))
                fail(what, "light.attenuation_mm",
                     "falls off with the distance from the eye, so it needs a headlight; leave "
                     "out light.direction (or attenuation_mm)");
        }

        if (document.contains("quality")) {
            const json& q = document["quality"];
            s.quality.raysPerPixel = q.value("rays_per_pixel", s.quality.raysPerPixel);
            s.quality.stepsPerVoxel = q.value("steps_per_voxel", s.quality.stepsPerVoxel);
            s.quality.refine = q.value("refine", s.quality.refine);
            s.quality.blocky = q.value("mode", std::string("refined")) == "blocky";
        }

        if (document.contains("image")) {
            const json& im = document["image"];
            s.image.width = im.value("width", s.image.width);
            s.image.height = im.value("height", s.image.height);
            if (im.contains("background")) s.image.background = vec3(im["background"]);
        }
    } catch (const nlohmann::json::exception& e) {
        // The schema admits only what the code above reads; this is a backstop.
        throw InputError(what + ": " + e.what());
    }
    return s;
}

nlohmann::json toJson(const Scene& scene) {
    json j = {{"format", kFormat}};

    json entries = json::array();
    for (const EntrySelector& e : scene.entries) {
        json k = json::object();
        if (!e.name.empty()) {
            k["name"] = e.name;
            if (e.version) k["version"] = *e.version;
        } else {
            k["query"] = e.query.is_object() ? e.query : json::object();
        }
        styleToJson(e.style, k);
        entries.push_back(k);
    }
    j["entries"] = entries;

    json cuts = json::array();
    for (const CutPlane& c : scene.cuts)
        cuts.push_back({{"point", toJson3(c.point)}, {"normal", toJson3(c.normal)}});
    j["cuts"] = cuts;

    const CameraSpec& c = scene.camera;
    json cam = {
        {"projection", c.projection == Projection::Orthographic ? "orthographic" : "perspective"},
        {"fov_deg", c.fovYDeg},
        {"height_mm", c.heightMm},
        {"zoom", c.zoom},
        {"near_mm", c.nearMm}};
    if (c.view == View::None) {
        cam["eye"] = toJson3(c.eye);
        cam["look_at"] = toJson3(c.lookAt);
        cam["up"] = toJson3(c.up);
    } else {
        cam["view"] = viewName(c.view);
    }
    j["camera"] = cam;

    const Light& l = scene.light;
    json light = {{"ambient", l.ambient},
                  {"diffuse", l.diffuse},
                  {"specular", l.specular},
                  {"shininess", l.shininess},
                  {"attenuation_mm", l.attenuationMm}};
    if (l.direction != glm::dvec3(0.0)) light["direction"] = toJson3(l.direction);
    j["light"] = light;

    const Quality& q = scene.quality;
    j["quality"] = {{"rays_per_pixel", q.raysPerPixel},
                    {"steps_per_voxel", q.stepsPerVoxel},
                    {"refine", q.refine},
                    {"mode", q.blocky ? "blocky" : "refined"}};

    j["image"] = {{"width", scene.image.width},
                  {"height", scene.image.height},
                  {"background", toJson3(scene.image.background)}};
    return j;
}

CutPlane parseCut(const std::string& textIn) {
    const std::string_view t = text::trim(textIn);
    const auto bad = [&](const std::string& why) -> InputError {
        return InputError("cut \"" + textIn + "\": " + why +
                          "; expected AXIS>MM or AXIS<MM with AXIS x, y or z and MM a finite "
                          "number of mm, such as \"z>120\" or \"x<-10.5\"");
    };
    if (t.empty()) throw bad("empty");
    const char axisChar = char(std::tolower(static_cast<unsigned char>(t.front())));
    if (axisChar != 'x' && axisChar != 'y' && axisChar != 'z')
        throw bad(std::string("the axis '") + t.front() + "' is not x, y or z");
    const int axis = axisChar - 'x';
    std::string_view rest = text::trim(t.substr(1));
    if (rest.empty() || (rest.front() != '>' && rest.front() != '<'))
        throw bad("the axis must be followed by > or <");
    const double sign = rest.front() == '>' ? 1.0 : -1.0;
    rest = text::trim(rest.substr(1));
    double mm = 0.0;
    try {
        mm = text::parseDouble(rest, "position");
    } catch (const InputError&) {
        throw bad("'" + std::string(rest) + "' is not a finite number");
    }
    if (std::abs(mm) > 1e9) throw bad("the position is beyond +-1e9 mm");
    CutPlane c;
    c.point = glm::dvec3(0.0);
    c.point[axis] = mm;
    c.normal = glm::dvec3(0.0);
    c.normal[axis] = sign;
    return c;
}

View parseView(const std::string& name) {
    const std::string n = text::lower(text::trim(name));
    for (View v :
         {View::Anterior, View::Posterior, View::Left, View::Right, View::Superior, View::Inferior})
        if (n == viewName(v)) return v;
    throw InputError("view \"" + name +
                     "\": expected anterior, posterior, left, right, superior or inferior");
}

const char* surfaceSourceName(SurfaceSource s) {
    switch (s) {
        case SurfaceSource::Ellipsoids:
            return "ellipsoids";
        case SurfaceSource::Threshold:
            return "threshold";
        case SurfaceSource::Mask:
            return "mask";
        case SurfaceSource::Auto:
            break;
    }
    return "auto";
}

const char* normalSourceName(NormalSource s) {
    switch (s) {
        case NormalSource::Colour:
            return "colour";
        case NormalSource::Scalar:
            return "scalar";
        case NormalSource::Mask:
            return "mask";
        case NormalSource::Auto:
            break;
    }
    return "auto";
}

const char* viewName(View view) {
    switch (view) {
        case View::Anterior:
            return "anterior";
        case View::Posterior:
            return "posterior";
        case View::Left:
            return "left";
        case View::Right:
            return "right";
        case View::Superior:
            return "superior";
        case View::Inferior:
            return "inferior";
        case View::None:
            break;
    }
    return "none";
}

}  // namespace cryoatlas::render
