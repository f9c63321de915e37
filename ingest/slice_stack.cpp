#include "ingest/slice_stack.h"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/image_file.h"
#include "atlas/core/parallel.h"
#include "atlas/core/text.h"
#include "ingest/natural_sort.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

namespace {

bool isImageName(const fs::path& p) {
    static const std::set<std::string> exts = {".png", ".tif", ".tiff", ".jpg", ".jpeg"};
    return exts.count(text::lower(p.extension().string())) > 0;
}

bool hasWildcard(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

std::vector<fs::path> expandPattern(const std::string& pattern) {
    const fs::path p(pattern);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    if (hasWildcard(dir.string()))
        throw InputError("slice pattern '" + pattern + "': wildcards are allowed only in the file " +
                         "name, not in the directory");
    if (!fs::is_directory(dir))
        throw InputError("slice pattern '" + pattern + "': directory " + dir.string() +
                         " does not exist");
    std::vector<fs::path> out;
    const std::string namePattern = p.filename().string();
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() &&
            fnmatch(namePattern.c_str(), e.path().filename().c_str(), FNM_PERIOD) == 0)
            out.push_back(e.path());
    return out;
}

struct SliceSpec {
    int width = 0, height = 0, channels = 0;
    bool sixteenBit = false;
};

std::string describe(const SliceSpec& s) {
    return std::to_string(s.width) + "x" + std::to_string(s.height) + ", " +
           std::to_string(s.channels) + " channel(s), " + (s.sixteenBit ? "16" : "8") + " bit";
}

SliceSpec openSpec(const ImageFileReader& in, const fs::path& file) {
    const ImageFileSpec& spec = in.spec();
    SliceSpec s;
    s.width = spec.width;
    s.height = spec.height;
    s.channels = spec.channels >= 3 ? 3 : 1;  // drop alpha; grey+alpha is grey
    if (spec.depth > 1)
        throw InputError("slice " + file.string() + " is itself a 3-D image; give 2-D slices");
    if (spec.bits == 0)
        throw InputError("slice " + file.string() + " has pixel type " + spec.typeName +
                         " (valid: 8- or 16-bit integer)");
    s.sixteenBit = spec.bits == 16;
    if (s.width <= 0 || s.height <= 0)
        throw InputError("slice " + file.string() + " has no pixels");
    return s;
}

/// A PNG must end with its IEND chunk. Checking this first refuses truncated files with our own
/// message, before libpng meets the missing bytes (and prints its own complaint to stderr).
void requireCompletePng(const fs::path& file) {
    if (text::lower(file.extension().string()) != ".png") return;
    static const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    static const unsigned char magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) throw InputError("cannot read slice " + file.string());
    unsigned char head[8] = {}, tail[12] = {};
    const bool okHead = std::fread(head, 1, 8, f) == 8;
    const bool okTail = std::fseek(f, -12, SEEK_END) == 0 && std::fread(tail, 1, 12, f) == 12;
    std::fclose(f);
    if (!okHead || std::memcmp(head, magic, 8) != 0)
        throw InputError("slice " + file.string() + " is not a PNG file (bad signature)");
    if (!okTail || std::memcmp(tail, iend, 12) != 0)
        throw InputError("slice " + file.string() + " is truncated (no PNG end chunk)");
}

std::unique_ptr<ImageFileReader> openSlice(const fs::path& file) {
    requireCompletePng(file);
    return std::make_unique<ImageFileReader>(file);
}

}  // namespace

std::vector<fs::path> listSliceFiles(const std::vector<std::string>& inputs,
                                     const std::vector<std::string>& skip) {
    if (inputs.empty()) throw UsageError("no slice files given");
    std::vector<fs::path> files;
    for (const std::string& in : inputs) {
        const fs::path p(in);
        if (fs::is_directory(p)) {
            for (const auto& e : fs::directory_iterator(p))
                if (e.is_regular_file() && isImageName(e.path())) files.push_back(e.path());
        } else if (hasWildcard(in)) {
            const auto matched = expandPattern(in);
            if (matched.empty()) throw InputError("slice pattern '" + in + "' matches no file");
            files.insert(files.end(), matched.begin(), matched.end());
        } else if (fs::is_regular_file(p)) {
            files.push_back(p);
        } else {
            throw InputError("slice input " + in + " is not a file, directory or pattern");
        }
    }
    naturalSort(files);
    files.erase(std::unique(files.begin(), files.end()), files.end());

    std::vector<bool> used(skip.size(), false);
    std::vector<fs::path> kept;
    for (const auto& f : files) {
        bool drop = false;
        for (size_t i = 0; i < skip.size(); ++i)
            if (f.filename() == skip[i] || f.stem() == skip[i]) drop = used[i] = true;
        if (!drop) kept.push_back(f);
    }
    for (size_t i = 0; i < skip.size(); ++i)
        if (!used[i]) throw InputError("skip " + skip[i] + " matches no slice file", "skip");
    if (kept.empty()) throw InputError("no slice images found in the given inputs");
    return kept;
}

