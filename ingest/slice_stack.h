// Slice stacks: a directory, a glob, or a list of 2-D images (PNG, TIFF, JPEG; anything
// OpenImageIO reads), one slice each, stacked along z in natural order of their names. 8- and
// 16-bit, grey or RGB (an alpha channel is dropped). Every slice must match the first one in size,
// channels and bit depth. Writing goes the other way, for the phantom and for looking at data.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "atlas/core/progress.h"
#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

/// Expands the inputs into slice files: a directory gives its image files, a pattern with * ? or
/// [ ] gives the files that match it, and a file gives itself. The result is naturally sorted and
/// excludes files whose name or stem is in `skip` ("15.png" or "15"). Throws InputError when
/// nothing is left, or when a `skip` name matches no file.
std::vector<std::filesystem::path> listSliceFiles(const std::vector<std::string>& inputs,
                                                  const std::vector<std::string>& skip = {});

/// Opens the files as slices z = 0, 1, ... of one volume, reading only the first file's header
/// (type and size) now; each slab read checks its files against the first. Types as
/// readSliceStack. Throws InputError naming the first file when it cannot be read.
std::unique_ptr<SlabReader> openSliceStack(const std::vector<std::filesystem::path>& files);

/// Reads the files as slices z = 0, 1, ... Grey 8-bit gives UInt8, grey 16-bit UInt16, RGB 8-bit
/// Rgb8 (16-bit RGB is rounded to 8 bits). Throws InputError naming the first file that cannot be
/// read or does not match the first slice. Threaded over slices; the result does not depend on it.
AnyVolume readSliceStack(const std::vector<std::filesystem::path>& files,
                         Progress& progress = Progress::none(), bool threaded = true);

/// Writes slice z of a volume as an 8-bit image for viewing (PNG/TIFF/JPEG by extension). RGB and
/// uint8 are written as they are; uint16 and float are windowed from [lo, hi] to 8 bits, and when
/// lo >= hi the slice's own range is used. (writeSliceStack keeps 16 bits losslessly.)
void writeSliceImage(const AnyVolume& volume, int64_t z, const std::filesystem::path& path,
                     double lo = 0.0, double hi = 0.0);

/// Writes every slice as dir/<prefix>NNNN.png (zero-padded to 4 digits), threaded over slices.
/// compression is zlib's level for PNG (1 = fastest).
void writeSliceStack(const AnyVolume& volume, const std::filesystem::path& dir,
                     const std::string& prefix = "", int compression = 1,
                     Progress& progress = Progress::none(), bool threaded = true);

}  // namespace cryoatlas::ingest
