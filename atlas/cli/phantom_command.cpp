// cryoatlas phantom OUT --seed N: writes the synthetic body with exact ground truth (RGB and CT
// slice stacks, the label volume, phantom.json, CT landmarks). OUT must not exist or be empty;
// on failure nothing is left behind.
#include "atlas/app/phantom.h"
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
        std::string out;
        PhantomFlags phantom;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("phantom", "generate the synthetic phantom with ground truth");
    cmd->add_option("out", o->out, "output directory (must not exist, or be empty)")->required();
    addPhantomOptions(*cmd, o->phantom);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const app::PhantomResult r =
            app::makePhantom({o->out, phantomOptions(o->phantom)}, ctx.execution());
        ctx.result(app::toJson(r), phantomText(r));
    });
}

}  // namespace cryoatlas::cli
