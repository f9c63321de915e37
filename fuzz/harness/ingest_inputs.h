// How each ingest parser is fed one fuzz input, and what must hold when it accepts one. A parser
// may refuse any input with a cryoatlas::Error; anything else (a crash, a sanitizer report, another
// exception type, a HarnessFailure) is a finding. Accepted volumes must survive a round trip
// through writeNrrd (raw) and readNrrd: same type, dims and voxel bytes, the same geometry to
// 1e-9, because whatever cryoatlas reads it must be able to store and read back (sources are kept
// as NRRD blobs). Volume files must also read the same by slabs, the route large sources take
// into an atlas. Used by fuzz/fuzz_*.cpp and by tests/ingest/fuzz_regression_test.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/slab_reader.h"
#include "atlas/core/volume.h"
#include "fuzz/harness/scratch.h"
#include "ingest/metaimage.h"
#include "ingest/nifti.h"
#include "ingest/nrrd.h"
#include "ingest/registration.h"
#include "ingest/vh_raw.h"
#include "ingest/volume_file.h"
#include "ingest/zoom_segments.h"

namespace cryoatlas::fuzz {

namespace detail {

inline bool near(double a, double b, double tolerance) {
    return std::abs(a - b) <= tolerance * std::max(1.0, std::max(std::abs(a), std::abs(b)));
}

}  // namespace detail

/// Throws HarnessFailure unless `volume` writes as NRRD and reads back the same.
inline void checkNrrdRoundTrip(const AnyVolume& volume) {
    const auto path = Scratch::get().dir() / "roundtrip.nrrd";
    AnyVolume back;
    try {
        ingest::writeNrrd(volume, path, ingest::NrrdEncoding::Raw);
        back = ingest::readNrrd(path);
    } catch (const Error& e) {
        throw HarnessFailure(std::string("NRRD round trip of an accepted volume failed: ") +
                             e.what());
    }
    if (voxelTypeOf(back) != voxelTypeOf(volume) || dimsOf(back) != dimsOf(volume))
        throw HarnessFailure("NRRD round trip changed the voxel type or dims");
    if (byteCount(back) != byteCount(volume) ||
        std::memcmp(bytesOf(back), bytesOf(volume), byteCount(volume)) != 0)
        throw HarnessFailure("NRRD round trip changed the voxel bytes");
    const Geometry &g = geometryOf(volume), &h = geometryOf(back);
    for (int a = 0; a < 3; ++a) {
        if (!detail::near(g.spacing[a], h.spacing[a], 1e-9) ||
            !detail::near(g.origin[a], h.origin[a], 1e-9))
            throw HarnessFailure("NRRD round trip changed the spacing or origin");
        for (int r = 0; r < 3; ++r)
            if (!detail::near(g.direction[a][r], h.direction[a][r], 1e-9))
                throw HarnessFailure("NRRD round trip changed the directions");
    }
}

/// The input is a .nrrd (attached data) or a .nhdr header whose "data file: data.raw" follows
/// kDataMarker. All three readers see it: readNrrdLayers (whose single layer, when it has one,
/// must be what readNrrd gives) and probeRawNrrd (whose layout, when it accepts the file, readNrrd
/// must accept and agree with, voxel bytes included); readNrrd's refusal is the input's outcome.
inline void feedNrrd(std::string_view input) {
    const auto path = Scratch::get().writeWithData("in.nrrd", input);
    std::optional<ingest::NrrdRawLayout> probe;
    try {
        probe = ingest::probeRawNrrd(path);
    } catch (const Error&) {
    }
    std::optional<ingest::NrrdLayers> layers;
    try {
        layers = ingest::readNrrdLayers(path);
        for (const AnyVolume& layer : layers->layers) checkNrrdRoundTrip(layer);
    } catch (const Error&) {
    }
    AnyVolume v;
    try {
        v = ingest::readNrrd(path);
    } catch (const Error& e) {
        // probeRawNrrd reads only the header, so refusing NaN or Inf samples is readNrrd's job.
        const bool values = probe && probe->type == VoxelType::Float32 &&
                            std::string(e.what()).find("NaN or infinite") != std::string::npos;
        if (probe && !values)
            throw HarnessFailure(std::string("probeRawNrrd accepts what readNrrd refuses: ") +
                                 e.what());
        throw;
    }
    checkNrrdRoundTrip(v);
    if (layers && layers->layers.size() == 1) {
        const AnyVolume& l = layers->layers[0];
        if (voxelTypeOf(l) != voxelTypeOf(v) || dimsOf(l) != dimsOf(v) ||
            !(geometryOf(l) == geometryOf(v)) ||
            std::memcmp(bytesOf(l), bytesOf(v), byteCount(v)) != 0)
            throw HarnessFailure("readNrrdLayers and readNrrd disagree on a one-layer file");
    }
    if (probe) {
        if (probe->type != voxelTypeOf(v) || probe->dims != dimsOf(v) ||
            !(probe->geometry == geometryOf(v)) || probe->dataBytes != byteCount(v))
            throw HarnessFailure("probeRawNrrd and readNrrd disagree on the layout");
        const std::string file = Scratch::get().dir().string() + "/in.nrrd";
        std::ifstream f(file, std::ios::binary);
        std::string bytes(size_t(probe->dataBytes), '\0');
        f.seekg(std::streamoff(probe->dataOffset));
        f.read(bytes.data(), std::streamsize(bytes.size()));
        if (!f) throw HarnessFailure("probeRawNrrd: the data it promises is not in the file");
        if ((!probe->bigEndian || voxelBytes(probe->type) == 1) &&
            std::memcmp(bytes.data(), bytesOf(v), bytes.size()) != 0)
            throw HarnessFailure("probeRawNrrd's data offset does not hold readNrrd's voxels");
    }
}

/// The input is a .mha (ElementDataFile = LOCAL) or a .mhd header whose data.raw / data.zraw
/// follows kDataMarker.
inline void feedMetaImage(std::string_view input) {
    checkNrrdRoundTrip(ingest::readMetaImage(Scratch::get().writeWithData("in.mhd", input)));
}

/// The input is one .nii or .nii.gz file.
inline void feedNifti(std::string_view input) {
    checkNrrdRoundTrip(ingest::readNifti(Scratch::get().write("in.nii", input)));
}

/// The first byte picks the file name's extension (readVolumeFile dispatches on it; some are
/// not volume files at all), the rest is the file as for feedNrrd.
/// Throws HarnessFailure unless the slab reader of `path` (openVolumeFile, which inflates
/// compressed data as it streams, where the whole-volume readers inflate in memory) gives
/// `whole`'s type, dims and bytes: by slabs of 1 and of 3 slices, and slab 0 again after the
/// last (a compressed stream starts over).
inline void checkSlabsMatch(const std::filesystem::path& path, const AnyVolume& whole) {
    std::unique_ptr<SlabReader> reader;
    try {
        reader = ingest::openVolumeFile(path);
    } catch (const Error& e) {
        throw HarnessFailure(std::string("read whole, but its slab reader refused it: ") + e.what());
    }
    const Dims& d = dimsOf(whole);
    if (reader->type() != voxelTypeOf(whole) || reader->dims() != d)
        throw HarnessFailure("the slab reader gives another voxel type or dims than the whole read");
    const size_t sliceBytes = size_t(d[0] * d[1]) * voxelBytes(voxelTypeOf(whole));
    auto readAndCompare = [&](int64_t z0, int64_t n) {
        AnyVolume slab = makeVolume(voxelTypeOf(whole), {d[0], d[1], n});
        try {
            reader->read(z0, slab, Progress::none(), false);
        } catch (const Error& e) {
            throw HarnessFailure("read whole, but slab " + std::to_string(z0) + " +" +
                                 std::to_string(n) + " was refused: " + e.what());
        }
        if (std::memcmp(bytesOf(slab), bytesOf(whole) + size_t(z0) * sliceBytes, size_t(n) * sliceBytes) != 0)
            throw HarnessFailure("slab " + std::to_string(z0) + " +" + std::to_string(n) +
                                 " differs from the whole read");
    };
    for (int64_t depth : {int64_t(1), int64_t(3)})
        for (int64_t z0 = 0; z0 < d[2]; z0 += depth) readAndCompare(z0, std::min(depth, d[2] - z0));
    if (d[2] > 0) readAndCompare(0, 1);
}

inline void feedVolumeFile(std::string_view input) {
    static const char* const kNames[] = {"in.nrrd", "in.nhdr", "in.mhd", "in.mha",   "in.nii",
                                         "in.nii.gz", "IN.NRRD", "in.gz", "in.txt", ".nrrd"};
    if (input.empty()) return;
    const std::string name = kNames[uint8_t(input[0]) % std::size(kNames)];
    const auto path = Scratch::get().writeWithData(name, input.substr(1));
    const bool known = ingest::isVolumeFile(path);
    AnyVolume v;
    try {
        v = ingest::readVolumeFile(path);
    } catch (const InputError& e) {
        if (!known && std::string(e.what()).find("not a known volume file") == std::string::npos)
            throw HarnessFailure(name + ": not a volume file, but refused for another reason");
        throw;
    }
    if (!known) throw HarnessFailure(name + ": not a volume file, but it was read");
    checkNrrdRoundTrip(v);
    checkSlabsMatch(path, v);
}

/// Byte 0 picks the slice width (1..16, or an invalid layout when its top bit is set), byte 1
/// the height (1..16), byte 2 the slice count (1..4) and the threading; the rest is cut into
/// that many equal files (so most have the wrong size). Accepted slices must come out
/// interleaved exactly, and exactly the all-zero ones must be reported missing.
inline void feedVhRaw(std::string_view input) {
    if (input.size() < 3) return;
    const auto b = [&](size_t i) { return uint8_t(input[i]); };
    ingest::VhRawLayout layout;
    if (b(0) & 0x80)  // outside [1, 2^20]: a UsageError
        layout.width = (b(0) & 1) ? (int64_t(1) << 21) : -int64_t(b(0) & 0x7f);
    else
        layout.width = b(0) % 16 + 1;
    layout.height = b(1) % 16 + 1;
    const size_t n = b(2) % 4 + 1;
    const bool threaded = b(2) & 0x10;
    const std::string_view rest = input.substr(3);
    const size_t part = (rest.size() + n - 1) / n;
    std::vector<std::filesystem::path> files;
    std::vector<std::string_view> parts;
    for (size_t i = 0; i < n; ++i) {
        const size_t at = std::min(rest.size(), i * part);
        parts.push_back(rest.substr(at, std::min(part, rest.size() - at)));
        files.push_back(Scratch::get().write("slice" + std::to_string(i) + ".raw", parts.back()));
    }
    const auto result = ingest::readVhRawSlices(files, layout, Progress::none(), threaded);
    const auto& v = result.volume;
    if (v.dim(0) != layout.width || v.dim(1) != layout.height || v.dim(2) != int64_t(n))
        throw HarnessFailure("Visible Human raw: wrong dims");
    const int64_t pixels = layout.width * layout.height;
    std::vector<int64_t> missing;
    for (size_t z = 0; z < n; ++z) {
        const auto* p = reinterpret_cast<const uint8_t*>(parts[z].data());
        const Rgb8* s = v.slice(int64_t(z));
        bool any = false;
        for (int64_t i = 0; i < pixels; ++i) {
            if (s[i].r != p[i] || s[i].g != p[pixels + i] || s[i].b != p[2 * pixels + i])
                throw HarnessFailure("Visible Human raw: planar bytes not interleaved exactly");
            any = any || p[i] || p[pixels + i] || p[2 * pixels + i];
        }
        if (!any) missing.push_back(int64_t(z));
    }
    if (missing != result.missingSlices)
        throw HarnessFailure("Visible Human raw: the missing slices are not the all-zero ones");
}

/// The input is a landmark file; accepted pairs are then fitted with every model, which may
/// refuse them (too few, degenerate, non-finite) but must otherwise give a finite transform.
inline void feedLandmarks(std::string_view input) {
    const auto set = ingest::readLandmarkFile(Scratch::get().write("landmarks.json", input));
    for (auto model : {ingest::TransformModel::TranslationScale, ingest::TransformModel::Similarity,
                       ingest::TransformModel::Affine}) {
        try {
            const auto fit = ingest::fitLandmarks(set.pairs, model);
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    if (!std::isfinite(fit.fixedFromMoving[c][r]))
                        throw HarnessFailure("landmark fit gave a non-finite transform");
            if (fit.residualsMm.size() != set.pairs.size() || !std::isfinite(fit.rmsMm))
                throw HarnessFailure("landmark fit: residuals missing or not finite");
        } catch (const Error&) {
            // refused: expected for degenerate sets
        }
    }
}

/// The input is a zoom-segment landmark file (the frog's masks against its photos); every
/// accepted segment is then fitted, which may refuse it (too few or collinear pairs, a mirror
/// image) but must otherwise give a finite similarity with a positive scale.
inline void feedZoomSegments(std::string_view input) {
    const auto segments = ingest::readZoomSegmentFile(Scratch::get().write("zoom.json", input));
    for (const auto& segment : segments) {
        try {
            const auto fit = ingest::fitZoomSegment(segment);
            for (int c = 0; c < 3; ++c)
                for (int r = 0; r < 3; ++r)
                    if (!std::isfinite(fit.fixedFromMoving[c][r]))
                        throw HarnessFailure("zoom segment fit gave a non-finite transform");
            if (!(fit.scale > 0.0) || !std::isfinite(fit.rmsPx))
                throw HarnessFailure("zoom segment fit: bad scale or residual");
        } catch (const Error&) {
            // refused: expected for degenerate segments
        }
    }
}

}  // namespace cryoatlas::fuzz
