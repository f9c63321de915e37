// MetaImage reader (ITK's .mhd header with a .raw or zlib-compressed .zraw data file, or .mha
// with the data attached after "ElementDataFile = LOCAL"). Element types MET_UCHAR, MET_CHAR,
// MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE; 1 or 3 channels;
// ElementSpacing, Offset and TransformMatrix for the geometry.
#pragma once

#include <filesystem>

#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

/// Reads a .mhd or .mha file. Types that do not fit uint8/uint16 become Float32.
/// Throws InputError naming the file and field on bad input.
AnyVolume readMetaImage(const std::filesystem::path& path);
/// The same file read slab by slab: uncompressed data is read a slab at a time, in place; zlib data (.zraw) is inflated as the slabs are read in order. Throws as readMetaImage.
std::unique_ptr<SlabReader> openMetaImage(const std::filesystem::path& path);

}  // namespace cryoatlas::ingest
