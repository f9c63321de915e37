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
// It needs about 1.1 x the blob plus the .raw slices of disk under DIR; it says so and stops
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
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "atlas/app/source_views.h"
#include "atlas/core/image_file.h"
#include "atlas/core/mask_grid.h"
#include "bench_support.h"
#include "render/image_output.h"
#include "render/ray_caster.h"
#include "store/atlas.h"

namespace fs = std::filesystem;

namespace {

struct Run {
    int status = -1;
    double seconds = 0;
    int64_t peakAnonKiB = 0;  // the largest RssAnon sampled (every 20 ms)
    int64_t peakRssKiB = 0;   // VmHWM at the last sample
};

int64_t statusField(pid_t pid, const char* field) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    const size_t n = std::strlen(field);
    while (std::getline(f, line))
        if (line.compare(0, n, field) == 0) return std::atoll(line.c_str() + n + 1);
    return -1;
}

// Runs argv as a child process, sampling its memory until it exits.
Run runChild(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
        const int null = ::open("/dev/null", O_WRONLY);  // results; errors still reach stderr
        ::dup2(null, STDOUT_FILENO);
        execv(argv[0], argv.data());
        std::perror("execv");
        _exit(127);
    }
    Run r;
    for (;;) {
        int status = 0;
        const pid_t done = waitpid(pid, &status, WNOHANG);
        if (done == pid) {
            r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            break;
        }
        r.peakAnonKiB = std::max(r.peakAnonKiB, statusField(pid, "RssAnon:"));
        r.peakRssKiB = std::max(r.peakRssKiB, statusField(pid, "VmHWM:"));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

std::string cpuModel() {
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown CPU";
}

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

int64_t readBytesSoFar() {
    std::ifstream f("/proc/self/io");
    std::string key;
    int64_t value = 0;
    while (f >> key >> value)
        if (key == "read_bytes:") return value;
    return -1;
}

struct OrganRender {
    double seconds = 0;
    int64_t diskBytes = 0, touchedBytes = 0, sourceBytes = 0, hits = 0;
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
    const int64_t before = readBytesSoFar();
    const auto t0 = std::chrono::steady_clock::now();
    const auto result = cryoatlas::render::renderScene(scene, {e});
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.diskBytes = readBytesSoFar() - before;
    r.touchedBytes = field->bytesTouched();
    r.sourceBytes = field->bytes();
    r.hits = result.stats.hits;
    cryoatlas::render::writeRender(result.image, png, {});
    return r;
}

void row(const char* what, double mbps, double boundMbps, const char* goal) {
    const double ratio = mbps / boundMbps;
    std::printf("| %s | %.0f MB/s | %.0f MB/s | %.2f | %s (%s) |\n", what, mbps, boundMbps, ratio,
                goal, ratio >= 0.5 ? "met" : "missed");
}

}  // namespace

int main(int argc, char** argv) {
    int64_t size[3] = {2048, 1216, 5189};
    int64_t ingestSlices = 600;
    std::string threads = "0";
    fs::path dir = fs::temp_directory_path() / "cryoatlas-bench-scale";
    bool keep = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--size" && i + 1 < argc) {
            if (std::sscanf(argv[++i], "%lld,%lld,%lld", reinterpret_cast<long long*>(&size[0]),
                            reinterpret_cast<long long*>(&size[1]),
                            reinterpret_cast<long long*>(&size[2])) != 3) {
                std::fprintf(stderr, "bench_scale: --size X,Y,Z\n");
                return 2;
            }
        } else if (a == "--ingest-slices" && i + 1 < argc) {
            ingestSlices = std::atoll(argv[++i]);
        } else if (a == "--dir" && i + 1 < argc) {
            dir = argv[++i];
        } else if (a == "--threads" && i + 1 < argc) {
            threads = argv[++i];
        } else if (a == "--keep") {
            keep = true;
        } else {
            std::fprintf(stderr,
                         "usage: bench_scale [--size X,Y,Z] [--ingest-slices N] [--dir DIR] "
                         "[--threads N] [--keep]\n");
            return 2;
        }
    }
    ingestSlices = std::min(ingestSlices, size[2]);
    const uint64_t sliceBytes = uint64_t(size[0] * size[1]) * 3;
    const uint64_t blobBytes = sliceBytes * uint64_t(size[2]);
    const uint64_t rawBytes = sliceBytes * uint64_t(ingestSlices);
    const uint64_t need = blobBytes + blobBytes / 10 + 2 * rawBytes + (uint64_t(1) << 30);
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
    std::printf("\n| process | peak RssAnon | peak RSS (VmHWM) | goal RssAnon |\n|---|---|---|---|\n");
    std::printf("| `phantom --into` | %.0f MiB | %.0f MiB | <= 4096 MiB (%s) |\n",
                double(gen.peakAnonKiB) / 1024, double(gen.peakRssKiB) / 1024,
                gen.peakAnonKiB <= 4 * 1024 * 1024 ? "met" : "missed");
    std::printf("| `ingest` | %.0f MiB | %.0f MiB | <= 4096 MiB (%s) |\n",
                double(ing.peakAnonKiB) / 1024, double(ing.peakRssKiB) / 1024,
                ing.peakAnonKiB <= 4 * 1024 * 1024 ? "met" : "missed");
    std::printf("(dd read %.1f GB in %.1f s; the blob is %.1f GB, the volume %.1f GB)\n",
                double(blobFile) / 1e9, dd.seconds, double(blobFile) / 1e9, double(blobBytes) / 1e9);
    if (!keep) fs::remove_all(dir);
    return 0;
}
