#include "segment/recipe.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/json_schema.h"
#include "schema/json_schemas.h"
#include "schema/recipe_migration.h"

namespace cryoatlas::segment {

namespace {

// 2^63: converting anything at or beyond it to int64 is undefined.
constexpr double kInt64Limit = 9223372036854775808.0;

double finite(const nlohmann::json& j, const std::string& field) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) throw InputError(field + " must be a finite number");
    return v;
}

glm::dvec3 point3(const nlohmann::json& j, const std::string& field) {
    return {finite(j[0], field), finite(j[1], field), finite(j[2], field)};
}

nlohmann::json toJson3(const glm::dvec3& p) { return {p.x, p.y, p.z}; }

std::vector<glm::dvec2> polygonFromJson(const nlohmann::json& j, const std::string& field) {
    std::vector<glm::dvec2> p;
    for (const auto& v : j) p.push_back({finite(v[0], field), finite(v[1], field)});
    return p;
}

nlohmann::json polygonToJson(const std::vector<glm::dvec2>& p) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : p) j.push_back({v.x, v.y});
    return j;
}

EntryRef entryFromJson(const nlohmann::json& j) {
    return {j.at("name").get<std::string>(), j.at("version").get<int64_t>()};
}

nlohmann::json entryToJson(const EntryRef& e) { return {{"name", e.name}, {"version", e.version}}; }

SourceRef sourceFromJson(const nlohmann::json& j) {
    return {j.at("name").get<std::string>(), j.at("hash").get<std::string>()};
}

nlohmann::json sourceToJson(const SourceRef& s) { return {{"name", s.name}, {"hash", s.hash}}; }

RadiusUnit unitFromJson(const nlohmann::json& j, const char* key = "unit") {
    return j.value(key, std::string("voxel")) == "mm" ? RadiusUnit::Millimetres : RadiusUnit::Voxels;
}

const char* unitName(RadiusUnit u) { return u == RadiusUnit::Millimetres ? "mm" : "voxel"; }

ElementShape elementFromName(const std::string& shape) {
    return shape == "6"    ? ElementShape::Face6
           : shape == "18" ? ElementShape::FaceEdge18
           : shape == "26" ? ElementShape::Full26
                           : ElementShape::Ball;
}

const char* elementName(ElementShape s) {
    switch (s) {
        case ElementShape::Face6: return "6";
        case ElementShape::FaceEdge18: return "18";
        case ElementShape::Full26: return "26";
        case ElementShape::Ball: return "ball";
    }
    return "ball";
}

Outline outlineFromJson(const nlohmann::json& o, const std::string& field) {
    Outline out;
    out.plane = {axisFromName(o.at("axis").get<std::string>()), o.at("slice").get<int64_t>()};
    out.polygon = polygonFromJson(o.at("polygon"), field + ".polygon");
    out.source = o.value("source", std::string());
    return out;
}

nlohmann::json outlineToJson(const Outline& o) {
    nlohmann::json j = {{"axis", axisName(o.plane.axis)},
                        {"slice", o.plane.index},
                        {"polygon", polygonToJson(o.polygon)}};
    if (!o.source.empty()) j["source"] = o.source;
    return j;
}

// ---- parsing, one function per op ----------------------------------------------------------

