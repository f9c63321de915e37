#include "atlas/cli/phantom_options.h"

#include "atlas/core/error.h"
#include "atlas/core/text.h"

namespace cryoatlas::cli {

void addPhantomOptions(CLI::App& cmd, PhantomFlags& o) {
    cmd.add_option("--seed", o.seed, "random seed (same seed, same phantom)")->capture_default_str();
    cmd.add_option("--size", o.size, "RGB grid voxels X,Y,Z (the body is 160 x 160 x 120 mm)")
        ->capture_default_str();
    cmd.add_option("--supersample", o.supersample, "sub-samples per axis for partial volume")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    cmd.add_option("--noise", o.noise, "sensor noise sigma, 8-bit units")
        ->check(CLI::Range(0.0, 64.0))
        ->capture_default_str();
    cmd.add_flag("--slab-artefacts", o.slabArtefacts, "brightness steps between slabs along z");
}

ingest::PhantomOptions phantomOptions(const PhantomFlags& o) {
    ingest::PhantomOptions p;
    p.seed = o.seed;
    p.supersample = o.supersample;
    p.sensorNoise = o.noise;
    p.slabArtefacts = o.slabArtefacts;
    try {
        const auto v = text::split(o.size, ",x");
        if (v.size() != 3) throw InputError("--size needs X,Y,Z");
        for (int a = 0; a < 3; ++a) p.size[a] = text::parseInt(v[size_t(a)], "--size", 8, 8192);
    } catch (const InputError& e) {
        throw UsageError(std::string(e.what()) +
                         " (valid: three integers in [8, 8192], e.g. 192,192,128)");
    }
    return p;
}

}  // namespace cryoatlas::cli
