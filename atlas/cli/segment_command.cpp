// cryoatlas segment ATLAS --recipe R.json [--until K] [--preview-z K --out preview.png] [--slabs N]
//                   [--json]
// Runs a recipe as a dry run: nothing is written to the atlas. Reports the mask's content hash,
// voxel count, volume, bounds, component count, and each step's time, voxel count and volume;
// --until K stops after steps[K] (0-based), which is what an editor previews. The preview draws
// the mask's outline over the raw colours (or grey values) of slice K. --slabs N runs it by
// z-slabs of N slices (the source read in place, the mask never held whole), as commit --slabs.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/commit.h"
#include "atlas/app/recipe_result.h"
#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "ingest/slice_stack.h"
#include "segment/recipe.h"

namespace cryoatlas::cli {

namespace {

struct SegmentOptions {
    std::string atlas, recipe, out;
    int64_t previewZ = -1;
    int64_t until = -1;
    int64_t slabs = 0;
};

/// Slice z of the source as colour: RGB as is, scalars windowed to their slice range.
Volume<Rgb8> sliceColours(const AnyVolume& source, int64_t z) {
    const Dims& d = dimsOf(source);
    Volume<Rgb8> img({d[0], d[1], 1});
    std::visit([&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_same_v<T, Rgb8>) {
            std::copy(v.slice(z), v.slice(z) + d[0] * d[1], img.data());
        } else {
            const T* s = v.slice(z);
            double lo = INFINITY, hi = -INFINITY;
            for (int64_t i = 0; i < d[0] * d[1]; ++i) {
                lo = std::min(lo, double(s[i]));
                hi = std::max(hi, double(s[i]));
            }
            const double span = hi > lo ? hi - lo : 1.0;
            for (int64_t i = 0; i < d[0] * d[1]; ++i) {
                const auto g = uint8_t(std::clamp(std::lround((double(s[i]) - lo) / span * 255.0), 0L, 255L));
                img.data()[i] = Rgb8{g, g, g};
            }
        }
    }, source);
    return img;
}

/// The mask's outline (slice z of `mask`) over slice z of the source.
void writePreview(const AnyVolume& source, const Mask& mask, int64_t z, const std::string& out) {
    Volume<Rgb8> img = sliceColours(source, z);
    const Dims& d = mask.dims();
    for (int64_t y = 0; y < d[1]; ++y)
        for (int64_t x = 0; x < d[0]; ++x) {
            if (!mask.get(x, y, z)) continue;
            const bool edge = x == 0 || y == 0 || x == d[0] - 1 || y == d[1] - 1 ||
                              !mask.get(x - 1, y, z) || !mask.get(x + 1, y, z) ||
                              !mask.get(x, y - 1, z) || !mask.get(x, y + 1, z);
            if (edge) img(x, y, 0) = Rgb8{255, 255, 0};
        }
    ingest::writeSliceImage(AnyVolume(std::move(img)), 0, out);
}

void run(const SegmentOptions& o, Context& ctx) {
    if ((o.previewZ >= 0) != !o.out.empty())
        throw UsageError("--preview-z and --out go together");
    const segment::Recipe recipe = segment::readRecipe(o.recipe);
    const store::Atlas atlas = store::Atlas::openForReading(o.atlas);
    app::AtlasResolver resolver(atlas);
    // Loading is not a recipe step. By slabs, only the preview's slice is read beside the run.
    std::unique_ptr<SlabReader> slabs;
    const AnyVolume* source = nullptr;
    if (o.slabs > 0)
        slabs = resolver.sourceSlabs(recipe.source);
    else
        source = &resolver.source(recipe.source);
    const int64_t depth = slabs ? slabs->dims()[2] : dimsOf(*source)[2];
    if (o.previewZ >= depth)
        throw UsageError("--preview-z " + std::to_string(o.previewZ) + " is outside [0, " +
                         std::to_string(depth - 1) + "]");
    const auto t0 = std::chrono::steady_clock::now();
    segment::RecipeResult r;
    Mask previewRows;  // by slabs: the rows holding the preview's slice
    if (slabs) {
        segment::SlabRunOptions options = app::slabRunOptions(atlas, o.slabs, ctx.execution());
        if (o.until >= 0) options.until = size_t(o.until);
        r = ctx.execution().run([&] {
            return segment::runRecipeBySlabs(
                recipe, resolver,
                [&](const Mask& rows, int64_t z0) {
                    if (o.previewZ >= z0 && o.previewZ < z0 + rows.dim(2))
                        previewRows = maskRows(rows, o.previewZ - z0, o.previewZ - z0 + 1);
                },
                options);
        });
    } else {
        segment::RunOptions options;
        if (o.until >= 0) options.until = size_t(o.until);
        options.progress = &ctx.progress();
        r = ctx.execution().run([&] { return segment::runRecipe(recipe, resolver, options); });
    }
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (o.previewZ >= 0 && slabs) {
        AnyVolume slice = makeVolume(slabs->type(), {slabs->dims()[0], slabs->dims()[1], 1});
        slabs->read(o.previewZ, slice, Progress::none(), true);
        writePreview(slice, previewRows, 0, o.out);
    } else if (o.previewZ >= 0) {
        writePreview(*source, r.mask, o.previewZ, o.out);
    }

    std::string text;
    char line[256];
    std::snprintf(line, sizeof line, "%s: %lld voxels, %.1f mm^3, %lld component(s) before the choice\n",
                  recipe.object.empty() ? o.recipe.c_str() : recipe.object.c_str(),
                  static_cast<long long>(r.stats.voxels), r.stats.volumeMm3,
                  static_cast<long long>(r.componentCount));
    text += line;
    text += "  hash " + r.hash + "\n";
    if (!r.stats.empty) {
        std::snprintf(line, sizeof line, "  bounds voxels (%lld,%lld,%lld)-(%lld,%lld,%lld)\n",
                      static_cast<long long>(r.stats.minVoxel[0]), static_cast<long long>(r.stats.minVoxel[1]),
                      static_cast<long long>(r.stats.minVoxel[2]), static_cast<long long>(r.stats.maxVoxel[0]),
                      static_cast<long long>(r.stats.maxVoxel[1]), static_cast<long long>(r.stats.maxVoxel[2]));
        text += line;
    }
    for (const auto& s : r.steps) {
        std::snprintf(line, sizeof line, "  [%zu] %-34s %8.1f ms %12lld voxels %12.1f mm^3\n",
                      s.index, s.step.c_str(), s.seconds * 1e3, static_cast<long long>(s.voxels),
                      s.volumeMm3);
        text += line;
        if (!s.note.empty()) text += "      " + s.note + "\n";
    }
    if (r.stepsRun < recipe.steps.size())
        text += "  (stopped after steps[" + std::to_string(r.stepsRun - 1) + "] of " +
                std::to_string(recipe.steps.size()) + ")\n";
    std::snprintf(line, sizeof line, "  total %.1f ms", total * 1e3);
    text += line;
    if (!o.out.empty()) text += "\n  preview -> " + o.out;
    nlohmann::json doc = app::toJson(r);
    doc["object"] = recipe.object;
    doc["stepCount"] = recipe.steps.size();
    doc["seconds"] = total;
    if (!o.out.empty()) doc["preview"] = o.out;
    ctx.result(doc, text);
}

}  // namespace

void addSegmentCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<SegmentOptions>();
    auto* cmd = app.add_subcommand("segment", "run a recipe (dry run) and report the mask");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--recipe", o->recipe, "recipe JSON (schema/recipe.schema.json)")->required();
    cmd->add_option("--until", o->until, "stop after steps[K] (0-based) and report that mask")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--preview-z", o->previewZ, "slice to preview");
    cmd->add_option("--out", o->out, "preview PNG: the mask outline over the raw slice");
    cmd->add_option("--slabs", o->slabs,
                    "run by z-slabs of N slices, the source read in place and the mask never held "
                    "whole (sources larger than memory); the same hash")
        ->check(CLI::Range(int64_t(1), int64_t(1) << 20));
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
