// cryoatlas init ATLAS: creates an empty atlas directory (catalog + objects/).
#include "atlas/cli/context.h"
#include "schema/catalog_schema.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addInitCommand(CLI::App& app, Context& ctx) {
    auto dir = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("init", "create an empty atlas directory");
    cmd->add_option("atlas", *dir, "directory to create (must not exist, or be empty)")->required();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([dir, &ctx] {
        store::Atlas atlas = store::Atlas::create(*dir);
        ctx.result({{"atlas", *dir}, {"schemaVersion", atlas.schemaVersion()}},
                   "created atlas " + *dir + " (catalog schema version " +
                       std::to_string(atlas.schemaVersion()) + ")");
    });
}

}  // namespace cryoatlas::cli
