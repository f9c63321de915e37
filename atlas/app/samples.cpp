#include "atlas/app/samples.h"

#include <algorithm>
#include <map>

#include "atlas/app/atlas_resolver.h"
#include "atlas/core/error.h"
#include "segment/samples.h"

namespace cryoatlas::app {

SampleSet sampleOutlines(const store::Atlas& atlas, AtlasResolver& resolver,
                         const std::string& source, const std::vector<segment::Outline>& outlines) {
    const store::SourceRecord s = atlas.source(source);
    if (s.voxelType != VoxelType::Rgb8)
        throw UsageError("source '" + s.name + "' is " + std::string(voxelTypeName(s.voxelType)) +
                             "; colour samples need an rgb source (thresholds need no samples)",
                         "source");
    SampleSet out;
    out.source = {s.name, s.contentHash};
    out.outlines = outlines;
    const auto& rgb = std::get<Volume<Rgb8>>(resolver.source(out.source));
    for (size_t i = 0; i < outlines.size(); ++i) {
        const auto part = segment::collectSamples(
            rgb, {outlines[i]}, outlines.size() == 1 ? "outline" : "outline " + std::to_string(i));
        out.perOutline.push_back(int64_t(part.size()));
        out.triples.insert(out.triples.end(), part.begin(), part.end());
    }
    return out;
}

FitReport fitSamples(const SampleSet& samples, double f) {
    FitReport r;
    r.fit = segment::fitEllipsoid(samples.triples, f);
    for (int p = 0; p < 3; ++p) {
        const glm::ivec2 c = segment::fitPlotChannels(p);
        r.shadows[p] = segment::projectEllipsoid(r.fit.ellipsoid, c.x, c.y);
    }
    return r;
}

nlohmann::json toJson(const FitReport& r, const SampleSet& s, size_t maxTriples) {
    nlohmann::json doc = segment::toJson(r.fit);
    nlohmann::json shadows = nlohmann::json::array();
    for (int p = 0; p < 3; ++p) {
        const glm::ivec2 c = segment::fitPlotChannels(p);
        const segment::Ellipse2& e = r.shadows[p];
        shadows.push_back({{"channels", {"rgb"[c.x] + std::string(), "rgb"[c.y] + std::string()}},
                           {"centre", {e.centre.x, e.centre.y}},
                           {"shape", {{e.shape[0][0], e.shape[1][0]}, {e.shape[0][1], e.shape[1][1]}}}});
    }
    doc["shadows"] = shadows;
    // Distinct triples with their counts: what the scatter plot draws, much smaller than the
    // samples of a large outline.
    std::map<uint32_t, int64_t> kept, rejected;
    for (size_t i = 0; i < s.triples.size(); ++i) {
        const Rgb8 c = s.triples[i];
        (r.fit.kept[i] ? kept : rejected)[uint32_t(c.r) << 16 | uint32_t(c.g) << 8 | c.b]++;
    }
    auto list = [&](const std::map<uint32_t, int64_t>& m) {
        std::vector<std::pair<int64_t, uint32_t>> v;
        for (const auto& [k, n] : m) v.push_back({n, k});
        std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
            return a.first != b.first ? a.first > b.first : a.second < b.second;
        });
        if (v.size() > maxTriples) v.resize(maxTriples);
        nlohmann::json j = nlohmann::json::array();
        for (const auto& [n, k] : v) j.push_back({(k >> 16) & 255, (k >> 8) & 255, k & 255, n});
        return j;
    };
    doc["keptTriples"] = list(kept);
    doc["rejectedTriples"] = list(rejected);
    doc["samples"] = s.triples.size();
    doc["perOutline"] = s.perOutline;
    return doc;
}

nlohmann::json toJson(const segment::Outline& o) {
    nlohmann::json poly = nlohmann::json::array();
    for (const auto& v : o.polygon) poly.push_back({v.x, v.y});
    nlohmann::json j = {{"axis", segment::axisName(o.plane.axis)}, {"slice", o.plane.index},
                        {"polygon", poly}};
    if (!o.source.empty()) j["source"] = o.source;
    return j;
}

segment::Outline outlineFromJson(const nlohmann::json& j, const std::string& what) {
    try {
        segment::Outline o;
        o.plane = {segment::axisFromName(j.at("axis").get<std::string>()), j.at("slice").get<int64_t>()};
        if (o.plane.index < 0) throw InputError("slice must be >= 0");
        for (const auto& v : j.at("polygon")) {
            const double u = v.at(0).get<double>(), w = v.at(1).get<double>();
            o.polygon.push_back({u, w});
        }
        if (o.polygon.size() < 3) throw InputError("a polygon needs at least 3 vertices");
        o.source = j.value("source", std::string());
        return o;
    } catch (const nlohmann::json::exception& e) {
        throw InputError(what + ": an outline is {\"axis\": \"x\"|\"y\"|\"z\", \"slice\": K, "
                                "\"polygon\": [[u, v], ...]}: " + e.what());
    } catch (const InputError& e) {
        throw InputError(what + ": " + e.what());
    }
}

}  // namespace cryoatlas::app
