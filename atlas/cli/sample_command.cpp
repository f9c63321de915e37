// cryoatlas sample ATLAS --source NAME (--z K | --axis x|y|z --slice K) --polygon "u1,v1 ..."
//                 [--add-to SAMPLES.json]
// Collects the colour triples inside an outline on one slice of any axis (axial z, coronal y,
// sagittal x; vertices in the slice's (u, v) voxel coordinates: (x, y), (x, z) or (y, z)).
// Several outlines on several slices accumulate in one samples file, which keeps the outlines and
// the source's content hash, so the samples can be recollected exactly (recipes store the
// outlines, not the triples).
#include <filesystem>
#include <fstream>
#include <iostream>

#include "atlas/cli/context.h"
#include "atlas/cli/samples_file.h"
#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/text.h"
#include "segment/samples.h"

namespace cryoatlas::cli {

namespace {

struct SampleOptions {
    std::string atlas, source, polygon, addTo, axis = "z";
    int64_t z = -1, slice = -1;
};

std::vector<glm::dvec2> parsePolygon(const std::string& s) {
    std::vector<glm::dvec2> p;
    try {
        for (const auto& vertex : text::split(s, " \t;")) {
            const auto xy = text::parseDoubles(vertex, 2, "--polygon vertex '" + vertex + "'");
            p.push_back({xy[0], xy[1]});
        }
    } catch (const InputError& e) {
        throw UsageError(std::string(e.what()) + " (valid: \"x1,y1 x2,y2 x3,y3 ...\")");
    }
    if (p.size() < 3)
        throw UsageError("--polygon needs at least 3 vertices \"x1,y1 x2,y2 x3,y3\", got " +
                         std::to_string(p.size()));
    return p;
}

void run(const SampleOptions& o, Context& ctx) {
    if ((o.z >= 0) == (o.slice >= 0))
        throw UsageError("give the slice as --z K, or as --axis x|y|z --slice K");
    if (o.z >= 0 && o.axis != "z") throw UsageError("--z is a z slice; with --axis use --slice");
    segment::Outline outline;
    outline.plane = {segment::axisFromName(o.axis), o.z >= 0 ? o.z : o.slice};
    outline.polygon = parsePolygon(o.polygon);
    const store::Atlas atlas = store::Atlas::openForReading(o.atlas);
    const store::SourceRecord s = atlas.source(o.source);
    if (s.voxelType != VoxelType::Rgb8)
        throw UsageError("source '" + s.name + "' is " + std::string(voxelTypeName(s.voxelType)) +
                         "; colour samples need an rgb source (thresholds need no samples)");
    const int64_t n = s.dims[size_t(outline.plane.axis)];
    if (outline.plane.index >= n)
        throw UsageError(std::string(o.z >= 0 ? "--z " : "--slice ") +
                         std::to_string(outline.plane.index) + " is outside [0, " +
                         std::to_string(n - 1) + "] along " + o.axis + " for source " + s.name);

    nlohmann::json doc = emptySamplesFile(s.name, s.contentHash);
    if (!o.addTo.empty() && std::filesystem::exists(o.addTo)) {
        doc = readSamplesFile(o.addTo);
        if (doc["source"]["hash"] != s.contentHash)
            throw InputError("samples file " + o.addTo + " was collected from another source (" +
                             doc["source"]["name"].get<std::string>() + "); start a new file");
    }
    const Volume<Rgb8> rgb = std::get<Volume<Rgb8>>(app::loadSource(atlas, s));
    const std::vector<Rgb8> triples = segment::collectSamples(rgb, {outline});
    nlohmann::json polygon = nlohmann::json::array();
    for (const auto& v : outline.polygon) polygon.push_back({v.x, v.y});
    doc["outlines"].push_back(
        {{"axis", o.axis}, {"slice", outline.plane.index}, {"polygon", polygon}});
    for (const Rgb8& c : triples) doc["samples"].push_back({c.r, c.g, c.b});

    const std::string text = "collected " + std::to_string(triples.size()) +
                             " colour samples on " + o.axis + " slice " +
                             std::to_string(outline.plane.index) + " of " + s.name +
                             " (" + std::to_string(doc["samples"].size()) + " in " +
                             std::to_string(doc["outlines"].size()) + " outline(s))";
    if (!o.addTo.empty()) {
        writeJsonFile(doc, o.addTo);
        ctx.result({{"file", o.addTo}, {"added", triples.size()}, {"total", doc["samples"].size()},
                    {"outlines", doc["outlines"].size()}},
                   text + " -> " + o.addTo);
    } else {
        ctx.info(text);
        std::cout << doc.dump() << '\n';
    }
}

}  // namespace

void addSampleCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<SampleOptions>();
    auto* cmd = app.add_subcommand("sample", "collect colour triples inside an outline on a slice");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--source", o->source, "rgb source name")->required();
    cmd->add_option("--z", o->z, "axial slice index (the same as --axis z --slice K)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--axis", o->axis, "the axis the slice is normal to: z (axial, the default), "
                                       "y (coronal), x (sagittal)")
        ->check(CLI::IsMember({"x", "y", "z"}));
    cmd->add_option("--slice", o->slice, "slice index along --axis")->check(CLI::NonNegativeNumber);
    cmd->add_option("--polygon", o->polygon,
                    "outline vertices in voxels of the slice: \"u1,v1 u2,v2 u3,v3 ...\" ((x, y) on "
                    "z, (x, z) on y, (y, z) on x)")
        ->required();
    cmd->add_option("--add-to", o->addTo, "samples file to create or extend");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
