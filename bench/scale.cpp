// Out of core on one machine: the full-resolution Visible Human's grid (2048 x 1216 x 5189 RGB
// voxels, 38.8 GB, more than the machine's memory) as a phantom written straight into an atlas
// (`cryoatlas phantom --into`), then Visible Human .raw slices of it ingested (`cryoatlas
// ingest`), each as a whole process whose peak memory is sampled from /proc (RssAnon, VmHWM).
// The bound is the disk's sequential read bandwidth, measured in the same run with `dd
// iflag=direct` (no page cache) on the source blob; the .raw slices are evicted from the page
// cache (fsync + POSIX_FADV_DONTNEED) before they are ingested. Goals (issue 15): generation and
// ingest at >= 50% of that bandwidth, anonymous memory <= 4 GiB; and one organ (the liver, its
// mask from the ground truth) rendered at 1024^2 from the memory-mapped blob, evicted from the
// page cache first, reads <= 2% of the source's bytes (read_bytes of /proc/self/io, which counts
// what the kernel fetched from the disk, beside the 8^3 bricks the samples touched). Since ingest writes as many
// bytes as it reads, it is also shown beside a durable plain copy of the same slices (cat into
// one file, then sync): on disks that write slower than they read, that is its real bound.
// Then the layout (brick_layout.h): the raw blob against 64^3 bricks compressed with zstd or
// Blosc, over the z range the render touched, on the two access patterns that read sources: a
// sweep by slabs (classification, recipes by slabs) and the render's bricks.
// Then a 6-step recipe by slabs (`commit --slabs`) on the whole phantom, inside a memory cgroup
// of 6 GiB (cgroup v1 or v2, made by the benchmark when it may; else it says so and runs
// without): the liver's colour class (examples/phantom/liver.recipe.json's outlines scaled to
// this grid), open, the largest component, 3-D holes, close, and minus another entry (the same
// colour in a box at the centre, committed first); the source's blob evicted from the page cache
// first, so its one pass over the source is read from the disk. Goals: its rate over the source
// >= 50% of the read bound, RssAnon <= 4 GiB inside the 6 GiB, and `replay --slabs` of the entry
// giving the same hash.
// It needs about 1.7 x the blob of disk under DIR; it says so and stops
// cleanly when there is not enough.
//   bench_scale [--size X,Y,Z] [--ingest-slices N] [--dir DIR] [--threads N] [--keep]
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/source_views.h"
#include "atlas/core/image_file.h"
#include "atlas/core/mask_grid.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "brick_layout.h"
#include "child_process.h"
#include "six_step_recipe.h"
#include "render/image_output.h"
#include "render/ray_caster.h"
#include "store/atlas.h"

namespace fs = std::filesystem;
using namespace cryoatlas::bench;

namespace {

// Writes, syncs and evicts from the page cache.
void writeEvicted(const fs::path& path, const uint8_t* data, size_t bytes) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write " + path.string());
    for (size_t done = 0; done < bytes;) {
        const ssize_t n = ::write(fd, data + done, bytes - done);
        if (n <= 0) throw std::runtime_error("write failed: " + path.string());
        done += size_t(n);
    }
    ::fsync(fd);
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    ::close(fd);
}

fs::path largestFile(const fs::path& dir) {
    fs::path best;
    uintmax_t size = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file() && e.file_size() > size) {
            size = e.file_size();
            best = e.path();
        }
    return best;
}

struct OrganRender {
    double seconds = 0;
    int64_t diskBytes = 0, touchedBytes = 0, sourceBytes = 0, hits = 0;
    std::vector<cryoatlas::Dims> touched;  ///< the 8^3 bricks its samples read
};