ClassifyStep classifyFromJson(const nlohmann::json& j) {
    ClassifyStep s;
    s.mode = combineModeFromName(j.value("mode", std::string("replace")));
    if (j.contains("threshold")) {
        s.kind = ClassifyStep::Kind::Threshold;
        s.threshold = {finite(j["threshold"]["lo"], "threshold.lo"),
                       finite(j["threshold"]["hi"], "threshold.hi")};
        validate(s.threshold);
    } else if (j.contains("imported")) {
        const auto& c = j["imported"];
        s.kind = ClassifyStep::Kind::Imported;
        s.imported.file = c["file"].get<std::string>();
        s.imported.hash = c["hash"].get<std::string>();
        s.imported.layer = c.value("layer", int64_t(0));
        s.imported.label = c["label"].get<int64_t>();
        s.imported.segment = c.value("segment", std::string());
    } else {
        const auto& e = j["ellipsoids"];
        s.kind = ClassifyStep::Kind::Ellipsoids;
        s.method = parseClassifyMethod(e.value("method", std::string("auto")));
        for (size_t i = 0; i < e["classes"].size(); ++i) {
            const auto& k = e["classes"][i];
            const std::string cf = "ellipsoids.classes[" + std::to_string(i) + "]";
            ColourClassSpec spec;
            spec.label = k.value("label", std::string());
            spec.f = finite(k["f"], cf + ".f");
            for (size_t o = 0; o < k["outlines"].size(); ++o)
                spec.outlines.push_back(
                    outlineFromJson(k["outlines"][o], cf + ".outlines[" + std::to_string(o) + "]"));
            if (k.contains("ellipsoid")) spec.recorded = ellipsoidFromJson(k["ellipsoid"]);
            s.classes.push_back(std::move(spec));
        }
    }
    return s;
}

RegionStep regionFromJson(const nlohmann::json& j) {
    RegionStep s;
    if (j.contains("box")) {
        const auto& b = j["box"];
        if (unitFromJson(b) == RadiusUnit::Millimetres) {
            s.kind = RegionStep::Kind::WorldBox;
            s.a = point3(b["min"], "box.min");
            s.b = point3(b["max"], "box.max");
            for (int k = 0; k < 3; ++k)
                if (s.a[k] > s.b[k])
                    throw InputError("box: min must be <= max on every axis");
        } else {
            s.kind = RegionStep::Kind::VoxelBox;
            for (size_t a = 0; a < 3; ++a) {
                const double lo = finite(b["min"][a], "box.min");
                const double hi = finite(b["max"][a], "box.max");
                // max is inclusive: max + 1 must not overflow.
                if (lo != std::floor(lo) || hi != std::floor(hi) || lo < 0 || hi < lo ||
                    !(hi < kInt64Limit - 1024))
                    throw InputError("box: voxel corners must be integers with 0 <= min "
                                     "<= max on every axis, and max below 2^63 - 1");
                s.voxelMin[a] = int64_t(lo);
                s.voxelMax[a] = int64_t(hi);
            }
        }
    } else if (j.contains("inside")) {
        s.kind = RegionStep::Kind::Inside;
        s.inside = entryFromJson(j["inside"]);
    } else if (j.contains("sphere")) {
        s.kind = RegionStep::Kind::Sphere;
        s.a = point3(j["sphere"]["centre"], "sphere.centre");
        s.radius = finite(j["sphere"]["radius"], "sphere.radius");
    } else {
        s.kind = RegionStep::Kind::Cylinder;
        s.a = point3(j["cylinder"]["from"], "cylinder.from");
        s.b = point3(j["cylinder"]["to"], "cylinder.to");
        s.radius = finite(j["cylinder"]["radius"], "cylinder.radius");
        if (s.a == s.b) throw InputError("cylinder: from and to must differ");
    }
    return s;
}

