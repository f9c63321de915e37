// Scene documents: parsing every field, defaults, the canonical form and its round trip, the cut
// shorthand and view names, and that every kind of bad value gives an InputError that names the
// field (and, for schema errors, quotes what a valid value looks like).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "atlas/core/error.h"
#include "render/scene.h"

namespace cryoatlas::render {
namespace {

using nlohmann::json;

constexpr double kTol = 1e-12;

json minimal() { return {{"format", "cryoatlas-scene-1"}, {"entries", {{{"name", "liver"}}}}}; }

json full() {
    return json::parse(R"({
      "format": "cryoatlas-scene-1",
      "description": "kidneys and bone, cut open",
      "defaults": {"surface": "ellipsoids", "opacity": 0.9},
      "entries": [
        {"name": "liver"},
        {"name": "kidney_left", "version": 2, "colour": [0.8, 0.3, 0.2], "opacity": 0.5},
        {"query": {"name": "vert*", "tags": ["bone"], "ontology": "FMA:7197", "under": "skeleton",
                   "overlaps": [-10, -20, -30, 10, 20, 30]},
         "surface": "threshold", "normal": "scalar", "colour": "texture",
         "texture_source": "rgb", "window": [200, 1500]}
      ],
      "cuts": ["z>120", {"point": [1, 2, 3], "normal": [0, 2, 0]}, "x < -10.5"],
      "camera": {"projection": "orthographic", "view": "left", "fov_deg": 40, "height_mm": 250,
                 "zoom": 1.5, "near_mm": 2.5},
      "light": {"direction": [0, 3, -4], "ambient": 0.1, "diffuse": 0.8, "specular": 0.3,
                "shininess": 50},
      "quality": {"rays_per_pixel": 4, "steps_per_voxel": 4, "refine": false, "mode": "blocky"},
      "image": {"width": 1024, "height": 768, "background": [0.1, 0.2, 0.3]}
    })");
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b) {
    EXPECT_NEAR(a.x, b.x, kTol);
    EXPECT_NEAR(a.y, b.y, kTol);
    EXPECT_NEAR(a.z, b.z, kTol);
}

void expectSameScene(const Scene& a, const Scene& b) {
    ASSERT_EQ(a.entries.size(), b.entries.size());
    for (size_t i = 0; i < a.entries.size(); ++i) {
        EXPECT_EQ(a.entries[i].name, b.entries[i].name) << i;
        EXPECT_EQ(a.entries[i].version, b.entries[i].version) << i;
        EXPECT_EQ(a.entries[i].query, b.entries[i].query) << i;
        EXPECT_TRUE(a.entries[i].style == b.entries[i].style) << i;
    }
    ASSERT_EQ(a.cuts.size(), b.cuts.size());
    for (size_t i = 0; i < a.cuts.size(); ++i) EXPECT_TRUE(a.cuts[i] == b.cuts[i]) << i;
    EXPECT_EQ(a.camera.projection, b.camera.projection);
    EXPECT_EQ(a.camera.view, b.camera.view);
    if (a.camera.view == View::None) {
        EXPECT_EQ(a.camera.eye, b.camera.eye);
        EXPECT_EQ(a.camera.lookAt, b.camera.lookAt);
        EXPECT_EQ(a.camera.up, b.camera.up);
    }
    EXPECT_EQ(a.camera.fovYDeg, b.camera.fovYDeg);
    EXPECT_EQ(a.camera.heightMm, b.camera.heightMm);
    EXPECT_EQ(a.camera.zoom, b.camera.zoom);
    EXPECT_EQ(a.camera.nearMm, b.camera.nearMm);
    EXPECT_EQ(a.light.attenuationMm, b.light.attenuationMm);
    EXPECT_EQ(a.light.direction, b.light.direction);
    EXPECT_EQ(a.light.ambient, b.light.ambient);
    EXPECT_EQ(a.light.diffuse, b.light.diffuse);
    EXPECT_EQ(a.light.specular, b.light.specular);
    EXPECT_EQ(a.light.shininess, b.light.shininess);
    EXPECT_EQ(a.quality.raysPerPixel, b.quality.raysPerPixel);
    EXPECT_EQ(a.quality.stepsPerVoxel, b.quality.stepsPerVoxel);
    EXPECT_EQ(a.quality.refine, b.quality.refine);
    EXPECT_EQ(a.quality.blocky, b.quality.blocky);
    EXPECT_EQ(a.image.width, b.image.width);
    EXPECT_EQ(a.image.height, b.image.height);
    EXPECT_EQ(a.image.background, b.image.background);
}

/// The message of the InputError that parsing `doc` throws ("" and a test failure if none).
std::string errorOf(const json& doc) {
    try {
        sceneFromJson(doc, "scene.json");
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
        return {};
    }
    ADD_FAILURE() << "accepted: " << doc.dump();
    return {};
}

TEST(Scene, MinimalDocumentTakesTheDefaults) {
    const Scene s = sceneFromJson(minimal(), "scene.json");
    ASSERT_EQ(s.entries.size(), 1u);
    EXPECT_EQ(s.entries[0].name, "liver");
    EXPECT_FALSE(s.entries[0].version);
    EXPECT_TRUE(s.entries[0].query.is_null());
    EXPECT_TRUE(s.entries[0].style == EntryStyle{});
    EXPECT_TRUE(s.cuts.empty());
    EXPECT_EQ(s.camera.projection, Projection::Perspective);
    EXPECT_EQ(s.camera.view, View::Anterior);
    EXPECT_EQ(s.camera.fovYDeg, 30.0);
    EXPECT_EQ(s.camera.heightMm, 0.0);
    EXPECT_EQ(s.camera.zoom, 1.0);
    EXPECT_EQ(s.light.direction, glm::dvec3(0.0));
    EXPECT_EQ(s.light.ambient, 0.25);
    EXPECT_EQ(s.light.diffuse, 0.75);
    EXPECT_EQ(s.light.specular, 0.2);
    EXPECT_EQ(s.light.shininess, 24.0);
    EXPECT_EQ(s.quality.raysPerPixel, 1);
    EXPECT_EQ(s.quality.stepsPerVoxel, 2.0);
    EXPECT_TRUE(s.quality.refine);
    EXPECT_FALSE(s.quality.blocky);
    EXPECT_EQ(s.image.width, 512);
    EXPECT_EQ(s.image.height, 512);
    EXPECT_EQ(s.image.background, glm::dvec3(0.0));
}

TEST(Scene, FullDocumentParsesEveryField) {
    const Scene s = sceneFromJson(full(), "scene.json");
    ASSERT_EQ(s.entries.size(), 3u);
    // Defaults apply to every entry; an entry's own fields win.
    const EntryStyle& liver = s.entries[0].style;
    EXPECT_EQ(liver.surface, SurfaceSource::Ellipsoids);
    EXPECT_EQ(liver.normal, NormalSource::Auto);
    EXPECT_TRUE(liver.texture);
    EXPECT_EQ(liver.opacity, 0.9);
    EXPECT_FALSE(liver.window);

    EXPECT_EQ(s.entries[1].name, "kidney_left");
    EXPECT_EQ(s.entries[1].version, 2);
    EXPECT_FALSE(s.entries[1].style.texture);
    EXPECT_EQ(s.entries[1].style.colour, glm::dvec3(0.8, 0.3, 0.2));
    EXPECT_EQ(s.entries[1].style.opacity, 0.5);
    EXPECT_EQ(s.entries[1].style.surface, SurfaceSource::Ellipsoids);

    const EntrySelector& bone = s.entries[2];
    EXPECT_TRUE(bone.name.empty());
    EXPECT_EQ(bone.query["name"], "vert*");
    EXPECT_EQ(bone.query["tags"], json::array({"bone"}));
    EXPECT_EQ(bone.query["ontology"], "FMA:7197");
    EXPECT_EQ(bone.query["under"], "skeleton");
    EXPECT_EQ(bone.query["overlaps"].size(), 6u);
    EXPECT_EQ(bone.style.surface, SurfaceSource::Threshold);
    EXPECT_EQ(bone.style.normal, NormalSource::Scalar);
    EXPECT_TRUE(bone.style.texture);
    EXPECT_EQ(bone.style.textureSource, "rgb");
    EXPECT_EQ(bone.style.opacity, 0.9);
    ASSERT_TRUE(bone.style.window);
    EXPECT_EQ(*bone.style.window, glm::dvec2(200, 1500));

    ASSERT_EQ(s.cuts.size(), 3u);
    expectNear(s.cuts[0].point, {0, 0, 120});
    expectNear(s.cuts[0].normal, {0, 0, 1});
    expectNear(s.cuts[1].point, {1, 2, 3});
    expectNear(s.cuts[1].normal, {0, 1, 0});  // normalised
    expectNear(s.cuts[2].point, {-10.5, 0, 0});
    expectNear(s.cuts[2].normal, {-1, 0, 0});

    EXPECT_EQ(s.camera.projection, Projection::Orthographic);
    EXPECT_EQ(s.camera.view, View::Left);
    EXPECT_EQ(s.camera.fovYDeg, 40.0);
    EXPECT_EQ(s.camera.heightMm, 250.0);
    EXPECT_EQ(s.camera.zoom, 1.5);

    expectNear(s.light.direction, {0, 0.6, -0.8});
    EXPECT_EQ(s.light.ambient, 0.1);
    EXPECT_EQ(s.light.diffuse, 0.8);
    EXPECT_EQ(s.light.specular, 0.3);
    EXPECT_EQ(s.light.shininess, 50.0);

    EXPECT_EQ(s.quality.raysPerPixel, 4);
    EXPECT_EQ(s.quality.stepsPerVoxel, 4.0);
    EXPECT_FALSE(s.quality.refine);
    EXPECT_TRUE(s.quality.blocky);

    EXPECT_EQ(s.image.width, 1024);
    EXPECT_EQ(s.image.height, 768);
    EXPECT_EQ(s.image.background, glm::dvec3(0.1, 0.2, 0.3));
}

TEST(Scene, NearPlaneAndHeadlightAttenuation) {
    // Absent: 0, which renders as before.
    const Scene plain = sceneFromJson(minimal(), "scene.json");
    EXPECT_EQ(plain.camera.nearMm, 0.0);
    EXPECT_EQ(plain.light.attenuationMm, 0.0);
    json doc = minimal();
    doc["camera"] = {{"eye", {1, 2, 3}}, {"look_at", {4, 5, 6}}, {"near_mm", 1.5}};
    doc["light"] = {{"ambient", 0.05}, {"attenuation_mm", 12}};
    const Scene s = sceneFromJson(doc, "scene.json");
    EXPECT_EQ(s.camera.nearMm, 1.5);
    EXPECT_EQ(s.light.attenuationMm, 12.0);
    EXPECT_EQ(s.light.direction, glm::dvec3(0.0));
    const json canonical = toJson(s);
    EXPECT_EQ(canonical["camera"]["near_mm"], 1.5);
    EXPECT_EQ(canonical["light"]["attenuation_mm"], 12.0);
    expectSameScene(s, sceneFromJson(canonical, "canonical"));
    // Zero attenuation goes with a directional light (it is the default).
    doc["light"] = {{"direction", {0, 1, 0}}, {"attenuation_mm", 0}};
    EXPECT_NO_THROW(sceneFromJson(doc, "scene.json"));
}

TEST(Scene, EyeAndLookAtGiveAnExplicitCamera) {
    json doc = minimal();
    doc["camera"] = {
        {"eye", {10, -400, 50}}, {"look_at", {10, 0, 50}}, {"up", {0, 0, 5}}, {"fov_deg", 60}};
    const Scene s = sceneFromJson(doc, "scene.json");
    EXPECT_EQ(s.camera.view, View::None);
    EXPECT_EQ(s.camera.eye, glm::dvec3(10, -400, 50));
    EXPECT_EQ(s.camera.lookAt, glm::dvec3(10, 0, 50));
    expectNear(s.camera.up, {0, 0, 1});
    EXPECT_EQ(s.camera.fovYDeg, 60.0);
    // Without "up", +z.
    doc["camera"].erase("up");
    expectNear(sceneFromJson(doc, "scene.json").camera.up, {0, 0, 1});
}

TEST(Scene, AnEmptyQuerySelectsEverything) {
    json doc = minimal();
    doc["entries"] = {{{"query", json::object()}}};
    const Scene s = sceneFromJson(doc, "scene.json");
    ASSERT_EQ(s.entries.size(), 1u);
    EXPECT_TRUE(s.entries[0].name.empty());
    EXPECT_EQ(s.entries[0].query, json::object());
}

TEST(Scene, CanonicalFormRoundTrips) {
    for (const json& doc : {minimal(), full()}) {
        const Scene a = sceneFromJson(doc, "scene.json");
        const json canonical = toJson(a);
        EXPECT_EQ(canonical["format"], "cryoatlas-scene-1");
        EXPECT_FALSE(canonical.contains("defaults"));
        const Scene b = sceneFromJson(canonical, "canonical");
        expectSameScene(a, b);
        EXPECT_EQ(toJson(b), canonical) << canonical.dump(2);
    }
    // An explicit camera, a headlight, and a default style written sparsely.
    json doc = minimal();
    doc["camera"] = {{"eye", {1, 2, 3}},
                     {"look_at", {4, 5, 6}},
                     {"up", {0, 1, 0}},
                     {"projection", "orthographic"}};
    const Scene a = sceneFromJson(doc, "scene.json");
    const json canonical = toJson(a);
    EXPECT_FALSE(canonical["camera"].contains("view"));
    EXPECT_FALSE(canonical["light"].contains("direction"));
    EXPECT_EQ(canonical["entries"][0], json({{"name", "liver"}}));
    expectSameScene(a, sceneFromJson(canonical, "canonical"));
}

TEST(Scene, ToJsonOfAHandBuiltSceneParses) {
    Scene s;
    EntrySelector e;
    e.name = "spleen";
    e.style.texture = false;
    e.style.colour = {0.25, 0.5, 1.0};
    e.style.normal = NormalSource::Mask;
    e.style.window = glm::dvec2(-100, 300);
    s.entries.push_back(e);
    s.cuts.push_back(parseCut("y>3"));
    s.camera.view = View::Superior;
    s.quality.raysPerPixel = 16;
    s.image.width = 7;
    expectSameScene(s, sceneFromJson(toJson(s), "canonical"));
}

TEST(Scene, CutShorthand) {
    struct Case {
        const char* text;
        glm::dvec3 point, normal;
    };
    for (const Case& c :
         {Case{"z>120", {0, 0, 120}, {0, 0, 1}}, Case{"x<-10.5", {-10.5, 0, 0}, {-1, 0, 0}},
          Case{"y > 3", {0, 3, 0}, {0, 1, 0}}, Case{"  Z <  +4e1 ", {0, 0, 40}, {0, 0, -1}},
          Case{"x>.5", {0.5, 0, 0}, {1, 0, 0}}, Case{"y<0", {0, 0, 0}, {0, -1, 0}}}) {
        const CutPlane p = parseCut(c.text);
        EXPECT_EQ(p.point, c.point) << c.text;
        EXPECT_EQ(p.normal, c.normal) << c.text;
        // The document form accepts the same text.
        json doc = minimal();
        doc["cuts"] = {c.text};
        EXPECT_TRUE(sceneFromJson(doc, "scene.json").cuts[0] == p) << c.text;
    }
    // A point on the removed side has dot(p - point, normal) > 0.
    const CutPlane z = parseCut("z>120");
    EXPECT_GT(glm::dot(glm::dvec3(0, 0, 121) - z.point, z.normal), 0.0);
    const CutPlane x = parseCut("x<-10");
    EXPECT_GT(glm::dot(glm::dvec3(-11, 0, 0) - x.point, x.normal), 0.0);
}

TEST(Scene, BadCutShorthandNamesTheTextAndTheValidForm) {
    for (const char* text : {"", "w>3", "z=3", "z>", "z>abc", "z>1e999", "z>nan", "z>3mm", ">3",
                             "z>>3", "xy>1", "z>1e10"}) {
        try {
            parseCut(text);
            ADD_FAILURE() << "accepted '" << text << "'";
        } catch (const InputError& e) {
            const std::string m = e.what();
            EXPECT_NE(m.find(std::string("\"") + text + "\""), std::string::npos) << m;
            EXPECT_NE(m.find("z>120"), std::string::npos) << m;
        }
    }
    // In a document, the message also names the cut's place.
    json doc = minimal();
    doc["cuts"] = {"z>1", "q>1"};
    const std::string m = errorOf(doc);
    EXPECT_NE(m.find("scene.json"), std::string::npos) << m;
    EXPECT_NE(m.find("cuts"), std::string::npos) << m;
    EXPECT_NE(m.find("AXIS>MM"), std::string::npos) << m;
}

TEST(Scene, ViewNames) {
    for (View v :
         {View::Anterior, View::Posterior, View::Left, View::Right, View::Superior, View::Inferior})
        EXPECT_EQ(parseView(viewName(v)), v);
    EXPECT_EQ(parseView(" Anterior "), View::Anterior);
    EXPECT_STREQ(viewName(View::None), "none");
    try {
        parseView("front");
        ADD_FAILURE() << "accepted 'front'";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("front"), std::string::npos) << m;
        EXPECT_NE(m.find("anterior, posterior, left, right, superior or inferior"),
                  std::string::npos)
            << m;
    }
    EXPECT_THROW(parseView("none"), InputError);
}