// The liver rendered alone at 1024^2 from the atlas's mapped blob, as `render` does.
OrganRender renderOrgan(const fs::path& atlasDir, const fs::path& truthFile, const fs::path& blob,
                        const fs::path& png) {
    cryoatlas::initializeOpenVdb();
    openvdb::io::File f(truthFile.string());
    f.open();
    const auto liver = openvdb::gridPtrCast<openvdb::MaskGrid>(f.readGrid("liver"));
    f.close();
    const auto store = cryoatlas::store::Atlas::openReadOnly(atlasDir);
    cryoatlas::app::SourceViews views(store);
    const auto field = views.field("rgb");
    cryoatlas::render::RenderEntry e;
    e.id = 1;
    e.name = "liver";
    e.version = 1;
    e.mask = std::make_shared<cryoatlas::render::EntryGrid>(*liver, field->dims(), field->geometry());
    e.surfaceField = e.textureField = field;
    cryoatlas::render::resolveSources(e);
    cryoatlas::render::Scene scene;
    scene.image.width = scene.image.height = 1024;
    scene.camera.view = cryoatlas::render::View::Anterior;
    const int fd = ::open(blob.c_str(), O_RDONLY);
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    ::close(fd);
    OrganRender r;
    const int64_t before = cryoatlas::bench::readBytesSoFar();
    const auto t0 = std::chrono::steady_clock::now();
    const auto result = cryoatlas::render::renderScene(scene, {e});
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.diskBytes = cryoatlas::bench::readBytesSoFar() - before;
    r.touchedBytes = field->bytesTouched();
    r.touched = field->touchedBricks();
    r.sourceBytes = field->bytes();
    r.hits = result.stats.hits;
    cryoatlas::render::writeRender(result.image, png, {});
    return r;
}

// A memory cgroup limited to `bytes`, for the children run in it; empty when this process may
// not make one (no root, no memory controller).
struct MemoryCgroup {
    fs::path dir;
    bool v2 = false;
    explicit MemoryCgroup(uint64_t bytes) {
        const std::string name = "cryoatlas-bench-" + std::to_string(::getpid());
        for (const auto& [root, isV2] : {std::pair<fs::path, bool>{"/sys/fs/cgroup/memory", false},
                                         {"/sys/fs/cgroup", true}}) {
            std::error_code ec;
            const fs::path d = root / name;
            if (!fs::exists(root / (isV2 ? "cgroup.controllers" : "memory.limit_in_bytes")) ||
                !fs::create_directory(d, ec))
                continue;
            std::ofstream(d / (isV2 ? "memory.max" : "memory.limit_in_bytes")) << bytes;
            dir = d;
            v2 = isV2;
            return;
        }
    }
    ~MemoryCgroup() {
        if (!dir.empty()) ::rmdir(dir.c_str());
    }
    // The shell prefix that moves a command into the cgroup.
    std::string enter() const {
        return dir.empty() ? "" : "echo $$ > '" + (dir / "cgroup.procs").string() + "' && exec ";
    }
    // The cgroup's peak memory (page cache included), -1 when unknown.
    int64_t peakBytes() const {
        std::ifstream f(dir / (v2 ? "memory.peak" : "memory.max_usage_in_bytes"));
        int64_t v = -1;
        f >> v;
        return v;
    }
};

void row(const char* what, double mbps, double boundMbps, const char* goal) {
    const double ratio = mbps / boundMbps;
    std::printf("| %s | %.0f MB/s | %.0f MB/s | %.2f | %s (%s) |\n", what, mbps, boundMbps, ratio,
                goal, ratio >= 0.5 ? "met" : "missed");
}

}  // namespace

