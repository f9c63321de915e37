#include "atlas/cli/phantom_run.h"

#include <chrono>
#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/text.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

void requireFreshDirectory(const std::string& dir, const std::string& what) {
    std::error_code ec;
    if (fs::exists(dir, ec) && (!fs::is_directory(dir, ec) || !fs::is_empty(dir, ec)))
        throw UsageError(what + " " + dir + " exists and is not empty; remove it or choose another");
}

void addPhantomOptions(CLI::App& cmd, PhantomRunOptions& o) {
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

PhantomRunResult runPhantom(const PhantomRunOptions& o, Context& ctx) {
    ingest::PhantomOptions p;
    p.seed = o.seed;
    p.supersample = o.supersample;
    p.sensorNoise = o.noise;
    p.slabArtefacts = o.slabArtefacts;
    try {
        const auto v = text::split(o.size, ",x");
        if (v.size() != 3) throw InputError("--size needs X,Y,Z");
        for (int a = 0; a < 3; ++a) p.size[a] = text::parseInt(v[size_t(a)], "--size", 8, 2048);
    } catch (const InputError& e) {
        throw UsageError(std::string(e.what()) + " (valid: three integers in [8, 2048], e.g. 192,192,128)");
    }
    requireFreshDirectory(o.out, "phantom output");
    const bool existed = fs::exists(o.out);

    const auto t0 = std::chrono::steady_clock::now();
    try {
        const ingest::Phantom ph = ingest::makePhantom(p, ctx.progress());
        const auto t1 = std::chrono::steady_clock::now();
        ingest::writePhantom(ph, o.out, ctx.progress());
        const auto t2 = std::chrono::steady_clock::now();
        PhantomRunResult r;
        r.description = ph.description;
        const double gen = std::chrono::duration<double>(t1 - t0).count();
        const double write = std::chrono::duration<double>(t2 - t1).count();
        r.summary = {{"out", o.out},
                     {"seed", o.seed},
                     {"rgb", {{"dims", ph.rgb.dims()}, {"hash", hashVolume(ph.rgb)}}},
                     {"ct", {{"dims", ph.ct.dims()}, {"hash", hashVolume(ph.ct)}}},
                     {"labels", {{"dims", ph.labels.dims()}, {"hash", hashVolume(ph.labels)}}},
                     {"objects", ph.description.value("objects", nlohmann::json::array()).size()},
                     {"generateSeconds", gen},
                     {"writeSeconds", write}};
        char line[512];
        std::snprintf(line, sizeof line,
                      "phantom seed %llu: RGB %s, CT %s, %zu objects in %s (generated in %.2f s, "
                      "written in %.2f s)\n  rgb hash %s",
                      static_cast<unsigned long long>(o.seed), formatDims(ph.rgb.dims()).c_str(),
                      formatDims(ph.ct.dims()).c_str(), r.summary["objects"].get<size_t>(),
                      o.out.c_str(), gen, write, hashVolume(ph.rgb).substr(0, 16).c_str());
        r.text = line;
        return r;
    } catch (...) {
        std::error_code ec;
        if (existed) {
            for (const auto& e : fs::directory_iterator(o.out, ec)) fs::remove_all(e.path(), ec);
        } else {
            fs::remove_all(o.out, ec);
        }
        throw;
    }
}

}  // namespace cryoatlas::cli
