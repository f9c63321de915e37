// A recipe: the full, replayable description of one object (DESIGN.md section 3), format 2. It
// names its source by name and content hash (and any other source its outlines were drawn on),
// and lists steps, each one operation on the current mask, which starts empty: classify
// (ellipsoids from outlines and f, refitted on every run; a threshold interval; an imported
// label), combined with the mask by a mode; region; erode, dilate, open, close; margin; hollow;
// fill-holes; components; smooth; logical operations with other entries at pinned versions;
// edits (polygons on any plane, brush strokes); fill-between-slices. Any operation may come any
// number of times, in any order, which is how curators work: threshold, keep an island, fill its
// holes, close, subtract a neighbour, paint a correction, close again.
//
// Parsing checks the document against schema/recipe.schema.json first, so every structural error
// gets the schema's message with its path (steps[3].radius), then checks what a schema cannot
// (finite numbers, lo <= hi, boxes, outlines naming pinned sources). A format-1 document is
// checked against recipe-1.schema.json and converted by schema::migrateRecipe1To2 first; toJson
// always writes format 2.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "segment/brush.h"
#include "segment/colour_classifier.h"
#include "segment/components.h"
#include "segment/logical.h"
#include "segment/margin.h"
#include "segment/morphology.h"
#include "segment/slice_edit.h"
#include "segment/slice_plane.h"
#include "segment/threshold_classifier.h"