int main(int argc, char** argv) {
    Arguments args(argc, argv,
                          "[--size X,Y,Z] [--ingest-slices N] [--dir DIR] [--threads N] [--keep]");
    int64_t size[3] = {2048, 1216, 5189};
    if (const auto s = args.text("--size"); s && !parseSize(s->c_str(), size))
        args.fail("--size " + *s + ": expected X,Y,Z");
    int64_t ingestSlices = args.integer("--ingest-slices", 600, 1);
    const std::string threads = std::to_string(args.integer("--threads", 0, 0, 1024));
    const fs::path dir = args.text("--dir").value_or(
        (fs::temp_directory_path() / "cryoatlas-bench-scale").string());
    const bool keep = args.flag("--keep");
    args.finish();
    ingestSlices = std::min(ingestSlices, size[2]);
    const uint64_t sliceBytes = uint64_t(size[0] * size[1]) * 3;
    const uint64_t blobBytes = sliceBytes * uint64_t(size[2]);
    const uint64_t rawBytes = sliceBytes * uint64_t(ingestSlices);
    // The blob with the .raw slices and their copy, then (the slices gone) with two bricked
    // copies of up to a third of it.
    const uint64_t need =
        blobBytes + std::max(2 * rawBytes, blobBytes * 2 / 3) + (uint64_t(1) << 30);
    const unsigned cores = std::thread::hardware_concurrency();
    std::printf("bench_scale: phantom %lldx%lldx%lld RGB (%.1f GB), %s, %u cores, threads %s\n",
                static_cast<long long>(size[0]), static_cast<long long>(size[1]),
                static_cast<long long>(size[2]), double(blobBytes) / 1e9, cpuModel().c_str(), cores,
                threads.c_str());
    fs::create_directories(dir);
    struct statvfs st{};
    if (statvfs(dir.c_str(), &st) != 0 ||
        uint64_t(st.f_bavail) * uint64_t(st.f_frsize) < need) {
        std::printf("bench_scale: needs %.1f GB free under %s, has %.1f GB: skipped\n",
                    double(need) / 1e9, dir.c_str(),
                    double(uint64_t(st.f_bavail) * uint64_t(st.f_frsize)) / 1e9);
        return 0;
    }
    const fs::path atlas = dir / "atlas", atlas2 = dir / "atlas-ingest", raw = dir / "raw";
    fs::remove_all(atlas);
    fs::remove_all(atlas2);
    fs::remove_all(raw);
    fs::remove(dir / "truth.vdb");
    const std::string bin = CRYOATLAS_BINARY;
    const std::string sizeArg = std::to_string(size[0]) + "," + std::to_string(size[1]) + "," +
                                std::to_string(size[2]);
    if (runChild({bin, "init", atlas.string(), "--quiet"}).status != 0 ||
        runChild({bin, "init", atlas2.string(), "--quiet"}).status != 0) {
        std::fprintf(stderr, "bench_scale: init failed\n");
        return 1;
    }

    // 1. Generation straight into the atlas.
    const Run gen = runChild({bin, "phantom", "--into", atlas.string(), "--size", sizeArg,
                              "--truth", (dir / "truth.vdb").string(), "--threads", threads,
                              "--quiet"});
    if (gen.status != 0) {
        std::fprintf(stderr, "bench_scale: phantom --into failed (%d)\n", gen.status);
        return 1;
    }
    const fs::path blob = largestFile(atlas / "objects");
    const uint64_t blobFile = fs::file_size(blob);

    // 2. The bound: a sequential read of the blob past the page cache.
    const Run dd = runChild({"/bin/dd", "if=" + blob.string(), "of=/dev/null", "bs=16M",
                             "iflag=direct", "status=none"});
    const double readMbps = double(blobFile) / 1e6 / dd.seconds;

    // 3. Visible Human .raw slices (planar) of the first slices, evicted, then ingested.
    fs::create_directories(raw);
    {
        const int fd = ::open(blob.c_str(), O_RDONLY);
        const uint64_t headerBytes = blobFile - blobBytes;
        void* map = mmap(nullptr, blobFile, PROT_READ, MAP_PRIVATE, fd, 0);
        const auto* voxels = static_cast<const uint8_t*>(map) + headerBytes;
        std::vector<uint8_t> planar(sliceBytes);
        const size_t pixels = size_t(size[0] * size[1]);
        for (int64_t z = 0; z < ingestSlices; ++z) {
            const uint8_t* s = voxels + uint64_t(z) * sliceBytes;
            for (size_t i = 0; i < pixels; ++i)
                for (int c = 0; c < 3; ++c) planar[c * pixels + i] = s[3 * i + size_t(c)];
            char name[32];
            std::snprintf(name, sizeof name, "%05lld.raw", static_cast<long long>(z));
            writeEvicted(raw / name, planar.data(), planar.size());
            madvise(const_cast<uint8_t*>(s), sliceBytes, MADV_DONTNEED);
        }
        munmap(map, blobFile);
        ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
        ::close(fd);
    }
    // Ingest and, alternately, what ingest also has to do: write as many bytes as it reads. A
    // plain copy of the same slices into one file, made durable (cat, then sync of that file).
    // The slices are evicted from the page cache before each; medians of 3 runs each, since
    // this disk's write speed varies from run to run.
    const auto evict = [&] {
        for (const auto& e : fs::directory_iterator(raw)) {
            const int fd = ::open(e.path().c_str(), O_RDONLY);
            ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
            ::close(fd);
        }
    };
    const fs::path copy = dir / "copy.bin";
    std::vector<double> ingestSeconds, copySeconds;
    Run ing;
    for (int run = 0; run < 3; ++run) {
        fs::remove_all(atlas2);
        runChild({bin, "init", atlas2.string(), "--quiet"});
        evict();
        ing = runChild({bin, "ingest", atlas2.string(), (raw / "*.raw").string(), "--name", "vh",
                        "--modality", "rgb", "--raw-size",
                        std::to_string(size[0]) + "x" + std::to_string(size[1]), "--spacing",
                        "0.33,0.33,0.33", "--threads", threads, "--quiet"});
        if (ing.status != 0) {
            std::fprintf(stderr, "bench_scale: ingest failed (%d)\n", ing.status);
            return 1;
        }
        ingestSeconds.push_back(ing.seconds);
        evict();
        const Run cat = runChild({"/bin/sh", "-c",
                                  "cat '" + raw.string() + "'/*.raw > '" + copy.string() +
                                      "' && sync '" + copy.string() + "'"});
        copySeconds.push_back(cat.seconds);
        fs::remove(copy);
    }
    const double ingestMedian = cryoatlas::bench::median(ingestSeconds);
    const double ingMbps = double(rawBytes) / 1e6 / ingestMedian;
    const double catMbps = double(rawBytes) / 1e6 / cryoatlas::bench::median(copySeconds);

    const OrganRender organ =
        renderOrgan(atlas, dir / "truth.vdb", blob, dir / "liver.png");

    // 5. The layout: the raw blob against 64^3 bricks compressed with zstd or Blosc, over the
    // z range of the slices the render touched (at most a third of the volume, so that both bricked
    // copies fit beside the blob).
    fs::remove_all(raw);
    namespace cb = cryoatlas::bench;
    int64_t tz0 = size[2], tz1 = 0;
    for (const cryoatlas::Dims& t : organ.touched) {
        tz0 = std::min(tz0, t[2] * 8);
        tz1 = std::max(tz1, t[2] * 8 + 8);
    }
    const int64_t brick = 64;
    tz0 = tz0 / brick * brick;
    tz1 = std::min({size[2], tz1, tz0 + std::max<int64_t>(brick, size[2] / 3)});
    const cryoatlas::Dims sub{size[0], size[1], tz1 - tz0};
    const uint64_t subAt = (blobFile - blobBytes) + uint64_t(tz0) * sliceBytes;
    const uint64_t subBytes = sliceBytes * uint64_t(sub[2]);
    std::vector<cryoatlas::Dims> subTouched;
    for (cryoatlas::Dims t : organ.touched)
        if (t[2] * 8 >= tz0 && t[2] * 8 < tz1) {
            t[2] -= tz0 / 8;
            subTouched.push_back(t);
        }
    struct Layout {
        std::string name;
        uint64_t bytes = 0;
        double writeSeconds = 0;
        std::vector<double> sweeps, fetches;
        cb::BrickFetch fetch;
    };
    // Both bricked copies first, then 3 rounds of every layout's sweep and fetch, alternating,
    // medians: this disk's speed drifts from minute to minute.
    std::vector<Layout> layouts(3);
    layouts[0].name = "raw z-slabs (the blob as it is, memory-mapped for renders)";
    layouts[0].bytes = subBytes;
    std::vector<cb::BrickFile> files;
    for (cb::BrickCodec codec : {cb::BrickCodec::Zstd, cb::BrickCodec::Blosc}) {
        const fs::path file = dir / (std::string("bricks-") + (codec == cb::BrickCodec::Zstd ? "zstd" : "blosc"));
        files.push_back(cb::writeBricks(blob, subAt, sub, brick, codec, file));
        Layout& l = layouts[files.size()];
        l.name = std::string("64^3 bricks, ") + cb::codecName(codec);
        l.bytes = files.back().bytes;
        l.writeSeconds = files.back().writeSeconds;
    }
    for (int round = 0; round < 3; ++round) {
        layouts[0].sweeps.push_back(cb::sweepRaw(blob, subAt, sub, brick));
        layouts[0].fetch = cb::fetchRawBricks(blob, subAt, sub, subTouched);
        layouts[0].fetches.push_back(layouts[0].fetch.seconds);
        for (size_t i = 0; i < files.size(); ++i) {
            layouts[i + 1].sweeps.push_back(cb::sweepBricks(files[i]));
            layouts[i + 1].fetch = cb::fetchBricks(files[i], subTouched);
            layouts[i + 1].fetches.push_back(layouts[i + 1].fetch.seconds);
        }
    }
    for (const cb::BrickFile& f : files) fs::remove(f.path);

    // 6. The 6-step recipe by slabs, in a 6 GiB memory cgroup, from the evicted blob.
    const SixStepRecipe recipes = writeSixStepRecipe(dir, size, atlasSourceHash(bin, atlas));
    const std::string slabs = "64";
    if (runChild({bin, "commit", atlas.string(), "--recipe", recipes.box.string(),
                  "--name", "box", "--slabs", slabs, "--threads", threads, "--quiet"})
            .status != 0) {
        std::fprintf(stderr, "bench_scale: commit of the box failed\n");
        return 1;
    }
    MemoryCgroup cgroup(uint64_t(6) << 30);
    const auto evictBlob = [&] {
        const int fd = ::open(blob.c_str(), O_RDONLY);
        ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
        ::close(fd);
    };
    evictBlob();
    const Run six = runChild({"/bin/sh", "-c",
                              cgroup.enter() + "'" + bin + "' commit '" + atlas.string() +
                                  "' --recipe '" + recipes.six.string() +
                                  "' --name liver-colour --slabs " + slabs + " --threads " + threads +
                                  " --quiet"});
    const int64_t cgroupPeak = cgroup.peakBytes();
    if (six.status != 0) {
        std::fprintf(stderr, "bench_scale: the 6-step recipe by slabs failed (%d)\n", six.status);
        return 1;
    }
    evictBlob();
    const Run rep = runChild({"/bin/sh", "-c",
                              cgroup.enter() + "'" + bin + "' replay '" + atlas.string() +
                                  "' liver-colour --slabs " + slabs + " --threads " + threads +
                                  " --quiet"});

    const double genMbps = double(blobBytes) / 1e6 / gen.seconds;
    std::printf("\n| figure | ours | bound: dd iflag=direct of the blob | ratio | goal |\n"
                "|---|---|---|---|---|\n");
    char what[160];
    std::snprintf(what, sizeof what, "`phantom --into` %s (%.1f GB written, %.1f s)",
                  sizeArg.c_str(), double(blobBytes) / 1e9, gen.seconds);
    row(what, genMbps, readMbps, ">= 50%");
    std::snprintf(what, sizeof what, "`ingest` of %lld VH .raw slices (%.1f GB read, median %.1f s)",
                  static_cast<long long>(ingestSlices), double(rawBytes) / 1e9, ingestMedian);
    row(what, ingMbps, readMbps, ">= 50%");
    std::printf("| the same slices copied into one file and synced (`cat`, `sync`; median) | %.0f MB/s | "
                "| ingest / copy %.2f | |\n",
                catMbps, ingMbps / catMbps);
    std::printf("\n| liver alone at 1024^2 from the mapped blob, cache evicted | %.2f s | %lld hits | "
                "|\n|---|---|---|---|\n", organ.seconds, static_cast<long long>(organ.hits));
    std::printf("| read from the disk (read_bytes) | %.1f MB | %.3f%% of the source's %.1f GB | <= 2%% (%s) |\n",
                double(organ.diskBytes) / 1e6, 100.0 * double(organ.diskBytes) / double(organ.sourceBytes),
                double(organ.sourceBytes) / 1e9,
                double(organ.diskBytes) <= 0.02 * double(organ.sourceBytes) ? "met" : "missed");
    std::printf("| 8^3 bricks the samples touched | %.1f MB | %.3f%% | |\n",
                double(organ.touchedBytes) / 1e6,
                100.0 * double(organ.touchedBytes) / double(organ.sourceBytes));
    std::printf("\n| recipe by slabs | ours | bound: dd iflag=direct of the blob | ratio | goal |\n"
                "|---|---|---|---|---|\n");
    std::snprintf(what, sizeof what,
                  "6-step recipe by slabs of %s slices (`commit --slabs`), over the %.1f GB source (%.1f s)",
                  slabs.c_str(), double(blobBytes) / 1e9, six.seconds);
    row(what, double(blobBytes) / 1e6 / six.seconds, readMbps, ">= 50%");
    std::printf("| its replay by slabs (`replay --slabs`; rehashes the source, then runs the recipe "
                "and the entry it uses) | %.1f s | | | same hash (%s) |\n",
                rep.seconds, rep.status == 0 ? "met" : "missed");
    std::printf("\n| source layout, slices %lld .. %lld (%.1f GB, the render's z range), cache evicted | "
                "bytes on disk | write | sweep by 64-slice slabs | the render's bricks: read from the disk | their fetch |\n"
                "|---|---|---|---|---|---|\n",
                static_cast<long long>(tz0), static_cast<long long>(tz1), double(subBytes) / 1e9);
    for (const Layout& l : layouts)
        std::printf("| %s | %.2f GB (%.2f) | %s | %.0f MB/s | %.1f MB (%lld bricks) | %.2f s |\n", l.name.c_str(),
                    double(l.bytes) / 1e9, double(l.bytes) / double(subBytes),
                    l.writeSeconds > 0 ? (std::to_string(int(double(subBytes) / 1e6 / l.writeSeconds)) + " MB/s").c_str() : "",
                    double(subBytes) / 1e6 / cryoatlas::bench::median(l.sweeps), double(l.fetch.bytes) / 1e6,
                    static_cast<long long>(l.fetch.bricks), cryoatlas::bench::median(l.fetches));
    std::printf("(sweeps and fetches: medians of 3 rounds, the layouts alternating, each from an evicted cache)\n");
    std::printf("\n| process | peak RssAnon | peak RSS (VmHWM) | goal RssAnon |\n|---|---|---|---|\n");
    const auto memoryRow = [](const char* process, const Run& r) {
        std::printf("| %s | %.0f MiB | %.0f MiB | <= 4096 MiB (%s) |\n", process,
                    double(r.peakAnonKiB) / 1024, double(r.peakRssKiB) / 1024,
                    r.peakAnonKiB <= 4 * 1024 * 1024 ? "met" : "missed");
    };
    memoryRow("`phantom --into`", gen);
    memoryRow("`ingest`", ing);
    memoryRow("6-step `commit --slabs`", six);
    memoryRow("its `replay --slabs`", rep);
    if (cgroup.dir.empty())
        std::printf("(no memory cgroup could be made here: the recipe ran without the 6 GiB limit)\n");
    else
        std::printf("(both inside a 6 GiB memory cgroup, %s; its peak, page cache included: %.0f MiB)\n",
                    cgroup.v2 ? "v2" : "v1", double(cgroupPeak) / (1 << 20));
    std::printf("(dd read %.1f GB in %.1f s; the blob is %.1f GB, the volume %.1f GB)\n",
                double(blobFile) / 1e9, dd.seconds, double(blobFile) / 1e9, double(blobBytes) / 1e9);
    if (!keep) fs::remove_all(dir);
    return 0;
}
