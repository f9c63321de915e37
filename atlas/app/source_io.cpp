#include "atlas/app/source_io.h"

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "ingest/nrrd.h"
#include "ingest/raw_nrrd_writer.h"

namespace cryoatlas::app {

store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, SlabReader& reader,
                                const Geometry& geometry, const nlohmann::json& provenance,
                                const SourceStream& stream, Progress& progress,
                                const std::function<void(nlohmann::json&)>& completeProvenance) {
    if (name.empty()) throw UsageError("a source name must not be empty", "name");
    const VoxelType type = reader.type();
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
    geometry.validate("source '" + name + "'");

    const Dims in = reader.dims();
    const ingest::BlockSize& block = stream.downsample;
    const bool down = block != ingest::BlockSize{1, 1, 1};
    const ingest::DownsampledGrid grid =
        down ? ingest::downsampledGrid(in, geometry, block) : ingest::DownsampledGrid{in, geometry};
    // Input slices per slab: whole blocks along z, as many as fit the budget (at least one).
    const size_t sliceBytes = size_t(in[0] * in[1]) * voxelBytes(type);
    const int64_t blocksPerSlab =
        std::max<int64_t>(1, int64_t(stream.slabBytes / std::max<size_t>(1, sliceBytes)) / block[2]);
    const int64_t slabSlices = std::min(blocksPerSlab, grid.dims[2]) * block[2];
    const int64_t usedSlices = grid.dims[2] * block[2];  // incomplete blocks at the end are dropped

    store::SourceRecord record;
    record.name = name;
    record.modality = modality;
    record.voxelType = type;
    record.dims = grid.dims;
    record.geometry = grid.geometry;
    record.provenance = provenance;
    return atlas.addSource(record, [&](const std::filesystem::path& tmp,
                                       store::SourceRecord& r) {
        // The blob carries voxels only: no geometry.
        ingest::RawNrrdWriter out(tmp, type, grid.dims);
        progress.begin("storing source " + name, usedSlices, "slices");
        // Reading (and down-sampling) slab i + 1 overlaps hashing and writing slab i. Slab
        // buffers are reused: allocating one per slab cost a third of the time in page faults.
        const int64_t slabs = (usedSlices + slabSlices - 1) / slabSlices;
        std::mutex spareMutex;
        std::vector<AnyVolume> spare;
        const auto buffer = [&](int64_t n) {
            std::lock_guard<std::mutex> lock(spareMutex);
            while (!spare.empty()) {
                AnyVolume v = std::move(spare.back());
                spare.pop_back();
                if (dimsOf(v)[2] == n) return v;
            }
            return makeVolume(type, {in[0], in[1], n});
        };
        const auto recycle = [&](AnyVolume&& v) {
            std::lock_guard<std::mutex> lock(spareMutex);
            spare.push_back(std::move(v));
        };
        orderedStream<AnyVolume>(
            slabs, 2,
            [&](int64_t i) {
                const int64_t z = i * slabSlices, n = std::min(slabSlices, usedSlices - z);
                AnyVolume slab = buffer(n);
                reader.read(z, slab, progress, true);
                progress.checkCancelled();
                if (!down) return slab;
                AnyVolume small = ingest::downsample(slab, block);
                recycle(std::move(slab));
                return small;
            },
            [&](int64_t, AnyVolume& slab) {
                out.append(slab);
                if (!down) recycle(std::move(slab));
            });
        progress.end();
        const auto hashes = out.finish();
        r.contentHash = hashes.content;
        if (completeProvenance) completeProvenance(r.provenance);
        return hashes.file;
    });
}

store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, const AnyVolume& volume,
                                const nlohmann::json& provenance) {
    const auto reader = memoryReader(volume);
    return storeSource(atlas, name, modality, *reader, geometryOf(volume), provenance);
}

void requireCatalogShape(const store::SourceRecord& source, VoxelType type, const Dims& dims) {
    if (type != source.voxelType || dims != source.dims)
        throw VerificationError("source '" + source.name + "': its blob holds " +
                                std::string(voxelTypeName(type)) + " " + formatDims(dims) +
                                " but the catalog says " +
                                std::string(voxelTypeName(source.voxelType)) + " " +
                                formatDims(source.dims));
}

namespace {

/// The blob's reader with the catalog's geometry, its read errors told as a damaged blob.
class SourceBlobReader final : public SlabReader {
public:
    SourceBlobReader(std::unique_ptr<SlabReader> blob, const store::SourceRecord& source)
        : mBlob(std::move(blob)), mName(source.name), mGeometry(source.geometry) {}
    VoxelType type() const override { return mBlob->type(); }
    const Dims& dims() const override { return mBlob->dims(); }
    Geometry geometry() const override { return mGeometry; }
    void willNeed(int64_t z0, int64_t z1) override { mBlob->willNeed(z0, z1); }
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) override {
        try {
            mBlob->read(z0, slab, progress, threaded);
        } catch (const InputError& e) {
            throw VerificationError("source '" + mName + "': its blob is damaged: " + e.what());
        }
    }

private:
    std::unique_ptr<SlabReader> mBlob;
    std::string mName;
    Geometry mGeometry;
};

}  // namespace

std::unique_ptr<SlabReader> openSource(const store::Atlas& atlas, const store::SourceRecord& source) {
    const auto path = atlas.blobs().existingPath(source.blob, "source '" + source.name + "'");
    std::unique_ptr<SlabReader> blob;
    try {
        blob = ingest::openNrrd(path);
    } catch (const InputError& e) {
        throw VerificationError("source '" + source.name + "': its blob is damaged: " + e.what());
    }
    requireCatalogShape(source, blob->type(), blob->dims());
    return std::make_unique<SourceBlobReader>(std::move(blob), source);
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
