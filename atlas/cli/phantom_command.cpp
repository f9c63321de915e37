// cryoatlas phantom OUT --seed N: writes the synthetic body with exact ground truth (RGB and CT
// slice stacks, the label volume, phantom.json, CT landmarks). OUT must not exist or be empty;
// on failure nothing is left behind.
// cryoatlas phantom --into ATLAS [--name rgb] [--truth FILE.vdb]: writes the colour volume
// straight into an atlas as a source, slab by slab, with the ground truth as sparse mask grids
// (any size up to 8192 per axis, such as the full-resolution Visible Human's 2048,1216,5189).
#include "atlas/app/phantom.h"
#include "atlas/core/error.h"
#include "atlas/cli/context.h"
#include "atlas/cli/phantom_options.h"

namespace cryoatlas::cli {

std::string phantomText(const app::PhantomResult& r) {
    char line[512];
    std::snprintf(line, sizeof line,
                  "phantom seed %llu: RGB %s, CT %s, %zu objects in %s (generated in %.2f s, "
                  "written in %.2f s)\n  rgb hash %s",
                  static_cast<unsigned long long>(r.seed), formatDims(r.rgbDims).c_str(),
                  formatDims(r.ctDims).c_str(), r.objects, r.out.c_str(), r.generateSeconds,
                  r.writeSeconds, r.rgbHash.substr(0, 16).c_str());
    return line;
}

void addPhantomCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string out, into, name = "rgb", truth;
        PhantomFlags phantom;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("phantom", "generate the synthetic phantom with ground truth");
    auto* out = cmd->add_option("out", o->out, "output directory (must not exist, or be empty)");
    auto* into = cmd->add_option("--into", o->into,
                                 "write the colour volume straight into this atlas as a source, "
                                 "slab by slab, instead of slice images")
                     ->excludes(out);
    cmd->add_option("--name", o->name, "with --into: the source's name")
        ->default_val("rgb")
        ->needs(into);
    cmd->add_option("--truth", o->truth,
                    "with --into: write the ground truth as one OpenVDB mask grid per object, named "
                    "after it, in one .vdb file")
        ->needs(into);
    addPhantomOptions(*cmd, o->phantom);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        if (o->into.empty()) {
            if (o->out.empty()) throw UsageError("phantom needs OUT or --into ATLAS");
            const app::PhantomResult r =
                app::makePhantom({o->out, phantomOptions(o->phantom)}, ctx.execution());
            ctx.result(app::toJson(r), phantomText(r));
            return;
        }
        app::PhantomIntoRequest rq;
        rq.atlas = o->into;
        rq.name = o->name;
        rq.truth = o->truth;
        rq.phantom = phantomOptions(o->phantom);
        const app::PhantomIntoResult r = app::makePhantomInto(rq, ctx.execution());
        char line[512];
        std::snprintf(line, sizeof line,
                      "phantom seed %llu: source %s %s (%zu objects) in %.2f s\n  content hash "
                      "%s\n  label hash %s%s%s",
                      static_cast<unsigned long long>(rq.phantom.seed), r.source.name.c_str(),
                      formatDims(r.source.dims).c_str(), r.objects, r.seconds,
                      r.source.contentHash.substr(0, 16).c_str(), r.labelHash.substr(0, 16).c_str(),
                      r.truth.empty() ? "" : "\n  truth ", r.truth.c_str());
        ctx.result(app::toJson(r), line);
    });
}

}  // namespace cryoatlas::cli
