// cryoatlas slice ATLAS --source NAME --z K --out FILE.png: one slice of a source, for looking at
// data. The image is written to a temporary name and renamed, so a failure leaves no file.
#include <filesystem>

#include "atlas/cli/context.h"
#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/slice_stack.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

struct SliceOptions {
    std::string atlas, source, out, window;
    int64_t z = 0;
};

}  // namespace

void addSliceCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<SliceOptions>();
    auto* cmd = app.add_subcommand("slice", "write one z slice of a source as an image");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--source", o->source, "source name")->required();
    cmd->add_option("--z", o->z, "slice index (0-based)")->required();
    cmd->add_option("--out", o->out, "output image (.png or .tif)")->required();
    cmd->add_option("--window", o->window, "LO,HI grey range mapped to 0..255 for uint16 and float sources (default: the slice's range)");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        double lo = 0, hi = 0;
        if (!o->window.empty()) {
            try {
                const auto w = text::parseDoubles(o->window, 2, "--window");
                lo = w[0];
                hi = w[1];
            } catch (const InputError& e) {
                throw UsageError(e.what());
            }
        }
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        const store::SourceRecord s = atlas.source(o->source);
        if (o->z < 0 || o->z >= s.dims[2])
            throw UsageError("--z " + std::to_string(o->z) + " is outside [0, " +
                             std::to_string(s.dims[2] - 1) + "] for source " + s.name);
        const AnyVolume v = app::loadSource(atlas, s);
        const fs::path out(o->out);
        const fs::path tmp = out.parent_path() / (".tmp-" + out.filename().string());
        try {
            ingest::writeSliceImage(v, o->z, tmp, lo, hi);
            fs::rename(tmp, out);
        } catch (...) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw;
        }
        ctx.result({{"source", s.name}, {"z", o->z}, {"out", o->out}},
                   "wrote slice z=" + std::to_string(o->z) + " of " + s.name + " to " + o->out);
    });
}

}  // namespace cryoatlas::cli
