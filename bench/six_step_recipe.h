// The 6-step recipe of the scale benchmarks (bench_scale, bench_mpi), on a phantom of any size:
// the liver's colour class (examples/phantom/liver.recipe.json's outlines scaled to the grid),
// open, the largest component, 3-D holes, close, and minus another entry, "box" (the same colour
// in a box at the centre, dilated), which has to be committed first.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace cryoatlas::bench {

// examples/phantom/liver.recipe.json's colour class with its outlines scaled from the default
// 192 x 192 x 128 phantom to `size` (the field of view is the same).
inline nlohmann::json scaledLiverClass(const int64_t size[3]) {
    std::ifstream f(std::string(CRYOATLAS_SOURCE_DIR) + "/examples/phantom/liver.recipe.json");
    nlohmann::json classify = nlohmann::json::parse(f)["steps"][0];
    const double s[3] = {double(size[0]) / 192, double(size[1]) / 192, double(size[2]) / 128};
    for (auto& o : classify["ellipsoids"]["classes"][0]["outlines"]) {
        o["slice"] = std::llround((o["slice"].get<double>() + 0.5) * s[2] - 0.5);
        for (auto& p : o["polygon"])
            p = {(p[0].get<double>() + 0.5) * s[0] - 0.5, (p[1].get<double>() + 0.5) * s[1] - 0.5};
    }
    return classify;
}

inline void writeJson(const std::filesystem::path& path, const nlohmann::json& doc) {
    std::ofstream(path) << doc.dump(1);
}

/// The content hash of the atlas's first source, from `cryoatlas info --json`.
inline std::string atlasSourceHash(const std::string& bin, const std::filesystem::path& atlas) {
    std::FILE* p = ::popen((bin + " info '" + atlas.string() + "' --json").c_str(), "r");
    std::string out;
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    return nlohmann::json::parse(out)["sources"][0]["contentHash"].get<std::string>();
}

struct SixStepRecipe {
    std::filesystem::path box;  ///< commit first, as entry "box"
    std::filesystem::path six;
};

/// Writes both recipes under `dir`, for a source "rgb" of `size` with `sourceHash`.
inline SixStepRecipe writeSixStepRecipe(const std::filesystem::path& dir, const int64_t size[3],
                                        const std::string& sourceHash) {
    const nlohmann::json colour = scaledLiverClass(size);
    const nlohmann::json source = {{"name", "rgb"}, {"hash", sourceHash}};
    writeJson(dir / "box.recipe.json",
              {{"format", "cryoatlas-recipe-2"}, {"object", "box"}, {"source", source},
               {"steps",
                {colour,
                 {{"op", "region"},
                  {"box", {{"min", {size[0] / 3, size[1] / 3, size[2] / 3}},
                           {"max", {size[0] / 2, size[1] / 2, size[2] / 3 + size[2] / 10}}}}},
                 {{"op", "dilate"}, {"radius", 1}}}}});
    writeJson(dir / "six.recipe.json",
              {{"format", "cryoatlas-recipe-2"}, {"object", "liver colour"}, {"source", source},
               {"steps",
                {colour,
                 {{"op", "open"}, {"radius", 1}},
                 {{"op", "components"}, {"connectivity", 6}, {"select", "largest"}},
                 {{"op", "fill-holes"}},
                 {{"op", "close"}, {"radius", 1}},
                 {{"op", "logical"}, {"operation", "subtract"}, {"entry", {{"name", "box"}, {"version", 1}}}}}}});
    return {dir / "box.recipe.json", dir / "six.recipe.json"};
}

}  // namespace cryoatlas::bench
