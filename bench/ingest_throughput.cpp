// Ingest throughput: how close is reading a slice stack (PNG decode into one Volume) to a plain
// read of the same files (`cat` to /dev/null)? Both run on the same files in the same run, after
// one warm-up read, so both are served from the page cache and the ratio is the decode cost.
// Figures are medians of 5 runs, in MB/s of file bytes.
//   bench_ingest_throughput [--threads N] [--runs R]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "atlas/core/parallel.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "ingest/phantom.h"
#include "ingest/slice_stack.h"

namespace fs = std::filesystem;
using namespace cryoatlas;

namespace {

void compare(const std::string& label, const std::vector<fs::path>& files, int runs) {
    uintmax_t bytes = 0;
    std::string list;
    for (const auto& f : files) {
        bytes += fs::file_size(f);
        list += " '" + f.string() + "'";
    }
    const std::string cat = "cat" + list + " > /dev/null";
    if (std::system(cat.c_str()) != 0) std::fprintf(stderr, "warning: cat failed\n");  // warm-up
    const double tCat = bench::medianSeconds(runs, [&] {
        if (std::system(cat.c_str()) != 0) std::fprintf(stderr, "warning: cat failed\n");
    });
    size_t voxelBytes = 0;
    const double tIngest = bench::medianSeconds(runs, [&] {
        const AnyVolume v = ingest::readSliceStack(files);
        voxelBytes = byteCount(v);
    });
    const double mb = double(bytes) / 1e6;
    std::printf("%-28s %5zu files %8.1f MB | cat %8.1f MB/s | ingest %8.1f MB/s (%7.1f MB/s of "
                "voxels) | ingest/cat %.3f\n",
                label.c_str(), files.size(), mb, mb / tCat, mb / tIngest,
                double(voxelBytes) / 1e6 / tIngest, tCat / tIngest);
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--threads N] [--runs R]");
    const int threads = int(args.integer("--threads", 0, 0, 1024));
    const int runs = int(args.integer("--runs", 5, 1, 1000));
    args.finish();
    ThreadLimit limit(threads);
    std::printf("ingest throughput, median of %d runs, %d thread(s)\n", runs, ThreadLimit::current());

    if (auto data = bench::realDataDir(); data && fs::is_directory(*data / "frog" / "color")) {
        compare("frog colour stack (real)",
                ingest::listSliceFiles({(*data / "frog" / "color").string()}, {"15.png"}), runs);
    } else {
        std::printf("frog colour stack: skipped: no real data\n");
    }

    const fs::path tmp = fs::temp_directory_path() / "cryoatlas-bench-ingest";
    fs::remove_all(tmp);
    ingest::PhantomOptions o;
    o.size = {512, 512, 400};
    const ingest::Phantom ph = ingest::makePhantom(o);
    ingest::writeSliceStack(AnyVolume(ph.rgb), tmp / "rgb");
    compare("phantom 512x512x400 RGB", ingest::listSliceFiles({(tmp / "rgb").string()}), runs);
    fs::remove_all(tmp);
    return 0;
}