struct BadCase {
    const char* label;
    json patch;         ///< merged into the full document (JSON merge patch)
    const char* names;  ///< the message must contain this (the field)
};

TEST(Scene, EveryBadValueNamesItsField) {
    const json nan = std::numeric_limits<double>::quiet_NaN();
    const json inf = std::numeric_limits<double>::infinity();
    const auto entry = [](json e) { return json{{"entries", json::array({e})}}; };
    const std::vector<BadCase> cases = {
        {"format", {{"format", "cryoatlas-scene-2"}}, "format"},
        {"unknown key", {{"colour", "red"}}, "colour"},
        {"entries empty", {{"entries", json::array()}}, "entries"},
        {"entry neither", entry({{"opacity", 0.5}}), "entries"},
        {"entry both", entry({{"name", "a"}, {"query", json::object()}}), "entries"},
        {"version without name", entry({{"query", json::object()}, {"version", 2}}), "version"},
        {"version 0", entry({{"name", "a"}, {"version", 0}}), "version"},
        {"version 1.5", entry({{"name", "a"}, {"version", 1.5}}), "version"},
        {"bad name", entry({{"name", "a b"}}), "name"},
        {"unknown entry key", entry({{"name", "a"}, {"color", "texture"}}), "color"},
        {"surface", entry({{"name", "a"}, {"surface", "iso"}}), "surface"},
        {"normal", entry({{"name", "a"}, {"normal", "up"}}), "normal"},
        {"colour word", entry({{"name", "a"}, {"colour", "red"}}), "colour"},
        {"colour range", entry({{"name", "a"}, {"colour", {0, 1.5, 0}}}), "colour"},
        {"colour length", entry({{"name", "a"}, {"colour", {0, 1}}}), "colour"},
        {"texture source", entry({{"name", "a"}, {"texture_source", ""}}), "texture_source"},
        {"opacity 0", entry({{"name", "a"}, {"opacity", 0}}), "opacity"},
        {"opacity 1.5", entry({{"name", "a"}, {"opacity", 1.5}}), "opacity"},
        {"window empty", entry({{"name", "a"}, {"window", {5, 5}}}), "entries[0].window"},
        {"window length", entry({{"name", "a"}, {"window", {5}}}), "window"},
        {"defaults", {{"defaults", {{"opacity", -1}}}}, "opacity"},
        {"defaults window", {{"defaults", {{"window", {9, 1}}}}}, "defaults.window"},
        {"overlaps order", entry({{"query", {{"overlaps", {0, 0, 5, 1, 1, 1}}}}}),
         "entries[0].query.overlaps"},
        {"overlaps length", entry({{"query", {{"overlaps", {0, 0, 5}}}}}), "overlaps"},
        {"ontology", entry({{"query", {{"ontology", "FMA 7"}}}}), "ontology"},
        {"query key", entry({{"query", {{"deleted", true}}}}), "deleted"},
        {"tags", entry({{"query", {{"tags", {"a", "a"}}}}}), "tags"},
        {"cut normal zero",
         {{"cuts", {{{"point", {0, 0, 0}}, {"normal", {0, 0, 0}}}}}},
         "cuts[0].normal"},
        {"cut missing normal", {{"cuts", {{{"point", {0, 0, 0}}}}}}, "normal"},
        {"cut point huge", {{"cuts", {{{"point", {0, 1e10, 0}}, {"normal", {0, 0, 1}}}}}}, "point"},
        {"cut text", {{"cuts", {"z=1"}}}, "cuts"},
        {"cut number", {{"cuts", {3}}}, "cuts"},
        {"projection", {{"camera", {{"projection", "fisheye"}}}}, "projection"},
        {"view", {{"camera", {{"view", "front"}}}}, "view"},
        {"view and eye",
         {{"camera", {{"eye", {0, -9, 0}}, {"look_at", {0, 0, 0}}}}},  // full() has a view
         "camera"},
        {"eye without look_at", {{"camera", {{"view", nullptr}, {"eye", {0, -9, 0}}}}}, "look_at"},
        {"eye at look_at",
         {{"camera", {{"view", nullptr}, {"eye", {1, 2, 3}}, {"look_at", {1, 2, 3}}}}},
         "camera.look_at"},
        {"up parallel",
         {{"camera",
           {{"view", nullptr}, {"eye", {0, -9, 0}}, {"look_at", {0, 0, 0}}, {"up", {0, 3, 0}}}}},
         "camera.up"},
        {"up zero",
         {{"camera",
           {{"view", nullptr}, {"eye", {0, -9, 0}}, {"look_at", {0, 0, 0}}, {"up", {0, 0, 0}}}}},
         "camera.up"},
        {"fov 0", {{"camera", {{"fov_deg", 0}}}}, "fov_deg"},
        {"fov 170", {{"camera", {{"fov_deg", 170}}}}, "fov_deg"},
        {"height negative", {{"camera", {{"height_mm", -1}}}}, "height_mm"},
        {"zoom 0", {{"camera", {{"zoom", 0}}}}, "zoom"},
        {"zoom huge", {{"camera", {{"zoom", 1e300}}}}, "zoom"},
        {"near negative", {{"camera", {{"near_mm", -1}}}}, "near_mm"},
        {"near text", {{"camera", {{"near_mm", "2"}}}}, "near_mm"},
        {"attenuation negative",
         {{"light", {{"direction", nullptr}, {"attenuation_mm", -5}}}},
         "attenuation_mm"},
        {"attenuation with a direction", {{"light", {{"attenuation_mm", 5}}}},
         "light.attenuation_mm"},
        {"light zero", {{"light", {{"direction", {0, 0, 0}}}}}, "light.direction"},
        {"ambient", {{"light", {{"ambient", 2}}}}, "ambient"},
        {"shininess", {{"light", {{"shininess", 0}}}}, "shininess"},
        {"rays", {{"quality", {{"rays_per_pixel", 2}}}}, "rays_per_pixel"},
        {"steps 0", {{"quality", {{"steps_per_voxel", 0}}}}, "steps_per_voxel"},
        {"steps 65", {{"quality", {{"steps_per_voxel", 65}}}}, "steps_per_voxel"},
        {"refine", {{"quality", {{"refine", "yes"}}}}, "refine"},
        {"mode", {{"quality", {{"mode", "fast"}}}}, "mode"},
        {"width 0", {{"image", {{"width", 0}}}}, "width"},
        {"width 9000", {{"image", {{"width", 9000}}}}, "width"},
        {"height 1.5", {{"image", {{"height", 1.5}}}}, "height"},
        {"background", {{"image", {{"background", {0, 0, -0.1}}}}}, "background"},
        {"nan fov", {{"camera", {{"fov_deg", nan}}}}, "camera.fov_deg"},
        {"inf point",
         {{"cuts", {{{"point", {0, inf, 0}}, {"normal", {0, 0, 1}}}}}},
         "cuts[0].point[1]"},
        {"nan opacity", entry({{"name", "a"}, {"opacity", nan}}), "entries[0].opacity"},
    };
    for (const BadCase& c : cases) {
        json doc = full();
        doc.merge_patch(c.patch);
        const std::string m = errorOf(doc);
        EXPECT_EQ(m.rfind("scene.json: ", 0), 0u) << c.label << ": " << m;
        EXPECT_NE(m.find(c.names), std::string::npos) << c.label << ": " << m;
    }
}

