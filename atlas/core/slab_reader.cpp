#include "atlas/core/slab_reader.h"

#include <cstring>

#include "atlas/core/error.h"

namespace cryoatlas {

void requireSlabFits(const SlabReader& reader, int64_t z0, const AnyVolume& slab,
                     const std::string& what) {
    const Dims& d = reader.dims();
    const Dims& s = dimsOf(slab);
    if (voxelTypeOf(slab) != reader.type() || s[0] != d[0] || s[1] != d[1] || z0 < 0 ||
        z0 + s[2] > d[2])
        throw UsageError("a slab of " + formatDims(s) + " " +
                         std::string(voxelTypeName(voxelTypeOf(slab))) + " at z = " +
                         std::to_string(z0) + " does not fit " + what + " (" + formatDims(d) +
                         " " + std::string(voxelTypeName(reader.type())) + ")");
}

namespace {

class MemoryReader final : public SlabReader {
public:
    explicit MemoryReader(const AnyVolume& volume) : mVolume(volume) {}
    VoxelType type() const override { return voxelTypeOf(mVolume); }
    const Dims& dims() const override { return dimsOf(mVolume); }
    Geometry geometry() const override { return geometryOf(mVolume); }
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool) override {
        requireSlabFits(*this, z0, slab, "the volume in memory");
        const Dims& d = dims();
        const Dims& s = dimsOf(slab);
        const size_t sliceBytes = size_t(d[0] * d[1]) * voxelBytes(type());
        std::memcpy(bytesOf(slab), bytesOf(mVolume) + size_t(z0) * sliceBytes,
                    size_t(s[2]) * sliceBytes);
        progress.advance(s[2]);
    }

private:
    const AnyVolume& mVolume;
};

}  // namespace

std::unique_ptr<SlabReader> memoryReader(const AnyVolume& volume) {
    return std::make_unique<MemoryReader>(volume);
}

AnyVolume readWhole(SlabReader& reader, const std::string& label, Progress& progress,
                    bool threaded) {
    AnyVolume v = makeVolume(reader.type(), reader.dims(), reader.geometry());
    progress.begin("reading " + label, reader.dims()[2], "slices");
    reader.read(0, v, progress, threaded);
    progress.end();
    return v;
}

}  // namespace cryoatlas
