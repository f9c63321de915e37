// Entry blobs: an atlas entry version's mask as we store it (writeMaskGrid: a canonical sparse
// MaskGrid, gzip-wrapped .vdb stream) beside what a .nrrd / .seg.nrrd holds (the dense uint8
// mask, gzip-6, written by ingest::writeNrrd), measured on the same masks in the same run:
//   - the phantom's objects (makePhantom with default options, one mask per label);
//   - a 512^3 solid sphere of radius 200 and a 512^3 noise-blob mask (20% foreground).
// Per mask: file sizes and their ratio (goal: no larger), and load times, medians of several
// runs: readMaskGrid + maskFromGrid (the entry in memory as a Mask), readMaskGrid alone (the
// sparse grid, what render can traverse), and readNrrd + Mask::fromBytes; ratio = ours / NRRD
// (goal: faster, i.e. < 1). The bare .vdb stream's size is printed too, to show what the gzip
// wrapper buys, and the write times (gridFromMask + writeMaskGrid beside Mask::toBytes +
// writeNrrd), for information. Single machine, all threads.
//   bench_entry_blob [--runs R] [--size N]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "bench_masks.h"
#include "bench_support.h"
#include "ingest/compression.h"
#include "ingest/nrrd.h"
#include "ingest/phantom.h"

using namespace cryoatlas;
namespace fs = std::filesystem;