ComponentsStep componentsFromJson(const nlohmann::json& k) {
    ComponentsStep s;
    ComponentChoice& ch = s.choice;
    ch.connectivity = connectivityFromInt(k.value("connectivity", 26));
    const std::string select = k["select"].get<std::string>();
    auto requireField = [&](const char* name) {
        if (!k.contains(name))
            throw InputError(std::string(name) + " is required with select \"" + select + "\"");
    };
    if (select == "largest") {
        ch.mode = ComponentChoice::Mode::Largest;
    } else if (select == "n-largest") {
        requireField("count");
        ch.mode = ComponentChoice::Mode::NLargest;
        ch.count = k["count"].get<int64_t>();
    } else if (select == "min-size") {
        requireField("minSize");
        ch.mode = ComponentChoice::Mode::MinimumSize;
        const double v = finite(k["minSize"], "minSize");
        if (k.value("minSizeUnit", std::string("voxel")) == "mm3") {
            s.minVolumeMm3 = v;
        } else {
            if (v != std::floor(v) || v < 1 || !(v < kInt64Limit))
                throw InputError("minSize in voxels must be a whole number >= 1");
            ch.minimumSize = int64_t(v);
        }
    } else {
        requireField("seeds");
        ch.mode = select == "seeds" ? ComponentChoice::Mode::Seeds : ComponentChoice::Mode::RemoveSeeds;
        const bool mm = k.value("seedUnits", std::string("voxel")) == "mm";
        for (const auto& sj : k["seeds"]) {
            const glm::dvec3 p = point3(sj, "seeds");
            if (mm) {
                ch.worldSeeds.push_back(p);
                continue;
            }
            if (p != glm::floor(p) || !(std::abs(p.x) < kInt64Limit) ||
                !(std::abs(p.y) < kInt64Limit) || !(std::abs(p.z) < kInt64Limit))
                throw InputError("seeds in voxel units must be integers of magnitude "
                                 "below 2^63");
            ch.seeds.push_back({int64_t(p.x), int64_t(p.y), int64_t(p.z)});
        }
    }
    return s;
}

EditStep editFromJson(const nlohmann::json& j) {
    EditStep s;
    s.mode = j["mode"] == "remove" ? EditMode::Remove : EditMode::Add;
    if (j.contains("polygon")) {
        const auto& p = j["polygon"];
        s.kind = EditStep::Kind::Polygon;
        s.plane = {axisFromName(p["axis"].get<std::string>()), p["slice"].get<int64_t>()};
        s.polygon = polygonFromJson(p["points"], "polygon.points");
    } else {
        const auto& b = j["brush"];
        s.kind = EditStep::Kind::Brush;
        s.brush.radiusMm = finite(b["radius"], "brush.radius");
        for (const auto& p : b["points"]) s.brush.points.push_back(point3(p, "brush.points"));
        s.brushInMm = b.value("units", std::string("voxel")) == "mm";
        if (b.contains("axis")) s.brush.planeAxis = axisFromName(b["axis"].get<std::string>());
    }
    return s;
}

FillBetweenStep fillBetweenFromJson(const nlohmann::json& j) {
    FillBetweenStep s;
    s.axis = axisFromName(j["axis"].get<std::string>());
    s.mode = j.value("mode", std::string("add")) == "remove" ? EditMode::Remove : EditMode::Add;
    const auto outlines = j.value("outlines", nlohmann::json::array());
    for (size_t i = 0; i < outlines.size(); ++i) {
        Outline o;
        o.plane = {s.axis, outlines[i]["slice"].get<int64_t>()};
        o.polygon = polygonFromJson(outlines[i]["polygon"],
                                    "outlines[" + std::to_string(i) + "].polygon");
        s.outlines.push_back(std::move(o));
    }
    if (s.mode == EditMode::Remove && s.outlines.empty())
        throw InputError("mode \"remove\" needs outlines (the slices to remove between)");
    return s;
}