namespace cryoatlas::segment {

struct SourceRef {
    std::string name;
    std::string hash;  ///< content hash of the source's voxels (hashVolume)
    friend bool operator==(const SourceRef&, const SourceRef&) = default;
};

struct EntryRef {
    std::string name;
    int64_t version = 1;
    friend bool operator==(const EntryRef&, const EntryRef&) = default;
};

/// A polygon outlined on a slice of any axis, vertices in the slice's (u, v) voxel coordinates
/// (slice_plane.h), on the recipe's source or on another pinned colour source of the specimen.
struct Outline {
    SlicePlane plane;
    std::vector<glm::dvec2> polygon;
    std::string source;  ///< empty: the recipe's source; else a name in Recipe::sources
};

/// One ellipsoid of a colour class: refitted from the samples inside `outlines` with `f`.
struct ColourClassSpec {
    std::string label;
    double f = 3.0;
    std::vector<Outline> outlines;
    std::optional<Ellipsoid> recorded;  ///< the fit as recorded; a run checks that it matches
};

/// A label volume file on the source's grid, pinned by its content hash: the voxels of `label`
/// in `layer` (3D Slicer's layers for overlapping segments; 0 otherwise).
struct ImportedLabel {
    std::string file;     ///< absolute path
    std::string hash;     ///< SHA-256 of the file's bytes (hashFile)
    int64_t layer = 0;
    int64_t label = 1;
    std::string segment;  ///< the segment's name in the file, when it has one (informative)
};

/// How a classification meets the current mask: replace it, or union, intersect, subtract.
enum class CombineMode { Replace, Union, Intersect, Subtract };

struct ClassifyStep {
    CombineMode mode = CombineMode::Replace;
    enum class Kind { Ellipsoids, Threshold, Imported } kind = Kind::Ellipsoids;
    ClassifyMethod method = ClassifyMethod::Auto;  ///< Ellipsoids
    std::vector<ColourClassSpec> classes;          ///< Ellipsoids
    ThresholdInterval threshold;                   ///< Threshold
    ImportedLabel imported;                        ///< Imported
};

struct RegionStep {
    enum class Kind { VoxelBox, WorldBox, Inside, Sphere, Cylinder } kind = Kind::VoxelBox;
    VoxelIndex voxelMin{}, voxelMax{};  ///< VoxelBox: inclusive voxel corners
    glm::dvec3 a{0.0}, b{0.0};          ///< WorldBox: min, max; Sphere: a = centre; Cylinder: from, to (mm)
    double radius = 0;                  ///< Sphere, Cylinder (mm)
    EntryRef inside;                    ///< Inside
};

struct MorphologyStep {
    MorphologyOp op = MorphologyOp::Open;
    StructuringElement element;
};

struct MarginStep {
    double distanceMm = 0;  ///< > 0 grows, < 0 shrinks
};

struct HollowStep {
    double thicknessMm = 1;
    ShellSide side = ShellSide::Inside;
};

struct FillHolesStep {
    std::optional<int> axis;  ///< per-slice 2-D holes normal to this axis; none: 3-D holes
    Connectivity background = Connectivity::Face6;
};

struct ComponentsStep {
    ComponentChoice choice;
    /// min-size given in mm^3: converted to voxels with the voxel volume of the source when run
    /// (choice.minimumSize is then the smallest voxel count of at least this volume).
    std::optional<double> minVolumeMm3;
};

struct SmoothStep {
    enum class Method { Median, Gaussian } method = Method::Median;
    double radius = 1;                     ///< Median
    RadiusUnit unit = RadiusUnit::Voxels;  ///< Median
    double sigmaMm = 1;                    ///< Gaussian
};

struct LogicalStep {
    LogicalOp op = LogicalOp::Union;
    EntryRef entry;
};

struct EditStep {
    EditMode mode = EditMode::Add;
    enum class Kind { Polygon, Brush } kind = Kind::Polygon;
    SlicePlane plane;                  ///< Polygon
    std::vector<glm::dvec2> polygon;   ///< Polygon, (u, v) of the plane
    BrushStroke brush;                 ///< Brush; points in voxel coordinates, or mm (brushInMm)
    bool brushInMm = false;            ///< Brush points are world mm
};

struct FillBetweenStep {
    int axis = 2;
    EditMode mode = EditMode::Add;
    std::vector<Outline> outlines;  ///< key outlines (plane.axis == axis); empty: the mask's slices
};

using RecipeStep = std::variant<ClassifyStep, RegionStep, MorphologyStep, MarginStep, HollowStep,
                                FillHolesStep, ComponentsStep, SmoothStep, LogicalStep, EditStep,
                                FillBetweenStep>;

struct Recipe {
    std::string object;
    SourceRef source;
    std::vector<SourceRef> sources;  ///< other sources the outlines use, pinned
    std::vector<RecipeStep> steps;
    int readFormat = 2;              ///< the format it was read from (1 is converted on load)
};

/// "classify", "region", "open", "margin", ... : the op of a step as the schema names it.
std::string stepOp(const RecipeStep& step);
/// One line on what a step does: "classify replace: 2 colour classes", "open ball r=1 vox",
/// "margin +2 mm", "logical subtract fat@1 (resampled from ct)". Pure.
std::string describeStep(const RecipeStep& step);

/// "replace", "union", "intersect", "subtract" (and the inverse, InputError naming the valid).
std::string combineModeName(CombineMode mode);
CombineMode combineModeFromName(const std::string& name);

/// Parses and validates a recipe document of format 1 or 2. Throws InputError naming `what` (the
/// file), the step index and the offending field.
Recipe recipeFromJson(const nlohmann::json& document, const std::string& what);
/// Reads a recipe file (JSON). Throws InputError naming the file.
Recipe readRecipe(const std::string& path);
/// The canonical JSON form, format 2 (what parsing gives back; stored with every committed
/// version).
nlohmann::json toJson(const Recipe& recipe);

/// The classification boundary a renderer can locate a surface on: the recorded ellipsoids of
/// the classify steps that add voxels (mode replace or union), and the interval of the threshold
/// classification when the recipe has exactly one.
struct ClassifierBoundary {
    std::vector<Ellipsoid> ellipsoids;
    std::optional<ThresholdInterval> threshold;
};
ClassifierBoundary classifierBoundary(const Recipe& recipe);

/// The entries a recipe uses (its "inside" regions and logical operations), each once, in order.
std::vector<EntryRef> recipeDependencies(const Recipe& recipe);
/// The sources a recipe reads: its source, then the other pinned sources its outlines use.
std::vector<SourceRef> recipeSources(const Recipe& recipe);

}  // namespace cryoatlas::segment