namespace {

struct Row {
    std::string name;
    int64_t voxels = 0;
    uint64_t leaves = 0, tiles = 0;
    uintmax_t vdbBytes = 0, bareBytes = 0, nrrdBytes = 0;
    double writeS = 0, writeNrrdS = 0, loadMaskS = 0, loadGridS = 0, loadNrrdS = 0;
};

std::string readAll(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

Row measure(const std::string& name, const Mask& mask, const fs::path& dir, int runs) {
    Row r;
    r.name = name;
    r.voxels = mask.count();
    const fs::path vdb = dir / (name + ".vdb.gz"), nrrd = dir / (name + ".nrrd");

    r.writeS = bench::medianSeconds(std::max(1, runs / 2), [&] {
        writeMaskGrid(*gridFromMask(mask), vdb, {{"entry", name}});
    });
    {
        const auto grid = gridFromMask(mask);
        r.leaves = grid->tree().leafCount();
        r.tiles = grid->tree().activeTileCount();
    }
    r.writeNrrdS = bench::medianSeconds(std::max(1, runs / 2), [&] {
        ingest::writeNrrd(AnyVolume(mask.toBytes()), nrrd, ingest::NrrdEncoding::Gzip);
    });
    r.vdbBytes = fs::file_size(vdb);
    r.nrrdBytes = fs::file_size(nrrd);
    const std::string gz = readAll(vdb);
    r.bareBytes = ingest::inflateBytes(reinterpret_cast<const uint8_t*>(gz.data()), gz.size(), -1,
                                       vdb.string())
                      .size();

    // Check the three loads agree before timing them.
    const Mask fromVdb = maskFromGrid(*readMaskGrid(vdb), mask.dims(), mask.geometry());
    const Mask fromNrrd = Mask::fromBytes(std::get<Volume<uint8_t>>(ingest::readNrrd(nrrd)));
    if (!fromVdb.sameBits(mask) || !fromNrrd.sameBits(mask)) {
        std::fprintf(stderr, "%s: a load does not give back the mask\n", name.c_str());
        std::exit(1);
    }
    r.loadMaskS = bench::medianSeconds(runs, [&] {
        const Mask m = maskFromGrid(*readMaskGrid(vdb), mask.dims(), mask.geometry());
        if (m.dims() != mask.dims()) std::abort();
    });
    r.loadGridS = bench::medianSeconds(runs, [&] {
        if (!readMaskGrid(vdb)) std::abort();
    });
    r.loadNrrdS = bench::medianSeconds(runs, [&] {
        const Mask m = Mask::fromBytes(std::get<Volume<uint8_t>>(ingest::readNrrd(nrrd)));
        if (m.dims() != mask.dims()) std::abort();
    });
    fs::remove(vdb);
    fs::remove(nrrd);
    return r;
}

void print(const Row& r) {
    std::printf(
        "%-22s %10lld %7llu %6llu | %10ju %10ju %10ju %6.3f | %8.2f %8.2f %8.2f %6.3f | %8.1f "
        "%8.1f\n",
        r.name.c_str(), static_cast<long long>(r.voxels), static_cast<unsigned long long>(r.leaves),
        static_cast<unsigned long long>(r.tiles), r.bareBytes, r.vdbBytes, r.nrrdBytes,
        double(r.vdbBytes) / double(r.nrrdBytes), 1e3 * r.loadMaskS, 1e3 * r.loadGridS,
        1e3 * r.loadNrrdS, r.loadMaskS / r.loadNrrdS, 1e3 * r.writeS, 1e3 * r.writeNrrdS);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    int runs = 7;
    int64_t size = 512;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--runs")) runs = std::max(1, std::atoi(argv[i + 1]));
        if (!std::strcmp(argv[i], "--size")) size = std::max<int64_t>(16, std::atoll(argv[i + 1]));
    }
    const fs::path dir = fs::temp_directory_path() / "cryoatlas_bench_entry_blob";
    fs::create_directories(dir);

    std::printf("entry blob: ours = writeMaskGrid (.vdb.gz), peer = gzip-6 dense uint8 NRRD\n");
    std::printf(
        "load ours = readMaskGrid + maskFromGrid; grid = readMaskGrid alone; nrrd = "
        "readNrrd + Mask::fromBytes; medians of %d runs, ms\n\n",
        runs);
    std::printf("%-22s %10s %7s %6s | %10s %10s %10s %6s | %8s %8s %8s %6s | %8s %8s\n", "mask",
                "voxels", "leaves", "tiles", "bare.vdb", "vdb.gz", "nrrd.gz", "size", "ours",
                "grid", "nrrd", "load", "write", "write");
    std::printf("%-22s %10s %7s %6s | %10s %10s %10s %6s | %8s %8s %8s %6s | %8s %8s\n", "", "", "",
                "", "bytes", "bytes", "bytes", "ratio", "ms", "ms", "ms", "ratio", "ours ms",
                "nrrd ms");

    std::vector<Row> rows;
    {
        const ingest::Phantom phantom = ingest::makePhantom(ingest::PhantomOptions{});
        const auto objects = ingest::phantomObjects(ingest::PhantomOptions{}.seed);
        const Volume<uint8_t>& labels = phantom.labels;
        for (const auto& object : objects) {
            Volume<uint8_t> bytes(labels.dims(), 0, labels.geometry());
            for (int64_t i = 0; i < labels.size(); ++i)
                bytes.data()[i] = labels.data()[i] == object.label;
            const Mask mask = Mask::fromBytes(bytes);
            if (mask.count() == 0) continue;  // painted over entirely
            rows.push_back(
                measure(std::to_string(object.label) + "_" + object.name, mask, dir, runs));
            print(rows.back());
        }
    }
    {
        const int64_t n = size;
        Mask sphere({n, n, n});
        const double c = 0.5 * double(n - 1), r = double(n) * 200.0 / 512.0;
        for (int64_t z = 0; z < n; ++z)
            for (int64_t y = 0; y < n; ++y) {
                const double dy = double(y) - c, dz = double(z) - c, q = r * r - dy * dy - dz * dz;
                if (q < 0) continue;
                for (int64_t x = 0; x < n; ++x) {
                    const double dx = double(x) - c;
                    if (dx * dx <= q) sphere.set(x, y, z, true);
                }
            }
        rows.push_back(measure("sphere_" + std::to_string(n), sphere, dir, std::max(3, runs / 2)));
        print(rows.back());
        rows.push_back(measure("blobs_" + std::to_string(n), bench::blobMask(n, 0.2, 8, 7), dir,
                               std::max(3, runs / 2)));
        print(rows.back());
    }

    double worstSize = 0, worstLoad = 0;
    for (const Row& r : rows) {
        worstSize = std::max(worstSize, double(r.vdbBytes) / double(r.nrrdBytes));
        worstLoad = std::max(worstLoad, r.loadMaskS / r.loadNrrdS);
    }
    std::printf(
        "\ngoal size <= nrrd: worst ratio %.3f (%s); goal load faster: worst ratio %.3f "
        "(%s)\n",
        worstSize, worstSize <= 1.0 ? "met" : "NOT met", worstLoad,
        worstLoad < 1.0 ? "met" : "NOT met");
    fs::remove_all(dir);
    return 0;
}
