#include "atlas/cli/samples_file.h"

#include "atlas/core/error.h"
#include "atlas/core/json_file.h"

namespace cryoatlas::cli {

nlohmann::json emptySamplesFile(const std::string& name, const std::string& hash) {
    return {{"format", "cryoatlas-samples-2"},
            {"source", {{"name", name}, {"hash", hash}}},
            {"outlines", nlohmann::json::array()},
            {"samples", nlohmann::json::array()}};
}

nlohmann::json readSamplesFile(const std::string& path) {
    nlohmann::json doc = readJsonFile(path, "samples file");
    const std::string where = "samples file " + path;
    const nlohmann::json format = doc.is_object() ? doc.value("format", nlohmann::json()) : nullptr;
    if (format != "cryoatlas-samples-1" && format != "cryoatlas-samples-2")
        throw InputError(where + " is not a cryoatlas samples file (made by 'cryoatlas sample "
                                 "--add-to'; format cryoatlas-samples-2)");
    const auto& src = doc.contains("source") ? doc["source"] : nlohmann::json();
    if (!src.is_object() || !src.contains("name") || !src["name"].is_string() ||
        !src.contains("hash") || !src["hash"].is_string())
        throw InputError(where + ": \"source\" must be {\"name\": string, \"hash\": string}");
    for (const char* key : {"outlines", "samples"})
        if (!doc.contains(key) || !doc[key].is_array())
            throw InputError(where + ": \"" + key + "\" must be an array");
    const bool format1 = format == "cryoatlas-samples-1";
    for (auto& o : doc["outlines"]) {
        if (format1 && o.is_object() && o.contains("z")) {
            o = {{"axis", "z"}, {"slice", o["z"]}, {"polygon", o.value("polygon", nlohmann::json())}};
        }
        const bool ok = o.is_object() && o.contains("axis") && o["axis"].is_string() &&
                        (o["axis"] == "x" || o["axis"] == "y" || o["axis"] == "z") &&
                        o.contains("slice") && o["slice"].is_number_integer() &&
                        o["slice"].get<int64_t>() >= 0 && o.contains("polygon") &&
                        o["polygon"].is_array() && o["polygon"].size() >= 3;
        if (!ok)
            throw InputError(where + ": an outline is not {\"axis\": \"x\"|\"y\"|\"z\", "
                                     "\"slice\": K >= 0, \"polygon\": [3 or more [u, v]]}");
        for (const auto& v : o["polygon"])
            if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
                throw InputError(where + ": an outline's polygon vertex is not [u, v]");
    }
    doc["format"] = "cryoatlas-samples-2";
    for (const auto& s : doc["samples"]) {
        bool ok = s.is_array() && s.size() == 3;
        for (size_t i = 0; ok && i < 3; ++i)
            ok = s[i].is_number_integer() && s[i].get<int64_t>() >= 0 && s[i].get<int64_t>() <= 255;
        if (!ok) throw InputError(where + ": a sample is not [r, g, b] with values 0..255");
    }
    return doc;
}

}  // namespace cryoatlas::cli