namespace {

class SliceStackReader final : public SlabReader {
public:
    explicit SliceStackReader(std::vector<fs::path> files) : mFiles(std::move(files)) {
        if (mFiles.empty()) throw UsageError("no slice files given");
        auto in = openSlice(mFiles[0]);
        mFirst = openSpec(*in, mFiles[0]);
        mDims = {mFirst.width, mFirst.height, int64_t(mFiles.size())};
        mType = mFirst.channels == 3 ? VoxelType::Rgb8
                : mFirst.sixteenBit  ? VoxelType::UInt16
                                     : VoxelType::UInt8;
    }
    VoxelType type() const override { return mType; }
    const Dims& dims() const override { return mDims; }

    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) override {
        requireSlabFits(*this, z0, slab, "the slice stack");
        const Dims& sd = dimsOf(slab);
        const int64_t pixels = mDims[0] * mDims[1];
        std::visit([&](auto& vol) {
            using T = typename std::decay_t<decltype(vol)>::value_type;
            parallelFor(0, sd[2], 1, [&](int64_t z) {
                const fs::path& file = mFiles[size_t(z0 + z)];
                auto in = openSlice(file);
                const SliceSpec s = openSpec(*in, file);
                if (s.width != mFirst.width || s.height != mFirst.height ||
                    s.channels != mFirst.channels || s.sixteenBit != mFirst.sixteenBit)
                    throw InputError("slice " + file.string() + " is " + describe(s) +
                                     ", but the first slice " + mFiles[0].string() + " is " +
                                     describe(mFirst) + "; every slice must match the first");
                if constexpr (std::is_same_v<T, Rgb8>) {
                    if (!s.sixteenBit) {
                        in->read(s.channels, 8, vol.slice(z));
                    } else {
                        // 16-bit colour: round to 8 bits (Rgb8 is the colour voxel type).
                        std::vector<uint16_t> wide(size_t(pixels) * 3);
                        in->read(s.channels, 16, wide.data());
                        uint8_t* dst = reinterpret_cast<uint8_t*>(vol.slice(z));
                        for (size_t i = 0; i < wide.size(); ++i)
                            dst[i] = uint8_t((uint32_t(wide[i]) * 255 + 32767) / 65535);
                    }
                } else if constexpr (!std::is_same_v<T, float>) {
                    in->read(s.channels, std::is_same_v<T, uint16_t> ? 16 : 8, vol.slice(z));
                }
                progress.advance();
            }, threaded);
        }, slab);
    }

private:
    std::vector<fs::path> mFiles;
    SliceSpec mFirst;
    Dims mDims{0, 0, 0};
    VoxelType mType = VoxelType::UInt8;
};

}  // namespace

std::unique_ptr<SlabReader> openSliceStack(const std::vector<fs::path>& files) {
    return std::make_unique<SliceStackReader>(files);
}

AnyVolume readSliceStack(const std::vector<fs::path>& files, Progress& progress, bool threaded) {
    return readWhole(*openSliceStack(files), "slices", progress, threaded);
}

void writeSliceImage(const AnyVolume& volume, int64_t z, const fs::path& path, double lo,
                     double hi) {
    const Dims& d = dimsOf(volume);
    if (z < 0 || z >= d[2])
        throw UsageError("slice z = " + std::to_string(z) + " is outside [0, " +
                         std::to_string(d[2] - 1) + "]");
    std::visit([&](const auto& vol) {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        constexpr int channels = std::is_same_v<T, Rgb8> ? 3 : 1;
        std::vector<uint8_t> scaled;
        const void* pixels = vol.slice(z);
        if constexpr (std::is_same_v<T, float> || std::is_same_v<T, uint16_t>) {
            // Wide scalars are windowed to 8 bits for viewing: [lo, hi], or the slice's range.
            const T* s = vol.slice(z);
            const int64_t n = d[0] * d[1];
            double a = lo, b = hi;
            if (!(a < b)) {
                a = INFINITY;
                b = -INFINITY;
                for (int64_t i = 0; i < n; ++i) {
                    if (!std::isfinite(double(s[i]))) continue;
                    a = std::min(a, double(s[i]));
                    b = std::max(b, double(s[i]));
                }
                if (!(a < b)) b = (std::isfinite(a) ? a : (a = 0.0)) + 1.0;
            }
            scaled.resize(size_t(n));
            for (int64_t i = 0; i < n; ++i) {
                const double v = std::isfinite(double(s[i])) ? double(s[i]) : a;
                scaled[size_t(i)] =
                    uint8_t(std::clamp(std::lround((v - a) / (b - a) * 255.0), 0L, 255L));
            }
            pixels = scaled.data();
        }
        writeImageFile(path, int(d[0]), int(d[1]), channels, 8, pixels);
    }, volume);
}

void writeSliceStack(const AnyVolume& volume, const fs::path& dir, const std::string& prefix,
                     int compression, Progress& progress, bool threaded) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
    const Dims& d = dimsOf(volume);
    progress.begin("writing slices", d[2], "slices");
    std::visit([&](const auto& vol) {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        const int channels = std::is_same_v<T, Rgb8> ? 3 : 1;
        const int bits = std::is_same_v<T, uint16_t> ? 16 : 8;
        if constexpr (std::is_same_v<T, float>) {
            throw UsageError("writeSliceStack: float volumes have no lossless PNG form");
        } else {
            parallelFor(0, d[2], 1, [&](int64_t z) {
                char name[32];
                std::snprintf(name, sizeof name, "%04lld.png", static_cast<long long>(z));
                const fs::path file = dir / (prefix + name);
                writeImageFile(file, int(d[0]), int(d[1]), channels, bits, vol.slice(z),
                               std::clamp(compression, 0, 9));
                progress.advance();
            }, threaded);
        }
    }, volume);
    progress.end();
}

}  // namespace cryoatlas::ingest
