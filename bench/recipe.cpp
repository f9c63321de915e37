// A whole recipe of 8 steps, as a curator writes one, on a Visible-Human-head-sized colour
// volume (the 512 x 512 x 250 phantom): classify (one ellipsoid fitted to three outlines), a
// region box, open, keep the seeded component, fill its holes, close, grow by a 1 mm margin, and
// a brush correction. Goals: <= 250 ms on 2 cores, and peak memory <= 2x the RGB volume. The
// phantom is generated in a child process and handed over as a raw NRRD file, so this process's
// peak resident size (getrusage) holds only the volume, the recipe's working set and the program
// itself. Median of 5 runs, with each step's median.
//   bench_recipe [--threads N]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "ingest/nrrd.h"
#include "ingest/phantom.h"
#include "segment/recipe_runner.h"

namespace fs = std::filesystem;
using namespace cryoatlas;

namespace {

class OneSource : public segment::RecipeResolver {
public:
    explicit OneSource(AnyVolume v) : mVolume(std::move(v)) {}
    const AnyVolume& source(const segment::SourceRef&) override { return mVolume; }
    Mask entryMask(const segment::EntryRef&) override { throw Error("no entries"); }

private:
    AnyVolume mVolume;
};

double peakMiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--threads N]");
    const int threads = int(args.integer("--threads", 0, 0, 1024));
    args.finish();
    ThreadLimit limit(threads);

    const fs::path tmp = fs::temp_directory_path() / ("cryoatlas-bench-recipe-" + std::to_string(getpid()));
    fs::create_directories(tmp);
    ingest::PhantomOptions o;
    o.size = {512, 512, 250};
    const pid_t child = fork();
    if (child == 0) {
        const ingest::Phantom p = ingest::makePhantom(o);
        ingest::writeNrrd(AnyVolume(p.rgb), tmp / "rgb.nrrd", ingest::NrrdEncoding::Raw);
        std::FILE* f = std::fopen((tmp / "objects.json").c_str(), "w");
        std::fputs(p.description.dump().c_str(), f);
        std::fclose(f);
        _exit(0);
    }
    int status = 0;
    waitpid(child, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::fprintf(stderr, "phantom generation failed\n");
        return 1;
    }
    const double baseMiB = peakMiB();
    AnyVolume rgb = ingest::readNrrd(tmp / "rgb.nrrd");
    const nlohmann::json desc = nlohmann::json::parse(std::ifstream(tmp / "objects.json"));
    fs::remove_all(tmp);
    const double volumeMiB = double(byteCount(rgb)) / (1024.0 * 1024.0);
    const Geometry g = geometryOf(rgb);

    // Outline a square in the left back muscle on its centre slice; seed at its centre.
    glm::dvec3 centreMm{0.0};
    for (const auto& obj : desc["objects"])
        if (obj["name"] == "muscle_back_left")
            centreMm = {obj["centre"][0].get<double>(), obj["centre"][1].get<double>(),
                        obj["centre"][2].get<double>()};
    const glm::dvec3 c = glm::dvec3(g.voxelFromWorld() * glm::dvec4(centreMm, 1.0));
    const int64_t cx = std::llround(c.x), cy = std::llround(c.y), cz = std::llround(c.z);
    auto square = [&](int64_t dz) {
        return nlohmann::json{{"axis", "z"},
                              {"slice", cz + dz},
                              {"polygon", {{cx - 8.5, cy - 4.5}, {cx + 8.5, cy - 4.5},
                                           {cx + 8.5, cy + 4.5}, {cx - 8.5, cy + 4.5}}}};
    };
    const nlohmann::json doc = {
        {"format", "cryoatlas-recipe-2"},
        {"object", "muscle_back_left"},
        {"source", {{"name", "rgb"}, {"hash", hashVolume(rgb)}}},
        {"steps",
         {{{"op", "classify"},
           {"ellipsoids", {{"classes", {{{"f", 3.0}, {"outlines", {square(-20), square(0), square(20)}}}}}}}},
          {{"op", "region"},
           {"box", {{"min", {cx - 60, cy - 40, cz - 80}}, {"max", {cx + 60, cy + 40, cz + 80}}}}},
          {{"op", "open"}, {"radius", 1}},
          {{"op", "components"}, {"select", "seeds"}, {"connectivity", 6}, {"seeds", {{cx, cy, cz}}}},
          {{"op", "fill-holes"}},
          {{"op", "close"}, {"radius", 1}},
          {{"op", "margin"}, {"distance", 1.0}},
          {{"op", "edit"},
           {"mode", "add"},
           {"brush", {{"radius", 2.0}, {"points", {{cx, cy, cz}, {cx + 4, cy, cz + 4}}}}}}}}};
    const segment::Recipe r = segment::recipeFromJson(doc, "the benchmark's recipe");

    OneSource resolver(std::move(rgb));
    segment::RecipeResult last;
    std::vector<std::vector<double>> steps;
    const double total = bench::medianSeconds(5, [&] {
        last = segment::runRecipe(r, resolver);
        std::vector<double> s;
        for (const auto& st : last.steps) s.push_back(st.seconds);
        steps.push_back(s);
    });
    const double peak = peakMiB();
    std::printf("8-step recipe on the 512x512x250 RGB phantom (%.0f MiB), %d thread(s), median of 5\n",
                volumeMiB, ThreadLimit::current());
    for (size_t i = 0; i < last.steps.size(); ++i) {
        std::vector<double> v;
        for (const auto& s : steps) v.push_back(s[i]);
        std::sort(v.begin(), v.end());
        std::printf("  [%zu] %-34s %8.1f ms %10lld voxels\n", i, last.steps[i].step.c_str(),
                    v[v.size() / 2] * 1e3, static_cast<long long>(last.steps[i].voxels));
    }
    std::printf("  total %8.1f ms   (goal <= 250 ms)  -> %lld voxels, %lld components before the choice\n",
                total * 1e3, static_cast<long long>(last.stats.voxels),
                static_cast<long long>(last.componentCount));
    std::printf("peak resident %.0f MiB = %.2fx the RGB volume (goal <= 2x); before loading %.0f MiB\n",
                peak, peak / volumeMiB, baseMiB);
    return 0;
}