RecipeStep stepFromJson(const nlohmann::json& j) {
    const std::string op = j["op"].get<std::string>();
    if (op == "classify") return classifyFromJson(j);
    if (op == "region") return regionFromJson(j);
    if (op == "erode" || op == "dilate" || op == "open" || op == "close") {
        MorphologyStep s;
        s.op = morphologyOpFromName(op);
        s.element.shape = elementFromName(j.value("element", std::string("ball")));
        s.element.radius = finite(j["radius"], "radius");
        s.element.unit = unitFromJson(j);
        return s;
    }
    if (op == "margin") return MarginStep{finite(j["distance"], "distance")};
    if (op == "hollow")
        return HollowStep{finite(j["thickness"], "thickness"),
                          shellSideFromName(j.value("side", std::string("inside")))};
    if (op == "fill-holes") {
        FillHolesStep s;
        if (j.contains("axis")) s.axis = axisFromName(j["axis"].get<std::string>());
        s.background = connectivityFromInt(j.value("connectivity", 6));
        return s;
    }
    if (op == "components") return componentsFromJson(j);
    if (op == "smooth") {
        SmoothStep s;
        if (j["method"] == "median") {
            s.method = SmoothStep::Method::Median;
            if (j.contains("sigma")) throw InputError("sigma is for method \"gaussian\"");
            s.radius = j.contains("radius") ? finite(j["radius"], "radius") : 1.0;
            s.unit = unitFromJson(j);
            if (s.unit == RadiusUnit::Voxels && s.radius != std::floor(s.radius))
                throw InputError("radius in voxels must be a whole number for a median");
        } else {
            s.method = SmoothStep::Method::Gaussian;
            if (j.contains("radius") || j.contains("unit"))
                throw InputError("method \"gaussian\" takes sigma (mm), not radius");
            if (!j.contains("sigma"))
                throw InputError("sigma (mm) is required with method \"gaussian\"");
            s.sigmaMm = finite(j["sigma"], "sigma");
        }
        return s;
    }
    if (op == "logical")
        return LogicalStep{logicalOpFromName(j["operation"].get<std::string>()),
                           entryFromJson(j["entry"])};
    if (op == "edit") return editFromJson(j);
    return fillBetweenFromJson(j);
}

// ---- writing ---------------------------------------------------------------------------------

