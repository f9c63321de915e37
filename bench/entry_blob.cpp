// Entry blobs: an atlas entry version's mask as we store it (gridFromMask + writeMaskGrid: a
// canonical sparse MaskGrid, its .vdb stream in chunked zstd frames) beside what a .nrrd /
// .seg.nrrd holds (Mask::toBytes + ingest::writeNrrd: the dense uint8 mask, gzip-6), measured on
// the same masks in the same run:
//   - the phantom's objects (makePhantom with default options, one mask per label);
//   - a 512^3 solid sphere of radius 200 and a 512^3 noise-blob mask (20% foreground).
// Per mask, ours beside the NRRD, medians of several runs (ours and the NRRD alternate, so load
// on the machine weighs on both alike), and ratio = ours / NRRD with its goal:
//   write  gridFromMask + writeMaskGrid   vs Mask::toBytes + writeNrrd    goal ratio <= 1
//   read   readMaskGrid + maskFromGrid    vs readNrrd + Mask::fromBytes  goal ratio < 1
//   bytes  the blob                       vs the .nrrd                   goal ratio <= 1
// and, for information, readMaskGrid alone (the sparse grid, what render traverses), the bare
// .vdb stream's size and the tree's leaves and tiles. All threads of the machine.
//
// --codecs adds, per mask, the candidates for the blob's codec measured on the same stream:
// OpenVDB's own COMPRESS_BLOSC (bare, and inside zstd), the old form (one gzip-9 member, one
// thread here) and chunked zstd at several levels (compressChunkedZstd, all threads); ms are
// the codec alone, without gridFromMask, the archive write or the file.
//   bench_entry_blob [--runs R] [--size N] [--codecs]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <openvdb/io/Compression.h>
#include <openvdb/io/Stream.h>

#include "atlas/core/chunked_zstd.h"
#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "bench_masks.h"
#include "bench_arguments.h"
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
    uintmax_t blobBytes = 0, bareBytes = 0, nrrdBytes = 0;
    double writeS = 0, writeNrrdS = 0, readS = 0, readGridS = 0, readNrrdS = 0;
    double writeRatio() const { return writeS / writeNrrdS; }
    double readRatio() const { return readS / readNrrdS; }
    double sizeRatio() const { return double(blobBytes) / double(nrrdBytes); }
};

