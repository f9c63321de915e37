// NRRD reader and writer (teem's format: a text header, then raw or gzip data, attached or in a
// detached .nhdr/.raw pair). Read: dimension 2 or 3 scalar volumes, or 4 with a leading axis of 3
// channels (RGB); types uchar/ushort/short/int/float/double; encodings raw and gzip; endianness;
// "spacings", or "space directions" with "space origin" for the geometry.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

enum class NrrdEncoding { Raw, Gzip };

/// Reads a .nrrd or .nhdr file. Signed and wider types become Float32 (exact for short; int and
/// double are rounded to float). Throws InputError naming the file and field on bad input.
AnyVolume readNrrd(const std::filesystem::path& path);

/// The same file read slab by slab: raw data is read a slab at a time, in place; gzip data is
/// inflated as the slabs are read in order. Throws as readNrrd.
std::unique_ptr<SlabReader> openNrrd(const std::filesystem::path& path);

/// A NRRD file's scalar layers and its key/value pairs ("key:=value" lines, in file order).
struct NrrdLayers {
    std::vector<AnyVolume> layers;  ///< one per entry of a leading "list" axis, else one
    std::vector<std::pair<std::string, std::string>> keyValues;
    std::string space;  ///< the "space" field as written ("left-posterior-superior"), or empty
};

/// Reads a .nrrd or .nhdr file like readNrrd, and also a leading axis of kind "list" (3D
/// Slicer's .seg.nrrd with overlapping segments: dimension 4, sizes L X Y Z, at most 256
/// layers) as L scalar volumes on one grid; keeps the key/value pairs. Throws InputError naming
/// the file and field on bad input, and for colour (RGB) data. A plain function of the path
/// (fuzzable); single-threaded apart from decoding.
NrrdLayers readNrrdLayers(const std::filesystem::path& path);

/// Where the voxels of an attached, raw-encoded NRRD file lie, so that a reader can map them in
/// place instead of decoding them (the renderer memory-maps source blobs and reads only the pages
/// its rays touch).
struct NrrdRawLayout {
    VoxelType type = VoxelType::UInt8;  ///< as stored: uint8, uint16, float or 3 x uint8 (RGB)
    Dims dims{0, 0, 0};
    Geometry geometry;        ///< from the header (source blobs carry none: identity)
    bool bigEndian = false;   ///< byte order of multi-byte samples
    uint64_t dataOffset = 0;  ///< bytes from the start of the file to voxel (0, 0, 0)
    uint64_t dataBytes = 0;   ///< voxelCount(dims) * voxelBytes(type)
};

/// Reads only the header of a .nrrd file with attached raw data (what writeNrrd writes with
/// NrrdEncoding::Raw) and says where its voxels are. Throws InputError naming the file when it is
/// not NRRD, its data is detached or compressed, its samples are not one of the four voxel types
/// as stored (signed and wider types would need converting), its geometry is invalid (as
/// Geometry::validate), or it holds fewer bytes than the header promises. Reads at most the
/// header's bytes; single-threaded.
NrrdRawLayout probeRawNrrd(const std::filesystem::path& path);

/// Writes `volume` as one attached .nrrd file with its spacing, origin and directions. Raw data
/// starts on a 64-byte boundary (a comment pads the header), so it can be mapped in place.
/// Throws IoError when the file cannot be written.
void writeNrrd(const AnyVolume& volume, const std::filesystem::path& path,
               NrrdEncoding encoding = NrrdEncoding::Gzip);

/// What a writer may add to the header: the "space" field (e.g. "left-posterior-superior",
/// written instead of "space dimension: 3"; the geometry is then taken to be in that space) and
/// key/value pairs (one line each; keys without ":=").
struct NrrdExtras {
    std::string space;
    std::vector<std::pair<std::string, std::string>> keyValues;
};

/// The header that writeNrrdLayers writes for `layers` volumes of this type, dims and geometry,
/// up to and including the blank line that ends it (raw: padded so that the data that follows
/// starts on a 64-byte boundary). The caller has checked the arguments.
std::string nrrdHeader(VoxelType type, const Dims& dims, const Geometry& geometry,
                       NrrdEncoding encoding, const NrrdExtras& extras = {}, size_t layers = 1);

/// Writes scalar volumes of one type, dims and geometry as one attached .nrrd: one volume as a
/// 3-D file, several as dimension 4 with a leading "list" axis (layers interleaved per voxel, as
/// 3D Slicer writes overlapping segments). Throws UsageError for mismatched layers or bad
/// key/value pairs, IoError when the file cannot be written. Single-threaded.
void writeNrrdLayers(const std::vector<AnyVolume>& layers, const std::filesystem::path& path,
                     const NrrdExtras& extras, NrrdEncoding encoding = NrrdEncoding::Gzip);

}  // namespace cryoatlas::ingest