struct StepWriter {
    nlohmann::json operator()(const ClassifyStep& s) const {
        nlohmann::json j = {{"op", "classify"}, {"mode", combineModeName(s.mode)}};
        switch (s.kind) {
            case ClassifyStep::Kind::Threshold:
                j["threshold"] = {{"lo", s.threshold.lo}, {"hi", s.threshold.hi}};
                break;
            case ClassifyStep::Kind::Imported: {
                nlohmann::json c = {{"file", s.imported.file}, {"hash", s.imported.hash},
                                    {"layer", s.imported.layer}, {"label", s.imported.label}};
                if (!s.imported.segment.empty()) c["segment"] = s.imported.segment;
                j["imported"] = c;
                break;
            }
            case ClassifyStep::Kind::Ellipsoids: {
                nlohmann::json classes = nlohmann::json::array();
                for (const auto& c : s.classes) {
                    nlohmann::json outlines = nlohmann::json::array();
                    for (const auto& o : c.outlines) outlines.push_back(outlineToJson(o));
                    nlohmann::json k = {{"f", c.f}, {"outlines", outlines}};
                    if (!c.label.empty()) k["label"] = c.label;
                    if (c.recorded) k["ellipsoid"] = segment::toJson(*c.recorded);
                    classes.push_back(k);
                }
                j["ellipsoids"] = {{"method", std::string(classifyMethodName(s.method))},
                                   {"classes", classes}};
                break;
            }
        }
        return j;
    }
    nlohmann::json operator()(const RegionStep& s) const {
        nlohmann::json j = {{"op", "region"}};
        switch (s.kind) {
            case RegionStep::Kind::VoxelBox:
                j["box"] = {{"min", s.voxelMin}, {"max", s.voxelMax}, {"unit", "voxel"}};
                break;
            case RegionStep::Kind::WorldBox:
                j["box"] = {{"min", toJson3(s.a)}, {"max", toJson3(s.b)}, {"unit", "mm"}};
                break;
            case RegionStep::Kind::Inside: j["inside"] = entryToJson(s.inside); break;
            case RegionStep::Kind::Sphere:
                j["sphere"] = {{"centre", toJson3(s.a)}, {"radius", s.radius}};
                break;
            case RegionStep::Kind::Cylinder:
                j["cylinder"] = {{"from", toJson3(s.a)}, {"to", toJson3(s.b)}, {"radius", s.radius}};
                break;
        }
        return j;
    }
    nlohmann::json operator()(const MorphologyStep& s) const {
        return {{"op", morphologyOpName(s.op)},
                {"radius", s.element.radius},
                {"unit", unitName(s.element.unit)},
                {"element", elementName(s.element.shape)}};
    }
    nlohmann::json operator()(const MarginStep& s) const {
        return {{"op", "margin"}, {"distance", s.distanceMm}};
    }
    nlohmann::json operator()(const HollowStep& s) const {
        return {{"op", "hollow"}, {"thickness", s.thicknessMm}, {"side", shellSideName(s.side)}};
    }
    nlohmann::json operator()(const FillHolesStep& s) const {
        nlohmann::json j = {{"op", "fill-holes"}, {"connectivity", int(s.background)}};
        if (s.axis) j["axis"] = axisName(*s.axis);
        return j;
    }
    nlohmann::json operator()(const ComponentsStep& s) const {
        const ComponentChoice& c = s.choice;
        nlohmann::json k = {{"op", "components"}, {"connectivity", int(c.connectivity)}};
        auto seeds = [&] {
            nlohmann::json list = nlohmann::json::array();
            if (!c.worldSeeds.empty()) {
                k["seedUnits"] = "mm";
                for (const auto& p : c.worldSeeds) list.push_back(toJson3(p));
            } else {
                k["seedUnits"] = "voxel";
                for (const auto& p : c.seeds) list.push_back(p);
            }
            k["seeds"] = list;
        };
        switch (c.mode) {
            case ComponentChoice::Mode::Largest: k["select"] = "largest"; break;
            case ComponentChoice::Mode::NLargest:
                k["select"] = "n-largest";
                k["count"] = c.count;
                break;
            case ComponentChoice::Mode::MinimumSize:
                k["select"] = "min-size";
                if (s.minVolumeMm3) {
                    k["minSize"] = *s.minVolumeMm3;
                    k["minSizeUnit"] = "mm3";
                } else {
                    k["minSize"] = c.minimumSize;
                }
                break;
            case ComponentChoice::Mode::Seeds:
                k["select"] = "seeds";
                seeds();
                break;
            case ComponentChoice::Mode::RemoveSeeds:
                k["select"] = "remove-seeds";
                seeds();
                break;
        }
        return k;
    }
    nlohmann::json operator()(const SmoothStep& s) const {
        if (s.method == SmoothStep::Method::Gaussian)
            return {{"op", "smooth"}, {"method", "gaussian"}, {"sigma", s.sigmaMm}};
        return {{"op", "smooth"}, {"method", "median"}, {"radius", s.radius}, {"unit", unitName(s.unit)}};
    }
    nlohmann::json operator()(const LogicalStep& s) const {
        return {{"op", "logical"}, {"operation", logicalOpName(s.op)}, {"entry", entryToJson(s.entry)}};
    }
    nlohmann::json operator()(const EditStep& s) const {
        nlohmann::json j = {{"op", "edit"}, {"mode", s.mode == EditMode::Add ? "add" : "remove"}};
        if (s.kind == EditStep::Kind::Polygon) {
            j["polygon"] = {{"axis", axisName(s.plane.axis)},
                            {"slice", s.plane.index},
                            {"points", polygonToJson(s.polygon)}};
        } else {
            nlohmann::json points = nlohmann::json::array();
            for (const auto& p : s.brush.points) points.push_back(toJson3(p));
            j["brush"] = {{"radius", s.brush.radiusMm},
                          {"points", points},
                          {"units", s.brushInMm ? "mm" : "voxel"}};
            if (s.brush.planeAxis) j["brush"]["axis"] = axisName(*s.brush.planeAxis);
        }
        return j;
    }
    nlohmann::json operator()(const FillBetweenStep& s) const {
        nlohmann::json j = {{"op", "fill-between-slices"},
                            {"axis", axisName(s.axis)},
                            {"mode", s.mode == EditMode::Add ? "add" : "remove"}};
        if (!s.outlines.empty()) {
            j["outlines"] = nlohmann::json::array();
            for (const auto& o : s.outlines)
                j["outlines"].push_back({{"slice", o.plane.index}, {"polygon", polygonToJson(o.polygon)}});
        }
        return j;
    }
};

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

