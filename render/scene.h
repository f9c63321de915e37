// A scene: what to render and how, as the user wrote it (schema/scene.schema.json), before any
// data is loaded. Entries are chosen by name, name@version or an `ls`-style query; the caller (the
// CLI, which knows the atlas) resolves those selectors into RenderEntry values (render_entry.h),
// so render never needs the store. Everything is in world millimetres; colours are sRGB in [0, 1].
//
// Per entry (or for all, through "defaults"): where its surface comes from (the colour ellipsoid
// set of its recipe, its CT/MRI threshold, or the mask itself), where its normal comes from (the
// colour gradients, the scalar gradient, or the mask), its colour (the real tissue colour at the
// surface, "texture", or an artificial colour) and its opacity. Cut planes remove the half-space
// in front of them; the camera is perspective or orthographic, placed by eye/look-at or by a named
// anatomical view that frames the selected entries; one light; the image size; and the quality
// settings that trade time for error (bench/render.cpp measures that trade).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace cryoatlas::render {

/// Where an entry's surface is located inside the bracket of the last outside and first inside
/// sample. Auto: the threshold for a CT/MRI threshold recipe, else the filtered mask's 0.5
/// crossing (render_entry.h resolveSources says why).
enum class SurfaceSource { Auto, Ellipsoids, Threshold, Mask };
/// Where the normal comes from. Auto: the scalar gradient for a threshold surface, else the
/// filtered mask's gradient.
enum class NormalSource { Auto, Colour, Scalar, Mask };

struct EntryStyle {
    SurfaceSource surface = SurfaceSource::Auto;
    NormalSource normal = NormalSource::Auto;
    bool texture = true;               ///< true: the real colour at the surface; false: `colour`
    glm::dvec3 colour{0.8, 0.8, 0.8};  ///< sRGB [0, 1], used when !texture (or nothing to texture)
    std::string textureSource;         ///< RGB source to texture from; "" = the atlas's RGB source
    double opacity = 1.0;              ///< (0, 1]; below 1 the entry composites front to back
    /// CT/MRI grey window [lo, hi] in the volume's units, for cut faces and untextured scalar
    /// entries; nullopt = the voxel type's default (uint8 0..255, uint16 0..4095, float
    /// -1024..3071).
    std::optional<glm::dvec2> window;
    friend bool operator==(const EntryStyle&, const EntryStyle&) = default;
};

/// One "entries" item. Exactly one of `name` and `query` is set.
struct EntrySelector {
    std::string name;               ///< an entry name
    std::optional<int64_t> version; ///< with name: that version (default: the newest)
    /// An `ls` query: {"name": glob, "tags": [..], "ontology": id, "under": name,
    /// "overlaps": [x0,y0,z0,x1,y1,z1] mm}; empty when `name` is set.
    nlohmann::json query;
    EntryStyle style;               ///< defaults overlaid with this item's own fields
};

/// A cut plane: the half-space {p : dot(p - point, normal) > 0} is removed.
struct CutPlane {
    glm::dvec3 point{0.0};   ///< mm
    glm::dvec3 normal{0.0, 0.0, 1.0};  ///< unit, pointing into the removed half-space
    friend bool operator==(const CutPlane&, const CutPlane&) = default;
};

enum class Projection { Perspective, Orthographic };
/// Named anatomical views (the atlas world is +x patient left, +y posterior, +z superior).
enum class View { None, Anterior, Posterior, Left, Right, Superior, Inferior };

struct CameraSpec {
    Projection projection = Projection::Perspective;
    View view = View::Anterior;      ///< None: use eye / lookAt / up as given
    glm::dvec3 eye{0.0, -500.0, 0.0};   ///< mm (with View::None)
    glm::dvec3 lookAt{0.0};             ///< mm (with View::None)
    glm::dvec3 up{0.0, 0.0, 1.0};
    double fovYDeg = 30.0;              ///< perspective, vertical field of view, (0, 170)
    double heightMm = 0.0;              ///< orthographic image height; 0 = fit the entries
    double zoom = 1.0;                  ///< named views: > 1 moves closer
    /// Rays start on the near plane, this many mm in front of the eye (along the view
    /// direction), so an eye inside a wall sees past it; 0 = at the eye. A ray that starts inside
    /// an entry shows a cut face there, as at a cut plane.
    double nearMm = 0.0;
};

struct Light {
    /// Direction the light travels, world; zero = a headlight along each ray.
    glm::dvec3 direction{0.0};
    double ambient = 0.25, diffuse = 0.75, specular = 0.2, shininess = 24.0;
    /// Headlight only: the diffuse and specular terms fall as 1 / (1 + (d / attenuationMm)^2)
    /// with the hit's distance d in mm along the ray, so near walls are bright and far ones
    /// dark; ambient does not fall. 0 = no attenuation.
    double attenuationMm = 0.0;
};

struct Quality {
    int raysPerPixel = 1;         ///< 1, 4, 9 or 16 (stratified n x n)
    double stepsPerVoxel = 2.0;   ///< samples per voxel along the ray, in (0, 64]
    bool refine = true;           ///< sub-voxel refinement in the bracket
    bool blocky = false;          ///< voxel faces, no interpolation at all (the baseline)
};

struct ImageSpec {
    int width = 512, height = 512;
    glm::dvec3 background{0.0, 0.0, 0.0};  ///< sRGB [0, 1]
};

struct Scene {
    std::vector<EntrySelector> entries;
    std::vector<CutPlane> cuts;
    CameraSpec camera;
    Light light;
    Quality quality;
    ImageSpec image;
};

/// Parses and validates a scene document (format "cryoatlas-scene-1") against
/// schema/scene.schema.json, then checks what a schema cannot (unit-length normals after
/// normalising a non-zero vector, eye != lookAt, up not parallel to the view direction, light
/// attenuation only with a headlight). Throws
/// InputError "<what>: <path>: <reason>" on the first problem.
Scene sceneFromJson(const nlohmann::json& document, const std::string& what);
/// The canonical JSON form (parsing it gives the same Scene).
nlohmann::json toJson(const Scene& scene);
/// Parses a cut shorthand: "z>120" removes z > 120 mm, "x<-10" removes x < -10 mm (axis x, y or
/// z, then > or <, then a finite number of mm). Throws InputError naming the text otherwise.
CutPlane parseCut(const std::string& text);
/// "anterior", ... ; InputError listing the valid names otherwise.
View parseView(const std::string& name);
const char* viewName(View view);
/// "auto", "ellipsoids", "threshold", "mask" (the scene's names).
const char* surfaceSourceName(SurfaceSource source);
/// "auto", "colour", "scalar", "mask".
const char* normalSourceName(NormalSource source);

}  // namespace cryoatlas::render
