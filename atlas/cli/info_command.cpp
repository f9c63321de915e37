// cryoatlas info ATLAS: the atlas's sources, their grids and registrations.
#include <cstdio>

#include "atlas/cli/context.h"
#include "atlas/core/text.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addInfoCommand(CLI::App& app, Context& ctx) {
    auto dir = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("info", "list the sources of an atlas");
    cmd->add_option("atlas", *dir, "atlas directory")->required();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([dir, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(*dir);
        const auto sources = atlas.sources();
        nlohmann::json doc = {{"atlas", *dir},
                              {"schemaVersion", atlas.schemaVersion()},
                              {"sources", nlohmann::json::array()}};
        std::string text = "atlas " + *dir + ": " + std::to_string(sources.size()) + " source(s)\n";
        for (const auto& s : sources) {
            doc["sources"].push_back(store::sourceToJson(s));
            char spacing[96], line[512];
            std::snprintf(spacing, sizeof spacing, "%.4g x %.4g x %.4g mm", s.geometry.spacing.x,
                          s.geometry.spacing.y, s.geometry.spacing.z);
            std::snprintf(line, sizeof line, "  %-12s %-4s %-8s %-14s %-28s %s%s\n",
                          s.name.c_str(), s.modality.c_str(),
                          std::string(voxelTypeName(s.voxelType)).c_str(),
                          formatDims(s.dims).c_str(), spacing, s.contentHash.substr(0, 12).c_str(),
                          s.registration ? ("  registered to " + s.registration->toSource + " (" +
                                            s.registration->model + ", RMS " +
                                            text::formatNumber(s.registration->rmsMm) + " mm)")
                                               .c_str()
                                         : "");
            text += line;
        }
        ctx.result(doc, text);
    });
}

}  // namespace cryoatlas::cli