std::string entryName(const EntryRef& e) { return e.name + "@" + std::to_string(e.version); }

struct StepDescriber {
    std::string operator()(const ClassifyStep& s) const {
        std::string what;
        switch (s.kind) {
            case ClassifyStep::Kind::Ellipsoids:
                what = std::to_string(s.classes.size()) + " colour class" +
                       (s.classes.size() == 1 ? "" : "es");
                break;
            case ClassifyStep::Kind::Threshold:
                what = "threshold [" + formatNumber(s.threshold.lo) + ", " +
                       formatNumber(s.threshold.hi) + "]";
                break;
            case ClassifyStep::Kind::Imported:
                what = "imported label " + std::to_string(s.imported.label);
                break;
        }
        return "classify " + combineModeName(s.mode) + ": " + what;
    }
    std::string operator()(const RegionStep& s) const {
        switch (s.kind) {
            case RegionStep::Kind::VoxelBox: return "region box (voxels)";
            case RegionStep::Kind::WorldBox: return "region box (mm)";
            case RegionStep::Kind::Inside: return "region inside " + entryName(s.inside);
            case RegionStep::Kind::Sphere: return "region sphere r=" + formatNumber(s.radius) + " mm";
            case RegionStep::Kind::Cylinder:
                return "region cylinder r=" + formatNumber(s.radius) + " mm";
        }
        return "region";
    }
    std::string operator()(const MorphologyStep& s) const {
        return morphologyOpName(s.op) + " " + describe(s.element);
    }
    std::string operator()(const MarginStep& s) const {
        return std::string("margin ") + (s.distanceMm >= 0 ? "+" : "") + formatNumber(s.distanceMm) +
               " mm";
    }
    std::string operator()(const HollowStep& s) const {
        return "hollow " + formatNumber(s.thicknessMm) + " mm " + shellSideName(s.side);
    }
    std::string operator()(const FillHolesStep& s) const {
        return s.axis ? "fill-holes 2-D per " + axisName(*s.axis) + " slice" : "fill-holes 3-D";
    }
    std::string operator()(const ComponentsStep& s) const {
        switch (s.choice.mode) {
            case ComponentChoice::Mode::Largest: return "components largest";
            case ComponentChoice::Mode::NLargest:
                return "components " + std::to_string(s.choice.count) + " largest";
            case ComponentChoice::Mode::MinimumSize:
                return s.minVolumeMm3 ? "components >= " + formatNumber(*s.minVolumeMm3) + " mm^3"
                                      : "components >= " + std::to_string(s.choice.minimumSize) +
                                            " voxels";
            case ComponentChoice::Mode::Seeds: return "components at seeds";
            case ComponentChoice::Mode::RemoveSeeds: return "components minus seeded";
        }
        return "components";
    }
    std::string operator()(const SmoothStep& s) const {
        if (s.method == SmoothStep::Method::Gaussian)
            return "smooth gaussian sigma=" + formatNumber(s.sigmaMm) + " mm";
        return "smooth median r=" + formatNumber(s.radius) +
               (s.unit == RadiusUnit::Voxels ? " vox" : " mm");
    }
    std::string operator()(const LogicalStep& s) const {
        return "logical " + logicalOpName(s.op) + " " + entryName(s.entry);
    }
    std::string operator()(const EditStep& s) const {
        const std::string mode = s.mode == EditMode::Add ? "add" : "remove";
        if (s.kind == EditStep::Kind::Polygon)
            return "edit " + mode + " polygon " + axisName(s.plane.axis) + "=" +
                   std::to_string(s.plane.index);
        return "edit " + mode + " brush r=" + formatNumber(s.brush.radiusMm) + " mm" +
               (s.brush.planeAxis ? " (2-D)" : "");
    }
    std::string operator()(const FillBetweenStep& s) const {
        return "fill-between-slices " + axisName(s.axis) +
               (s.outlines.empty() ? "" : " (" + std::to_string(s.outlines.size()) + " outlines)");
    }
};

