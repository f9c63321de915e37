#include "segment/recipe.h"

#include <cmath>
#include <fstream>

#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/json_schema.h"
#include "schema/json_schemas.h"

namespace cryoatlas::segment {

namespace {

std::vector<glm::dvec2> polygonFromJson(const nlohmann::json& j) {
    std::vector<glm::dvec2> p;
    for (const auto& v : j) p.push_back({v[0].get<double>(), v[1].get<double>()});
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

StructuringElement elementFromJson(const nlohmann::json& j) {
    StructuringElement e;
    const std::string shape = j.value("element", std::string("ball"));
    e.shape = shape == "6" ? ElementShape::Face6
              : shape == "18" ? ElementShape::FaceEdge18
              : shape == "26" ? ElementShape::Full26
                              : ElementShape::Ball;
    e.radius = j.at("radius").get<double>();
    e.unit = j.value("unit", std::string("voxel")) == "mm" ? RadiusUnit::Millimetres
                                                           : RadiusUnit::Voxels;
    return e;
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

}  // namespace

Recipe recipeFromJson(const nlohmann::json& j, const std::string& what) {
    validateJson(j, schema::recipeFormat1Schema(), what);
    Recipe r;
    try {
        r.object = j.value("object", std::string());
        r.source = {j["source"]["name"].get<std::string>(), j["source"]["hash"].get<std::string>()};
        const auto& c = j["classifier"];
        if (c["kind"] == "imported") {
            r.classifierKind = Recipe::ClassifierKind::Imported;
            r.imported.file = c["file"].get<std::string>();
            r.imported.hash = c["hash"].get<std::string>();
            r.imported.layer = c.value("layer", int64_t(0));
            r.imported.label = c["label"].get<int64_t>();
            r.imported.segment = c.value("segment", std::string());
            if (j.contains("region") && j["region"].contains("box"))
                throw InputError(what + ": region.box does not apply to an imported label "
                                        "volume; use region.inside, or edit the file");
        } else if (c["kind"] == "threshold") {
            r.classifierKind = Recipe::ClassifierKind::Threshold;
            r.threshold = {c["lo"].get<double>(), c["hi"].get<double>()};
            validate(r.threshold);
        } else {
            r.classifierKind = Recipe::ClassifierKind::Ellipsoids;
            r.method = parseClassifyMethod(c.value("method", std::string("auto")));
            for (const auto& k : c["classes"]) {
                ColourClassSpec spec;
                spec.label = k.value("label", std::string());
                spec.f = k["f"].get<double>();
                for (const auto& o : k["outlines"])
                    spec.outlines.push_back({o["z"].get<int64_t>(), polygonFromJson(o["polygon"])});
                if (k.contains("ellipsoid")) spec.recorded = ellipsoidFromJson(k["ellipsoid"]);
                r.classes.push_back(std::move(spec));
            }
        }
        if (j.contains("region")) {
            const auto& g = j["region"];
            if (g.contains("box")) {
                VoxelBox b;
                for (int a = 0; a < 3; ++a) {
                    const int64_t lo = g["box"]["min"][size_t(a)].get<int64_t>();
                    const int64_t hi = g["box"]["max"][size_t(a)].get<int64_t>();
                    // max is inclusive: max + 1 must not overflow.
                    if (lo < 0 || hi < lo || hi == INT64_MAX)
                        throw InputError(what + ": region.box: min must be >= 0 and <= max on "
                                         "every axis, and max below 2^63 - 1");
                    b.begin[a] = lo;
                    b.end[a] = hi + 1;
                }
                r.regionBox = b;
            } else {
                r.regionInside = entryFromJson(g["inside"]);
            }
        }
        for (const auto& m : j.value("morphology", nlohmann::json::array()))
            r.morphology.push_back({morphologyOpFromName(m["op"].get<std::string>()), elementFromJson(m)});
        if (j.contains("components")) {
            const auto& k = j["components"];
            const Connectivity conn = connectivityFromInt(k.value("connectivity", 26));
            const std::string select = k["select"].get<std::string>();
            if (select == "largest") {
                r.components = ComponentChoice::largest(conn);
            } else if (select == "min-size") {
                if (!k.contains("minSize"))
                    throw InputError(what + ": components.minSize is required with select "
                                     "\"min-size\"");
                r.components = ComponentChoice::atLeast(k["minSize"].get<int64_t>(), conn);
            } else {
                if (!k.contains("seeds"))
                    throw InputError(what + ": components.seeds is required with select \"seeds\"");
                const bool mm = k.value("seedUnits", std::string("voxel")) == "mm";
                ComponentChoice ch;
                ch.connectivity = conn;
                ch.mode = ComponentChoice::Mode::Seeds;
                for (const auto& s : k["seeds"]) {
                    const glm::dvec3 p(s[0].get<double>(), s[1].get<double>(), s[2].get<double>());
                    if (mm) {
                        ch.worldSeeds.push_back(p);
                    } else {
                        // 2^63: converting anything at or beyond it to int64 is undefined.
                        const double limit = 9223372036854775808.0;
                        if (p != glm::floor(p) || !(std::abs(p.x) < limit) ||
                            !(std::abs(p.y) < limit) || !(std::abs(p.z) < limit))
                            throw InputError(what + ": components.seeds in voxel units must be "
                                             "integers of magnitude below 2^63");
                        ch.seeds.push_back({int64_t(p.x), int64_t(p.y), int64_t(p.z)});
                    }
                }
                r.components = ch;
            }
        }
        for (const auto& l : j.value("logical", nlohmann::json::array()))
            r.logical.push_back({logicalOpFromName(l["op"].get<std::string>()), entryFromJson(l["entry"])});
        for (const auto& e : j.value("edits", nlohmann::json::array())) {
            SliceEdit edit;
            edit.z = e["z"].get<int64_t>();
            edit.mode = e["mode"] == "remove" ? EditMode::Remove : EditMode::Add;
            edit.polygon = polygonFromJson(e["polygon"]);
            r.edits.push_back(std::move(edit));
        }
    } catch (const nlohmann::json::exception& e) {
        throw InputError(what + ": " + e.what());
    } catch (const UsageError& e) {
        throw InputError(what + ": " + e.what());
    } catch (const InputError& e) {
        const std::string m = e.what();
        throw InputError(m.rfind(what, 0) == 0 ? m : what + ": " + m);
    }
    return r;
}

Recipe readRecipe(const std::string& path) {
    return recipeFromJson(readJsonFile(path, "recipe"), "recipe " + path);
}

nlohmann::json toJson(const Recipe& r) {
    nlohmann::json j = {{"format", "cryoatlas-recipe-1"},
                        {"source", {{"name", r.source.name}, {"hash", r.source.hash}}}};
    if (!r.object.empty()) j["object"] = r.object;
    if (r.classifierKind == Recipe::ClassifierKind::Imported) {
        j["classifier"] = {{"kind", "imported"},
                           {"file", r.imported.file},
                           {"hash", r.imported.hash},
                           {"layer", r.imported.layer},
                           {"label", r.imported.label}};
        if (!r.imported.segment.empty()) j["classifier"]["segment"] = r.imported.segment;
    } else if (r.classifierKind == Recipe::ClassifierKind::Threshold) {
        j["classifier"] = {{"kind", "threshold"}, {"lo", r.threshold.lo}, {"hi", r.threshold.hi}};
    } else {
        nlohmann::json classes = nlohmann::json::array();
        for (const auto& c : r.classes) {
            nlohmann::json outlines = nlohmann::json::array();
            for (const auto& o : c.outlines) outlines.push_back({{"z", o.z}, {"polygon", polygonToJson(o.polygon)}});
            nlohmann::json k = {{"f", c.f}, {"outlines", outlines}};
            if (!c.label.empty()) k["label"] = c.label;
            if (c.recorded) k["ellipsoid"] = segment::toJson(*c.recorded);
            classes.push_back(k);
        }
        j["classifier"] = {{"kind", "ellipsoids"},
                           {"method", std::string(classifyMethodName(r.method))},
                           {"classes", classes}};
    }
    if (r.regionBox)
        j["region"] = {{"box", {{"min", r.regionBox->begin},
                                {"max", {r.regionBox->end[0] - 1, r.regionBox->end[1] - 1,
                                         r.regionBox->end[2] - 1}}}}};
    if (r.regionInside) j["region"] = {{"inside", entryToJson(*r.regionInside)}};
    if (!r.morphology.empty()) {
        j["morphology"] = nlohmann::json::array();
        for (const auto& m : r.morphology)
            j["morphology"].push_back({{"op", morphologyOpName(m.op)},
                                       {"radius", m.element.radius},
                                       {"unit", m.element.unit == RadiusUnit::Millimetres ? "mm" : "voxel"},
                                       {"element", elementName(m.element.shape)}});
    }
    if (r.components) {
        const ComponentChoice& c = *r.components;
        nlohmann::json k = {{"connectivity", int(c.connectivity)}};
        switch (c.mode) {
            case ComponentChoice::Mode::Largest: k["select"] = "largest"; break;
            case ComponentChoice::Mode::MinimumSize:
                k["select"] = "min-size";
                k["minSize"] = c.minimumSize;
                break;
            case ComponentChoice::Mode::Seeds: {
                k["select"] = "seeds";
                nlohmann::json seeds = nlohmann::json::array();
                if (!c.worldSeeds.empty()) {
                    k["seedUnits"] = "mm";
                    for (const auto& s : c.worldSeeds) seeds.push_back({s.x, s.y, s.z});
                } else {
                    k["seedUnits"] = "voxel";
                    for (const auto& s : c.seeds) seeds.push_back(s);
                }
                k["seeds"] = seeds;
                break;
            }
        }
        j["components"] = k;
    }
    if (!r.logical.empty()) {
        j["logical"] = nlohmann::json::array();
        for (const auto& l : r.logical)
            j["logical"].push_back({{"op", logicalOpName(l.op)}, {"entry", entryToJson(l.entry)}});
    }
    if (!r.edits.empty()) {
        j["edits"] = nlohmann::json::array();
        for (const auto& e : r.edits)
            j["edits"].push_back({{"z", e.z},
                                  {"mode", e.mode == EditMode::Add ? "add" : "remove"},
                                  {"polygon", polygonToJson(e.polygon)}});
    }
    return j;
}

}  // namespace cryoatlas::segment
