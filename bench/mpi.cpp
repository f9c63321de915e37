// Across processes (issue 15, part 2): the 6-step recipe of bench_scale (six_step_recipe.h) on a
// phantom committed by `mpirun -np N cryoatlas-mpi commit --slabs 64`, each run a whole process
// tree, against the same recipe in one process (`cryoatlas commit --slabs 64`) in the same run,
// on the same atlas; every run must give the same mask hash.
//  - Strong scaling on 1024 x 1024 x 512: -np 2 with one thread per process against -np 1 with
//    one thread (goal: >= 1.6x), and beside them one process with a thread per core, the best
//    one process does on this machine.
//  - Weak scaling: 1024 x 1024 x (128 N) for N = 1 .. 4 processes of one thread each; runs
//    with more processes than cores are marked oversubscribed.
//  - Rendering the committed entry at 1024^2, textured from the source: `mpirun -np N
//    cryoatlas-mpi render --threads 1` (each process one part of z, rank 0 composites) against
//    `cryoatlas render --threads 1`, from the front (rays across the parts' planes: each ray lies
//    mostly in one part) and from above (rays along z: every ray crosses every part), with the
//    bytes rank 0 gathered; every image must be the one-process image, byte for byte.
// The source is written by `phantom --into` just before, so it is in the page cache: these are
// compute figures (bench_scale has the disk-bound ones). Medians of --runs rounds (3), the
// variants alternating within each round, each run twice in a row and the second timed.
//   bench_mpi [--size X,Y,Z] [--weak-depth D] [--max-np N] [--runs R] [--dir DIR] [--keep]
#include <sys/statvfs.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_arguments.h"
#include "bench_support.h"
#include "child_process.h"
#include "six_step_recipe.h"

namespace fs = std::filesystem;
using namespace cryoatlas::bench;

namespace {

std::string mpirunPath() {
    for (const char* dir : {"/usr/bin", "/usr/local/bin"}) {
        const fs::path p = fs::path(dir) / "mpirun";
        if (fs::exists(p)) return p.string();
    }
    return {};
}

std::string maskHash(const std::string& bin, const fs::path& atlas, const std::string& name) {
    std::FILE* p =
        ::popen((bin + " show '" + atlas.string() + "' " + name + " --json").c_str(), "r");
    std::string out;
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    return nlohmann::json::parse(out)["maskHash"].get<std::string>();
}

/// An atlas with a phantom of `size` as source "rgb" and the box entry the recipe subtracts.
struct Setup {
    fs::path atlas;
    SixStepRecipe recipes;
};

bool setUp(const std::string& bin, const fs::path& dir, const int64_t size[3], Setup& out) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    out.atlas = dir / "atlas";
    const std::string sizeArg =
        std::to_string(size[0]) + "," + std::to_string(size[1]) + "," + std::to_string(size[2]);
    if (runChild({bin, "init", out.atlas.string(), "--quiet"}).status != 0 ||
        runChild({bin, "phantom", "--into", out.atlas.string(), "--name", "rgb", "--size", sizeArg,
                  "--quiet"})
                .status != 0)
        return false;
    out.recipes = writeSixStepRecipe(dir, size, atlasSourceHash(bin, out.atlas));
    return runChild({bin, "commit", out.atlas.string(), "--recipe", out.recipes.box.string(),
                     "--name", "box", "--slabs", "64", "--quiet"})
               .status == 0;
}

/// One variant: the command that commits the recipe as entry `name` (with --json when
/// `reportsSeconds`, whose "seconds" is the commit's own time, mpirun's start excluded).
struct Variant {
    using Command = std::function<std::vector<std::string>(const std::string& name)>;
    Variant(std::string l, Command c, bool s = true)
        : label(std::move(l)), command(std::move(c)), reportsSeconds(s) {}
    std::string label;
    Command command;
    bool reportsSeconds;
    std::vector<double> seconds, inCommand;
    std::string hash;
};