// Fields of format 1 that have become steps: a format-2 document that has them was written for
// the other format, which deserves a message of its own rather than "additional property".
constexpr const char* kFormat1Fields[] = {"classifier", "region", "morphology", "components",
                                          "logical", "edits"};

void checkSemantics(const Recipe& r, const std::string& what) {
    for (size_t i = 0; i < r.sources.size(); ++i) {
        if (r.sources[i].name == r.source.name)
            throw InputError(what + ": sources[" + std::to_string(i) + "] repeats the recipe's "
                             "source '" + r.source.name + "'");
        for (size_t k = 0; k < i; ++k)
            if (r.sources[k].name == r.sources[i].name)
                throw InputError(what + ": sources[" + std::to_string(i) + "] names '" +
                                 r.sources[i].name + "' twice");
    }
    auto known = [&](const std::string& name) {
        return std::any_of(r.sources.begin(), r.sources.end(),
                           [&](const SourceRef& s) { return s.name == name; });
    };
    for (size_t i = 0; i < r.steps.size(); ++i) {
        const auto* c = std::get_if<ClassifyStep>(&r.steps[i]);
        if (!c) continue;
        for (size_t k = 0; k < c->classes.size(); ++k)
            for (size_t o = 0; o < c->classes[k].outlines.size(); ++o) {
                const std::string& s = c->classes[k].outlines[o].source;
                if (!s.empty() && s != r.source.name && !known(s))
                    throw InputError(what + ": steps[" + std::to_string(i) +
                                     "] (classify): ellipsoids.classes[" + std::to_string(k) +
                                     "].outlines[" + std::to_string(o) + "].source '" + s +
                                     "' is not pinned in the recipe's sources (add {\"name\": \"" +
                                     s + "\", \"hash\": ...} to \"sources\")");
            }
    }
}

}  // namespace

std::string combineModeName(CombineMode mode) {
    switch (mode) {
        case CombineMode::Replace: return "replace";
        case CombineMode::Union: return "union";
        case CombineMode::Intersect: return "intersect";
        case CombineMode::Subtract: return "subtract";
    }
    return "replace";
}

CombineMode combineModeFromName(const std::string& name) {
    for (CombineMode m : {CombineMode::Replace, CombineMode::Union, CombineMode::Intersect,
                          CombineMode::Subtract})
        if (name == combineModeName(m)) return m;
    throw InputError("mode '" + name + "' is unknown; valid: replace, union, intersect, subtract");
}

std::string stepOp(const RecipeStep& step) {
    if (const auto* m = std::get_if<MorphologyStep>(&step)) return morphologyOpName(m->op);
    static const char* const names[] = {"classify", "region",     "morphology", "margin",
                                        "hollow",   "fill-holes", "components", "smooth",
                                        "logical",  "edit",       "fill-between-slices"};
    static_assert(std::size(names) == std::variant_size_v<RecipeStep>);
    return names[step.index()];
}

std::string describeStep(const RecipeStep& step) { return std::visit(StepDescriber{}, step); }

