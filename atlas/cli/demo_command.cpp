// cryoatlas demo OUT: the main job on built-in data (atlas/app/demo.h), with its stages on stderr
// and where everything went on stdout.
#include <cmath>
#include <filesystem>

#include "atlas/app/demo.h"
#include "atlas/cli/context.h"
#include "atlas/cli/phantom_options.h"
#include "atlas/core/text.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

void addDemoCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string out;
        bool force = false;
        PhantomFlags phantom;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("demo", "phantom -> atlas with sources and entries -> replay, verify -> slice images");
    cmd->add_option("out", o->out, "output directory")->required();
    cmd->add_flag("--force", o->force, "replace OUT/phantom, OUT/atlas and OUT/images if present");
    addPhantomOptions(*cmd, o->phantom);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const app::DemoResult r =
            app::runDemo({o->out, phantomOptions(o->phantom), o->force}, ctx.execution());
        std::string text = "demo finished in " + text::formatNumber(std::round(r.seconds * 100.0) / 100.0) +
                           " s\n" + "  atlas:  " + r.atlas + " (sources rgb " + formatDims(r.rgb.dims) +
                           ", ct " + formatDims(r.ct.dims) + ")\n" + "  CT registration RMS " +
                           text::formatNumber(r.registration.fit.rmsMm) + " mm\n" +
                           "  entries: " + std::to_string(r.committed) +
                           " masks under 4 part-of groups; replayed " + std::to_string(r.replay.total) +
                           " version(s): " + std::to_string(r.replay.matched) + " bit-identical, " +
                           std::to_string(r.replay.total - r.replay.matched) + " differ; verify ok\n" +
                           "  gallery:";
        for (const auto& g : r.gallery) text += "\n    " + g["image"].get<std::string>();
        text += "\n  slice images:";
        for (const auto& i : r.images) text += "\n    " + i;
        ctx.result(app::toJson(r), text);
    });
}

}  // namespace cryoatlas::cli
