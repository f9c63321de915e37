// NIfTI-1 reader (.nii and .nii.gz, single file; either byte order). Data types uint8, int8,
// int16, uint16, int32, uint32, float32, float64 and RGB24; scl_slope/scl_inter applied (the
// result is then Float32); the geometry from the sform when sform_code > 0, else from the qform,
// else from pixdim. NIfTI's world is RAS; cryoatlas keeps the file's frame as its scanner frame.
#pragma once

#include <filesystem>

#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

/// Reads a NIfTI-1 file. Throws InputError naming the file and field on bad input.
AnyVolume readNifti(const std::filesystem::path& path);
/// The same file read slab by slab: a .nii is read a slab at a time, in place; a .nii.gz is inflated as the slabs are read in order. Throws as readNifti.
std::unique_ptr<SlabReader> openNifti(const std::filesystem::path& path);

}  // namespace cryoatlas::ingest