Recipe recipeFromJson(const nlohmann::json& document, const std::string& what) {
    const int format = schema::recipeFormatOf(document);
    nlohmann::json j;
    if (format == 1) {
        validateJson(document, schema::recipeFormat1Schema(), what);
        j = schema::migrateRecipe1To2(document);
    } else {
        if (format == 2 && document.is_object())
            for (const char* f : kFormat1Fields)
                if (document.contains(f))
                    throw InputError(what + ": '" + f + "' is a format-1 field, but the recipe is "
                                     "format \"cryoatlas-recipe-2\", where each operation is one "
                                     "entry of \"steps\" (schema/recipe.schema.json)");
        j = document;
    }
    validateJson(j, schema::recipeSchema(), what);
    Recipe r;
    r.readFormat = format;
    size_t index = 0;
    std::string field;
    try {
        r.object = j.value("object", std::string());
        r.source = sourceFromJson(j["source"]);
        for (const auto& s : j.value("sources", nlohmann::json::array()))
            r.sources.push_back(sourceFromJson(s));
        for (; index < j["steps"].size(); ++index) {
            const auto& s = j["steps"][index];
            field = "steps[" + std::to_string(index) + "] (" + s.value("op", std::string("?")) + ")";
            r.steps.push_back(stepFromJson(s));
        }
        field.clear();
    } catch (const nlohmann::json::exception& e) {
        throw InputError(what + ": " + field + (field.empty() ? "" : ": ") + e.what());
    } catch (const Error& e) {
        throw InputError(what + ": " + field + (field.empty() ? "" : ": ") + e.what());
    }
    checkSemantics(r, what);
    return r;
}

Recipe readRecipe(const std::string& path) {
    return recipeFromJson(readJsonFile(path, "recipe"), "recipe " + path);
}

nlohmann::json toJson(const Recipe& r) {
    nlohmann::json j = {{"format", "cryoatlas-recipe-2"}, {"source", sourceToJson(r.source)}};
    if (!r.object.empty()) j["object"] = r.object;
    if (!r.sources.empty()) {
        j["sources"] = nlohmann::json::array();
        for (const auto& s : r.sources) j["sources"].push_back(sourceToJson(s));
    }
    j["steps"] = nlohmann::json::array();
    for (const RecipeStep& s : r.steps) j["steps"].push_back(std::visit(StepWriter{}, s));
    return j;
}

ClassifierBoundary classifierBoundary(const Recipe& recipe) {
    ClassifierBoundary b;
    int thresholds = 0;
    for (const RecipeStep& s : recipe.steps) {
        const auto* c = std::get_if<ClassifyStep>(&s);
        if (!c) continue;
        if (c->kind == ClassifyStep::Kind::Threshold) {
            ++thresholds;
            b.threshold = c->threshold;
        }
        if (c->kind != ClassifyStep::Kind::Ellipsoids ||
            (c->mode != CombineMode::Replace && c->mode != CombineMode::Union))
            continue;
        if (c->mode == CombineMode::Replace) b.ellipsoids.clear();
        for (const auto& k : c->classes)
            if (k.recorded) b.ellipsoids.push_back(*k.recorded);
    }
    if (thresholds != 1) b.threshold.reset();
    return b;
}

std::vector<EntryRef> recipeDependencies(const Recipe& recipe) {
    std::vector<EntryRef> out;
    auto add = [&](const EntryRef& e) {
        if (std::find(out.begin(), out.end(), e) == out.end()) out.push_back(e);
    };
    for (const RecipeStep& s : recipe.steps) {
        if (const auto* g = std::get_if<RegionStep>(&s); g && g->kind == RegionStep::Kind::Inside)
            add(g->inside);
        if (const auto* l = std::get_if<LogicalStep>(&s)) add(l->entry);
    }
    return out;
}

std::vector<SourceRef> recipeSources(const Recipe& recipe) {
    std::vector<SourceRef> out{recipe.source};
    out.insert(out.end(), recipe.sources.begin(), recipe.sources.end());
    return out;
}

}  // namespace cryoatlas::segment