/// Runs every variant `runs` times, alternating, each commit under a name of its own; false when
/// one fails or the hashes differ.
bool measure(std::vector<Variant>& variants, int runs, const std::string& bin,
             const fs::path& atlas) {
    int serial = 0;
    const std::string out = (atlas.parent_path() / "commit.json").string();
    for (int round = 0; round < runs; ++round)
        for (Variant& v : variants) {
            // Twice in a row, the second timed: here the first run after another variant was
            // 0.2 to 0.3 s slower in every variant (the kernel's memory after a run of another
            // shape), which alternating would otherwise charge to every run.
            const std::string warm = "six-" + std::to_string(serial++);
            if (runChild(v.command(warm), out).status != 0) {
                std::fprintf(stderr, "bench_mpi: %s failed\n", v.label.c_str());
                return false;
            }
            const std::string name = "six-" + std::to_string(serial++);
            const Run r = runChild(v.command(name), out);
            if (r.status != 0) {
                std::fprintf(stderr, "bench_mpi: %s failed (%d)\n", v.label.c_str(), r.status);
                return false;
            }
            v.seconds.push_back(r.seconds);
            if (v.reportsSeconds) {
                std::ifstream f(out);
                v.inCommand.push_back(nlohmann::json::parse(f)["seconds"].get<double>());
            }
            const std::string h = maskHash(bin, atlas, name);
            if (!v.hash.empty() && h != v.hash) {
                std::fprintf(stderr, "bench_mpi: %s gave another hash\n", v.label.c_str());
                return false;
            }
            v.hash = h;
        }
    for (const Variant& v : variants)
        if (v.hash != variants.front().hash) {
            std::fprintf(stderr, "bench_mpi: %s gave hash %s, %s gave %s\n", v.label.c_str(),
                         v.hash.c_str(), variants.front().label.c_str(),
                         variants.front().hash.c_str());
            return false;
        }
    return true;
}

std::vector<std::string> oneProcess(const std::string& bin, const Setup& s, const std::string& name,
                                    const char* threads) {
    return {bin,       "commit", s.atlas.string(), "--recipe", s.recipes.six.string(),
            "--slabs", "64",     "--threads",      threads,    "--name",
            name,      "--json"};
}

Variant mpiCommit(const std::string& mpirun, int np, const Setup& s) {
    return Variant("`mpirun -np " + std::to_string(np) + " cryoatlas-mpi commit --threads 1`",
                   [=](const std::string& name) {
                       return std::vector<std::string>{mpirun,
                                                       "-q",
                                                       "--oversubscribe",
                                                       "-np",
                                                       std::to_string(np),
                                                       CRYOATLAS_MPI_BINARY,
                                                       "commit",
                                                       s.atlas.string(),
                                                       "--recipe",
                                                       s.recipes.six.string(),
                                                       "--slabs",
                                                       "64",
                                                       "--threads",
                                                       "1",
                                                       "--name",
                                                       name,
                                                       "--json"};
                   });
}

