#include "atlas/cli/source_io.h"

#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/nrrd.h"

namespace cryoatlas::cli {

store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, AnyVolume& volume,
                                const nlohmann::json& provenance) {
    if (name.empty()) throw UsageError("--name must not be empty");
    const VoxelType type = voxelTypeOf(volume);
    if (modality == "rgb" && type != VoxelType::Rgb8)
        throw UsageError("--modality rgb needs colour (RGB) slices, but the input is " +
                         std::string(voxelTypeName(type)) + "; use --modality ct or mri");
    if ((modality == "ct" || modality == "mri") && type == VoxelType::Rgb8)
        throw UsageError("--modality " + modality + " needs grey-scale input, but the input is "
                         "RGB; use --modality rgb");
    if (modality != "rgb" && modality != "ct" && modality != "mri")
        throw UsageError("--modality '" + modality + "' (valid: rgb, ct, mri)");
    geometryOf(volume).validate("source '" + name + "'");

    store::SourceRecord record;
    record.name = name;
    record.modality = modality;
    record.voxelType = type;
    record.dims = dimsOf(volume);
    record.geometry = geometryOf(volume);
    record.contentHash = hashVolume(volume);
    record.provenance = provenance;
    return atlas.addSource(record, [&](const std::filesystem::path& tmp) {
        // The blob carries voxels only; swap the geometry out while writing.
        Geometry saved = geometryOf(volume);
        geometryOf(volume) = Geometry{};
        try {
            ingest::writeNrrd(volume, tmp, ingest::NrrdEncoding::Raw);
        } catch (...) {
            geometryOf(volume) = saved;
            throw;
        }
        geometryOf(volume) = saved;
    });
}

AnyVolume loadSource(const store::Atlas& atlas, const store::SourceRecord& source) {
    const auto path = atlas.blobs().pathOf(source.blob);
    if (!std::filesystem::exists(path))
        throw VerificationError("source '" + source.name + "': its blob " + source.blob +
                                " is missing from " + atlas.blobs().dir().string());
    AnyVolume v;
    try {
        v = ingest::readNrrd(path);
    } catch (const InputError& e) {
        throw VerificationError("source '" + source.name + "': its blob is damaged: " + e.what());
    }
    if (voxelTypeOf(v) != source.voxelType || dimsOf(v) != source.dims)
        throw VerificationError("source '" + source.name + "': its blob holds " +
                                std::string(voxelTypeName(voxelTypeOf(v))) + " " +
                                formatDims(dimsOf(v)) + " but the catalog says " +
                                std::string(voxelTypeName(source.voxelType)) + " " +
                                formatDims(source.dims));
    geometryOf(v) = source.geometry;
    return v;
}

}  // namespace cryoatlas::cli
