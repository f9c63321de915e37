// NRRD reader and writer (teem's format: a text header, then raw or gzip data, attached or in a
// detached .nhdr/.raw pair). Read: dimension 2 or 3 scalar volumes, or 4 with a leading axis of 3
// channels (RGB); types uchar/ushort/short/int/float/double; encodings raw and gzip; endianness;
// "spacings", or "space directions" with "space origin" for the geometry.
#pragma once

#include <filesystem>

#include "atlas/core/volume.h"

namespace cryoatlas::ingest {

enum class NrrdEncoding { Raw, Gzip };

/// Reads a .nrrd or .nhdr file. Signed and wider types become Float32 (exact for short; int and
/// double are rounded to float). Throws InputError naming the file and field on bad input.
AnyVolume readNrrd(const std::filesystem::path& path);

/// Writes `volume` as one attached .nrrd file with its spacing, origin and directions.
/// Throws IoError when the file cannot be written.
void writeNrrd(const AnyVolume& volume, const std::filesystem::path& path,
               NrrdEncoding encoding = NrrdEncoding::Gzip);

}  // namespace cryoatlas::ingest
