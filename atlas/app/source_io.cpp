#include "atlas/app/source_io.h"

#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/nrrd.h"

namespace cryoatlas::app {

store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, AnyVolume& volume,
                                const nlohmann::json& provenance) {
    if (name.empty()) throw UsageError("a source name must not be empty", "name");
    const VoxelType type = voxelTypeOf(volume);
    if (modality == "rgb" && type != VoxelType::Rgb8)
        throw UsageError("modality rgb needs colour (RGB) slices, but the input is " +
                             std::string(voxelTypeName(type)) + "; use modality ct or mri",
                         "modality");
    if ((modality == "ct" || modality == "mri") && type == VoxelType::Rgb8)
        throw UsageError("modality " + modality + " needs grey-scale input, but the input is "
                         "RGB; use modality rgb",
                         "modality");
    if (modality != "rgb" && modality != "ct" && modality != "mri")
        throw UsageError("modality '" + modality + "' is unknown (valid: rgb, ct, mri)", "modality");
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

void requireCatalogShape(const store::SourceRecord& source, VoxelType type, const Dims& dims) {
    if (type != source.voxelType || dims != source.dims)
        throw VerificationError("source '" + source.name + "': its blob holds " +
                                std::string(voxelTypeName(type)) + " " + formatDims(dims) +
                                " but the catalog says " +
                                std::string(voxelTypeName(source.voxelType)) + " " +
                                formatDims(source.dims));
}

AnyVolume loadSource(const store::Atlas& atlas, const store::SourceRecord& source) {
    const auto path = atlas.blobs().existingPath(source.blob, "source '" + source.name + "'");
    AnyVolume v;
    try {
        v = ingest::readNrrd(path);
    } catch (const InputError& e) {
        throw VerificationError("source '" + source.name + "': its blob is damaged: " + e.what());
    }
    requireCatalogShape(source, voxelTypeOf(v), dimsOf(v));
    geometryOf(v) = source.geometry;
    return v;
}

}  // namespace cryoatlas::app