std::string readAll(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

double seconds(const std::function<void()>& fn) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// Medians of `runs` alternating timings of a and b.
std::pair<double, double> alternate(int runs, const std::function<void()>& a,
                                    const std::function<void()>& b) {
    std::vector<double> ta, tb;
    for (int i = 0; i < runs; ++i) {
        ta.push_back(seconds(a));
        tb.push_back(seconds(b));
    }
    return {bench::median(ta), bench::median(tb)};
}

// The .vdb stream of `grid` as OpenVDB's own writer makes it with `compression` flags.
std::string vdbStream(const openvdb::MaskGrid& grid, uint32_t compression) {
    std::ostringstream os(std::ios::binary);
    openvdb::io::Stream stream(os);
    stream.setCompression(compression);
    stream.setGridStatsMetadataEnabled(true);
    stream.write(openvdb::GridCPtrVec{openvdb::MaskGrid::ConstPtr(&grid, [](const void*) {})});
    return std::move(os).str();
}

void printCodecs(const Row& r, const Mask& mask, const std::string& blob, int runs) {
    const std::string bare = decompressChunkedZstd(blob, r.name);
    const auto grid = gridFromMask(mask);
    std::string blosc;
    const double bloscS = bench::medianSeconds(runs, [&] {
        blosc = vdbStream(*grid, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    });
    const double activeS = bench::medianSeconds(
        runs, [&] { (void)vdbStream(*grid, openvdb::io::COMPRESS_ACTIVE_MASK); });
    const double n = double(r.nrrdBytes);
    std::printf(
        "  %-20s bare stream %9zu B (%5.2f x nrrd, %6.1f ms to write); COMPRESS_BLOSC: "
        "%9zu B (%5.2f x nrrd, %6.1f ms)\n",
        "", bare.size(), double(bare.size()) / n, 1e3 * activeS, blosc.size(),
        double(blosc.size()) / n, 1e3 * bloscS);
    std::vector<uint8_t> gz;
    const double gzS = bench::medianSeconds(std::max(1, runs / 2), [&] {
        gz = ingest::gzipBytes(reinterpret_cast<const uint8_t*>(bare.data()), bare.size(), 9);
    });
    std::printf("  %-20s %-26s %9zu B %5.3f x nrrd %8.1f ms\n", "", "old: gzip-9 (one thread)",
                gz.size(), double(gz.size()) / n, 1e3 * gzS);
    for (int level : {1, 3, 6, 9, 12, 15, 19}) {
        for (const bool withBlosc : {false, true}) {
            if (withBlosc && level != 9) continue;
            const std::string& in = withBlosc ? blosc : bare;
            std::string z;
            const double s = bench::medianSeconds(
                runs, [&] { z = compressChunkedZstd(in, level, size_t(1) << 20, r.name); });
            const std::string label =
                "zstd-" + std::to_string(level) + " 1 MiB frames" + (withBlosc ? " on BLOSC" : "");
            std::printf("  %-20s %-26s %9zu B %5.3f x nrrd %8.1f ms\n", "", label.c_str(), z.size(),
                        double(z.size()) / n, 1e3 * s);
        }
    }
    std::fflush(stdout);
}

Row measure(const std::string& name, const Mask& mask, const fs::path& dir, int runs, bool codecs) {
    Row r;
    r.name = name;
    r.voxels = mask.count();
    const fs::path blob = dir / (name + ".vdb.zst"), nrrd = dir / (name + ".nrrd");

    std::tie(r.writeS, r.writeNrrdS) = alternate(
        runs,
        [&] {
            writeMaskGrid(*gridFromMask(mask), blob, {{"entry", name}});
        },
        [&] { ingest::writeNrrd(AnyVolume(mask.toBytes()), nrrd, ingest::NrrdEncoding::Gzip); });
    {
        const auto grid = gridFromMask(mask);
        r.leaves = grid->tree().leafCount();
        r.tiles = grid->tree().activeTileCount();
    }
    r.blobBytes = fs::file_size(blob);
    r.nrrdBytes = fs::file_size(nrrd);
    const std::string bytes = readAll(blob);
    r.bareBytes = decompressChunkedZstd(bytes, blob.string()).size();

    // Check the loads agree before timing them.
    const Mask fromBlob = maskFromGrid(*readMaskGrid(blob), mask.dims(), mask.geometry());
    const Mask fromNrrd = Mask::fromBytes(std::get<Volume<uint8_t>>(ingest::readNrrd(nrrd)));
    if (!fromBlob.sameBits(mask) || !fromNrrd.sameBits(mask)) {
        std::fprintf(stderr, "%s: a load does not give back the mask\n", name.c_str());
        std::exit(1);
    }
    std::tie(r.readS, r.readNrrdS) = alternate(
        runs,
        [&] {
            const Mask m = maskFromGrid(*readMaskGrid(blob), mask.dims(), mask.geometry());
            if (m.dims() != mask.dims()) std::abort();
        },
        [&] {
            const Mask m = Mask::fromBytes(std::get<Volume<uint8_t>>(ingest::readNrrd(nrrd)));
            if (m.dims() != mask.dims()) std::abort();
        });
    r.readGridS = bench::medianSeconds(runs, [&] {
        if (!readMaskGrid(blob)) std::abort();
    });
    fs::remove(blob);
    fs::remove(nrrd);

    const auto mark = [](bool met) { return met ? "ok" : "MISS"; };
    std::printf(
        "%-22s %9.2f %9.2f %5.2f %-4s | %8.2f %8.2f %5.3f %-4s | %9ju %9ju %5.3f %-4s | %7.2f "
        "%9ju %6llu %6llu\n",
        r.name.c_str(), 1e3 * r.writeS, 1e3 * r.writeNrrdS, r.writeRatio(),
        mark(r.writeRatio() <= 1.0), 1e3 * r.readS, 1e3 * r.readNrrdS, r.readRatio(),
        mark(r.readRatio() < 1.0), r.blobBytes, r.nrrdBytes, r.sizeRatio(),
        mark(r.sizeRatio() <= 1.0), 1e3 * r.readGridS, r.bareBytes,
        static_cast<unsigned long long>(r.leaves), static_cast<unsigned long long>(r.tiles));
    std::fflush(stdout);
    if (codecs) printCodecs(r, mask, bytes, runs);
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--runs R] [--size N] [--codecs]");
    const int runs = int(args.integer("--runs", 7, 1, 1000));
    const int64_t size = args.integer("--size", 512, 16, 4096);
    const bool codecs = args.flag("--codecs");
    args.finish();
    const fs::path dir = fs::temp_directory_path() / "cryoatlas_bench_entry_blob";
    fs::create_directories(dir);

    std::printf(
        "entry blob: ours = gridFromMask + writeMaskGrid (.vdb stream in chunked zstd), peer = "
        "gzip-6 dense uint8 NRRD\n"
        "write = ours vs Mask::toBytes + writeNrrd; read = readMaskGrid + maskFromGrid vs "
        "readNrrd + Mask::fromBytes;\ngrid = readMaskGrid alone; medians of %d runs (%d for the "
        "512^3 masks), ms; ratio = ours / nrrd\n\n",
        runs, std::min(runs, 5) | 1);
    std::printf("%-22s %9s %9s %5s %-4s | %8s %8s %5s %-4s | %9s %9s %5s %-4s | %7s %9s %6s %6s\n",
                "mask", "write", "write", "", "goal", "read", "read", "", "goal", "bytes", "bytes",
                "", "goal", "grid", "bare.vdb", "leaves", "tiles");
    std::printf("%-22s %9s %9s %5s %-4s | %8s %8s %5s %-4s | %9s %9s %5s %-4s | %7s %9s %6s %6s\n",
                "", "ours", "nrrd", "ratio", "<=1", "ours", "nrrd", "ratio", "<1", "ours", "nrrd",
                "ratio", "<=1", "ms", "bytes", "", "");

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
                measure(std::to_string(object.label) + "_" + object.name, mask, dir, runs, codecs));
        }
    }
    {
        const int64_t n = size;
        const int bigRuns = std::min(runs, 5) | 1;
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
        rows.push_back(measure("sphere_" + std::to_string(n), sphere, dir, bigRuns, codecs));
        rows.push_back(measure("blobs_" + std::to_string(n), bench::blobMask(n, 0.2, 8, 7), dir,
                               bigRuns, codecs));
    }

    double worstWrite = 0, worstRead = 0, worstSize = 0;
    std::string atWrite, atRead, atSize;
    for (const Row& r : rows) {
        if (r.writeRatio() > worstWrite) worstWrite = r.writeRatio(), atWrite = r.name;
        if (r.readRatio() > worstRead) worstRead = r.readRatio(), atRead = r.name;
        if (r.sizeRatio() > worstSize) worstSize = r.sizeRatio(), atSize = r.name;
    }
    std::printf("\ngoal write no slower than nrrd: worst ratio %.3f (%s): %s\n", worstWrite,
                atWrite.c_str(), worstWrite <= 1.0 ? "met" : "NOT met");
    std::printf("goal read faster than nrrd:     worst ratio %.3f (%s): %s\n", worstRead,
                atRead.c_str(), worstRead < 1.0 ? "met" : "NOT met");
    std::printf("goal size no larger than nrrd:  worst ratio %.3f (%s): %s\n", worstSize,
                atSize.c_str(), worstSize <= 1.0 ? "met" : "NOT met");
    fs::remove_all(dir);
    return 0;
}
