#include "atlas/core/volume.h"

namespace cryoatlas {

VoxelType voxelTypeOf(const AnyVolume& v) {
    return std::visit([](const auto& vol) {
        return voxelTypeOf<typename std::decay_t<decltype(vol)>::value_type>();
    }, v);
}

const Dims& dimsOf(const AnyVolume& v) {
    return std::visit([](const auto& vol) -> const Dims& { return vol.dims(); }, v);
}

const Geometry& geometryOf(const AnyVolume& v) {
    return std::visit([](const auto& vol) -> const Geometry& { return vol.geometry(); }, v);
}

Geometry& geometryOf(AnyVolume& v) {
    return std::visit([](auto& vol) -> Geometry& { return vol.geometry(); }, v);
}

const uint8_t* bytesOf(const AnyVolume& v) {
    return std::visit(
        [](const auto& vol) { return reinterpret_cast<const uint8_t*>(vol.data()); }, v);
}

size_t byteCount(const AnyVolume& v) {
    return std::visit([](const auto& vol) { return vol.bytes(); }, v);
}

AnyVolume makeVolume(VoxelType t, const Dims& dims, const Geometry& g) {
    switch (t) {
        case VoxelType::UInt8: return Volume<uint8_t>(dims, 0, g);
        case VoxelType::UInt16: return Volume<uint16_t>(dims, 0, g);
        case VoxelType::Float32: return Volume<float>(dims, 0.0f, g);
        case VoxelType::Rgb8: return Volume<Rgb8>(dims, Rgb8{}, g);
    }
    throw UsageError("makeVolume: unknown voxel type");
}

}  // namespace cryoatlas
