// One entry point for volume files: picks the reader from the file name (.nrrd/.nhdr,
// .mhd/.mha, .nii/.nii.gz).
#pragma once

#include <filesystem>

#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

/// True when the name ends in an extension readVolumeFile understands.
bool isVolumeFile(const std::filesystem::path& path);
/// Reads a NRRD, MetaImage or NIfTI-1 file. Throws InputError for other extensions, naming the
/// valid ones.
AnyVolume readVolumeFile(const std::filesystem::path& path);
/// The same file read slab by slab (uncompressed data in place; compressed data inflated as the
/// slabs are read in order).
std::unique_ptr<SlabReader> openVolumeFile(const std::filesystem::path& path);

}  // namespace cryoatlas::ingest
