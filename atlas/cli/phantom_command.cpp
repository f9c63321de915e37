// cryoatlas phantom OUT --seed N: writes the synthetic body with exact ground truth (RGB and CT
// slice stacks, the label volume, phantom.json, CT landmarks). OUT must not exist or be empty;
// on failure nothing is left behind.
#include <filesystem>

#include "atlas/cli/context.h"
#include "atlas/cli/phantom_run.h"
#include "atlas/core/error.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

void addPhantomCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<PhantomRunOptions>();
    auto* cmd = app.add_subcommand("phantom", "generate the synthetic phantom with ground truth");
    cmd->add_option("out", o->out, "output directory (must not exist, or be empty)")->required();
    addPhantomOptions(*cmd, *o);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        ctx.applyThreads();
        const PhantomRunResult r = runPhantom(*o, ctx);
        ctx.result(r.summary, r.text);
    });
}

}  // namespace cryoatlas::cli
