// Picks the volume reader from the file name's extension, without case; ".nii.gz" is the one
// double extension. The readers themselves check the content (magic lines, sizeof_hdr).
#include "ingest/volume_file.h"

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/metaimage.h"
#include "ingest/nifti.h"
#include "ingest/nrrd.h"

namespace cryoatlas::ingest {

namespace {

enum class Format { None, Nrrd, MetaImage, Nifti };

Format formatOf(const std::filesystem::path& path) {
    const std::string name = text::lower(path.filename().string());
    const auto endsWith = [&](std::string_view ext) {
        return name.size() > ext.size() && name.ends_with(ext);
    };
    if (endsWith(".nrrd") || endsWith(".nhdr")) return Format::Nrrd;
    if (endsWith(".mhd") || endsWith(".mha")) return Format::MetaImage;
    if (endsWith(".nii") || endsWith(".nii.gz")) return Format::Nifti;
    return Format::None;
}

}  // namespace

bool isVolumeFile(const std::filesystem::path& path) { return formatOf(path) != Format::None; }

namespace {

[[noreturn]] void unknownFormat(const std::filesystem::path& path) {
    throw InputError(path.string() +
                     ": not a known volume file; valid extensions: .nrrd, .nhdr, .mhd, .mha, .nii, "
                     ".nii.gz");
}

}  // namespace

AnyVolume readVolumeFile(const std::filesystem::path& path) {
    switch (formatOf(path)) {
        case Format::Nrrd:
            return readNrrd(path);
        case Format::MetaImage:
            return readMetaImage(path);
        case Format::Nifti:
            return readNifti(path);
        case Format::None:
            break;
    }
    unknownFormat(path);
}

std::unique_ptr<SlabReader> openVolumeFile(const std::filesystem::path& path) {
    switch (formatOf(path)) {
        case Format::Nrrd:
            return openNrrd(path);
        case Format::MetaImage:
            return openMetaImage(path);
        case Format::Nifti:
            return openNifti(path);
        case Format::None:
            break;
    }
    unknownFormat(path);
}

}  // namespace cryoatlas::ingest
