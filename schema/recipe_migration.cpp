#include "schema/recipe_migration.h"

#include <string>

namespace cryoatlas::schema {

int recipeFormatOf(const nlohmann::json& document) {
    if (!document.is_object() || !document.contains("format") || !document["format"].is_string())
        return 0;
    const std::string f = document["format"].get<std::string>();
    const std::string prefix = "cryoatlas-recipe-";
    if (f.rfind(prefix, 0) != 0 || f.size() == prefix.size()) return 0;
    const std::string n = f.substr(prefix.size());
    if (n.find_first_not_of("0123456789") != std::string::npos || n.size() > 3) return 0;
    return std::stoi(n);
}

nlohmann::json migrateRecipe1To2(const nlohmann::json& r) {
    nlohmann::json out = {{"format", "cryoatlas-recipe-2"}, {"source", r.at("source")}};
    if (r.contains("object")) out["object"] = r["object"];
    nlohmann::json steps = nlohmann::json::array();

    const nlohmann::json& c = r.at("classifier");
    nlohmann::json classify = {{"op", "classify"}, {"mode", "replace"}};
    const std::string kind = c.at("kind").get<std::string>();
    if (kind == "threshold") {
        classify["threshold"] = {{"lo", c.at("lo")}, {"hi", c.at("hi")}};
    } else if (kind == "imported") {
        nlohmann::json imported = {{"file", c.at("file")}, {"hash", c.at("hash")},
                                   {"label", c.at("label")}};
        if (c.contains("layer")) imported["layer"] = c["layer"];
        if (c.contains("segment")) imported["segment"] = c["segment"];
        classify["imported"] = imported;
    } else {
        nlohmann::json classes = nlohmann::json::array();
        for (const auto& k : c.at("classes")) {
            nlohmann::json cls = {{"f", k.at("f")}};
            if (k.contains("label")) cls["label"] = k["label"];
            nlohmann::json outlines = nlohmann::json::array();
            for (const auto& o : k.at("outlines"))
                outlines.push_back({{"axis", "z"}, {"slice", o.at("z")}, {"polygon", o.at("polygon")}});
            cls["outlines"] = outlines;
            if (k.contains("ellipsoid")) cls["ellipsoid"] = k["ellipsoid"];
            classes.push_back(cls);
        }
        nlohmann::json ellipsoids = {{"classes", classes}};
        if (c.contains("method")) ellipsoids["method"] = c["method"];
        classify["ellipsoids"] = ellipsoids;
    }
    steps.push_back(classify);

    if (r.contains("region")) {
        const nlohmann::json& g = r["region"];
        if (g.contains("box"))
            steps.push_back({{"op", "region"},
                             {"box", {{"min", g["box"].at("min")}, {"max", g["box"].at("max")},
                                      {"unit", "voxel"}}}});
        else
            steps.push_back({{"op", "region"}, {"inside", g.at("inside")}});
    }
    for (const auto& m : r.value("morphology", nlohmann::json::array())) {
        nlohmann::json s = {{"op", m.at("op")}, {"radius", m.at("radius")}};
        if (m.contains("unit")) s["unit"] = m["unit"];
        if (m.contains("element")) s["element"] = m["element"];
        steps.push_back(s);
    }
    if (r.contains("components")) {
        nlohmann::json s = r["components"];
        s["op"] = "components";
        steps.push_back(s);
    }
    for (const auto& l : r.value("logical", nlohmann::json::array()))
        steps.push_back({{"op", "logical"}, {"operation", l.at("op")}, {"entry", l.at("entry")}});
    for (const auto& e : r.value("edits", nlohmann::json::array()))
        steps.push_back({{"op", "edit"},
                         {"mode", e.at("mode")},
                         {"polygon", {{"axis", "z"}, {"slice", e.at("z")}, {"points", e.at("polygon")}}}});
    out["steps"] = steps;
    return out;
}

}  // namespace cryoatlas::schema