/// Renders the entries `name` (a comma-separated list) of the strong-scaling atlas from two views in one process and across
/// processes, each variant twice in a row and the second timed, `runs` rounds; false when one
/// fails or an image differs from the one-process image.
bool measureRenders(const std::string& bin, const std::string& mpirun, const Setup& s,
                    const std::string& name, int runs, int maxNp) {
    const fs::path dir = s.atlas.parent_path();
    const fs::path json = dir / "render.json";
    std::printf(
        "\n| render %s, 1024^2, textured | view | whole process | in the command | trace (slowest "
        "part + merge) | rank 0 gathered | vs one process, in the command |\n"
        "|---|---|---|---|---|---|---|\n",
        name.c_str());
    for (const char* view : {"anterior", "superior"}) {
        struct Case {
            std::string label;
            int np = 0;  // 0: cryoatlas render, one process
            std::vector<double> whole, command, trace;
            double gathered = 0;
        };
        std::vector<Case> cases = {{"`cryoatlas render --threads 1`", 0, {}, {}, {}, 0}};
        for (int n = 1; n <= std::min(maxNp, 2); ++n)
            cases.push_back({"`mpirun -np " + std::to_string(n) + " cryoatlas-mpi render --threads 1`", n, {}, {}, {}, 0});
        std::string reference;
        for (int round = 0; round < runs; ++round)
            for (Case& c : cases) {
                const fs::path image = dir / ("render-" + std::to_string(c.np) + ".png");
                std::vector<std::string> args;
                if (c.np > 0)
                    args = {mpirun, "-q", "--oversubscribe", "-np", std::to_string(c.np), CRYOATLAS_MPI_BINARY};
                else
                    args = {bin};
                for (const std::string& a : {std::string("render"), s.atlas.string(), std::string("--entries"), name,
                                             std::string("--view"), std::string(view), std::string("--size"),
                                             std::string("1024x1024"), std::string("--threads"), std::string("1"),
                                             std::string("--out"), image.string(), std::string("--json")})
                    args.push_back(a);
                Run r;
                for (int twice = 0; twice < 2; ++twice) {
                    r = runChild(args, json.string());
                    if (r.status != 0) {
                        std::fprintf(stderr, "bench_mpi: %s failed (%d)\n", c.label.c_str(), r.status);
                        return false;
                    }
                }
                std::ifstream f(json);
                const nlohmann::json doc = nlohmann::json::parse(f);
                c.whole.push_back(r.seconds);
                c.command.push_back(doc["seconds"]["total"].get<double>());
                c.trace.push_back(doc["seconds"]["trace"].get<double>());
                c.gathered = doc.value("gatheredBytes", 0.0);
                std::ifstream png(image, std::ios::binary);
                const std::string bytes((std::istreambuf_iterator<char>(png)), std::istreambuf_iterator<char>());
                if (reference.empty()) reference = bytes;
                if (bytes != reference) {
                    std::fprintf(stderr, "bench_mpi: %s rendered another image (%s)\n", c.label.c_str(), view);
                    return false;
                }
            }
        const double one = median(cases.front().command);
        for (const Case& c : cases)
            std::printf("| %s | %s | %.3f s | %.3f s | %.3f s | %.1f MB | %.2fx |\n", c.label.c_str(), view,
                        median(c.whole), median(c.command), median(c.trace), c.gathered / 1e6,
                        one / median(c.command));
    }
    std::printf("(every image the same bytes as the one-process image)\n");
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    Arguments args(
        argc, argv, "[--size X,Y,Z] [--weak-depth D] [--max-np N] [--runs R] [--dir DIR] [--keep]");
    int64_t size[3] = {1024, 1024, 512};
    if (const auto s = args.text("--size"); s && !parseSize(s->c_str(), size))
        args.fail("--size " + *s + ": expected X,Y,Z");
    const int64_t weakDepth = args.integer("--weak-depth", 128, 1);
    const int maxNp = int(args.integer("--max-np", 4, 1, 64));
    const int runs = int(args.integer("--runs", 3, 1, 1000));
    const fs::path dir =
        args.text("--dir").value_or((fs::temp_directory_path() / "cryoatlas-bench-mpi").string());
    const bool keep = args.flag("--keep");
    args.finish();
    const std::string mpirun = mpirunPath();
    if (mpirun.empty()) {
        std::printf("bench_mpi: no mpirun (Debian's openmpi-bin): skipped\n");
        return 0;
    }
    // Open MPI refuses root unless told twice; CI and these machines run as root.
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    const std::string bin = CRYOATLAS_BINARY;
    const unsigned cores = std::thread::hardware_concurrency();
    const double gb = double(size[0] * size[1] * size[2]) * 3 / 1e9;
    std::printf("bench_mpi: phantom %lldx%lldx%lld RGB (%.2f GB), %s, %u cores, %d rounds\n",
                static_cast<long long>(size[0]), static_cast<long long>(size[1]),
                static_cast<long long>(size[2]), gb, cpuModel().c_str(), cores, runs);
    fs::create_directories(dir);
    struct statvfs st {};
    const double needGb = std::max(gb, double(size[0] * size[1] * weakDepth * maxNp) * 3 / 1e9) + 2;
    if (statvfs(dir.c_str(), &st) != 0 ||
        double(uint64_t(st.f_bavail) * uint64_t(st.f_frsize)) / 1e9 < needGb) {
        std::printf("bench_mpi: needs %.1f GB free under %s: skipped\n", needGb, dir.c_str());
        return 0;
    }

    // Strong scaling.
    Setup strong;
    if (!setUp(bin, dir / "strong", size, strong)) {
        std::fprintf(stderr, "bench_mpi: setting up the phantom atlas failed\n");
        return 1;
    }
    // The machine's own bound for two processes: two independent one-thread commits at once,
    // each the whole recipe (no communication at all), against one alone.
    auto quoted = [](const std::vector<std::string>& argv) {
        std::string cmd;
        for (const std::string& a : argv) cmd += "'" + a + "' ";
        return cmd + ">/dev/null";
    };
    std::vector<Variant> variants = {
        {"`cryoatlas commit --slabs 64 --threads 1`",
         [&](const std::string& name) { return oneProcess(bin, strong, name, "1"); }},
        mpiCommit(mpirun, 1, strong),
        mpiCommit(mpirun, 2, strong),
        {"`cryoatlas commit --slabs 64 --threads 0` (a thread per core)",
         [&](const std::string& name) { return oneProcess(bin, strong, name, "0"); }},
        {"two independent `cryoatlas commit --slabs 64 --threads 1` at once (each the whole "
         "recipe)",
         [&](const std::string& name) {
             return std::vector<std::string>{
                 "/bin/sh", "-c",
                 quoted(oneProcess(bin, strong, name + "-b", "1")) + " & b=$!; " +
                     quoted(oneProcess(bin, strong, name, "1")) + " || exit 1; wait $b"};
         },
         false},
    };
    if (!measure(variants, runs, bin, strong.atlas)) return 1;
    auto med = [](const std::vector<double>& v) { return median(v); };
    const double np1 = med(variants[1].seconds), np2 = med(variants[2].seconds);
    const double in1 = med(variants[1].inCommand), in2 = med(variants[2].inCommand);
    const double alone = med(variants[0].seconds), pair = med(variants[4].seconds);
    std::printf(
        "\n| the 6-step recipe on %lldx%lldx%lld | whole process | vs -np 1 | in the command "
        "| vs -np 1 |\n|---|---|---|---|---|\n",
        static_cast<long long>(size[0]), static_cast<long long>(size[1]),
        static_cast<long long>(size[2]));
    for (const Variant& v : variants) {
        std::printf("| %s | %.2f s | %.2fx |", v.label.c_str(), med(v.seconds),
                    np1 / med(v.seconds));
        if (v.reportsSeconds)
            std::printf(" %.2f s | %.2fx |\n", med(v.inCommand), in1 / med(v.inCommand));
        else
            std::printf(" | |\n");
    }
    std::printf(
        "(every run gave mask hash %.16s; \"in the command\": the commit's own time, without "
        "starting the processes)\n",
        variants[0].hash.c_str());
    const double bound = 2 * alone / pair;
    std::printf("the machine's bound for 2 processes: 2 x %.2f s of work in %.2f s = %.2fx\n",
                alone, pair, bound);
    std::printf(
        "goal: -np 2 >= 1.6x -np 1: %.2fx whole process, %.2fx in the command (%s); "
        "%.0f%% of the machine's bound\n",
        np1 / np2, in1 / in2, in1 / in2 >= 1.6 ? "met" : "missed", 100 * (in1 / in2) / bound);
    // six-1: the first timed commit; box touches it where the recipe subtracted it.
    if (!measureRenders(bin, mpirun, strong, "six-1,box", runs, maxNp)) return 1;
    if (!keep) fs::remove_all(dir / "strong");

    // Weak scaling: the same depth per process.
    std::printf(
        "\n| processes, one thread each | grid | in the command | efficiency T(1) / T(N) "
        "|\n|---|---|---|---|\n");
    double t1 = 0;
    for (int n = 1; n <= maxNp; ++n) {
        const int64_t weak[3] = {size[0], size[1], weakDepth * n};
        Setup s;
        if (!setUp(bin, dir / ("weak" + std::to_string(n)), weak, s)) {
            std::fprintf(stderr, "bench_mpi: setting up the weak-scaling atlas %d failed\n", n);
            return 1;
        }
        std::vector<Variant> one = {mpiCommit(mpirun, n, s)};
        if (!measure(one, runs, bin, s.atlas)) return 1;
        const double t = median(one[0].inCommand);
        if (n == 1) t1 = t;
        std::printf("| %d%s | %lldx%lldx%lld | %.2f s | %.2f |\n", n,
                    unsigned(n) > cores ? " (oversubscribed)" : "", static_cast<long long>(weak[0]),
                    static_cast<long long>(weak[1]), static_cast<long long>(weak[2]), t, t1 / t);
        if (!keep) fs::remove_all(dir / ("weak" + std::to_string(n)));
    }
    return 0;
}