TEST(Scene, SchemaErrorsQuoteWhatAValidValueLooksLike) {
    json doc = full();
    doc["camera"]["fov_deg"] = 200;
    std::string m = errorOf(doc);
    EXPECT_NE(m.find("(0, 170)"), std::string::npos) << m;
    doc = full();
    doc["entries"][0]["surface"] = "iso";
    m = errorOf(doc);
    EXPECT_NE(m.find("ellipsoids"), std::string::npos) << m;
    doc = full();
    doc["image"]["background"] = {0, 2, 0};
    m = errorOf(doc);
    EXPECT_NE(m.find("[0, 1]"), std::string::npos) << m;
    doc = minimal();
    doc["entries"] = json::array();
    m = errorOf(doc);
    EXPECT_NE(m.find("at least one"), std::string::npos) << m;
}

TEST(Scene, ShippedExampleScenesParseAndRoundTrip) {
    const std::filesystem::path dir =
        std::filesystem::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom";
    int count = 0;
    for (const auto& f : std::filesystem::directory_iterator(dir)) {
        const std::string name = f.path().filename().string();
        if (!name.ends_with(".scene.json")) continue;
        ++count;
        std::ifstream in(f.path());
        const json doc = json::parse(in);
        Scene a;
        ASSERT_NO_THROW(a = sceneFromJson(doc, name)) << name;
        expectSameScene(a, sceneFromJson(toJson(a), name));
    }
    if (count == 0) GTEST_SKIP() << "no example scenes in " << dir;
}

TEST(Scene, NotAnObject) {
    EXPECT_THROW(sceneFromJson(json::array(), "scene.json"), InputError);
    EXPECT_THROW(sceneFromJson(json("scene"), "scene.json"), InputError);
    EXPECT_THROW(sceneFromJson(json(), "scene.json"), InputError);
}

}  // namespace
}  // namespace cryoatlas::render
