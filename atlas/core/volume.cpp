#include "atlas/core/volume.h"

#include <algorithm>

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

uint8_t* bytesOf(AnyVolume& v) {
    return std::visit([](auto& vol) { return reinterpret_cast<uint8_t*>(vol.data()); }, v);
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

AnyVolume cropVolume(const AnyVolume& v, const Dims& begin, const Dims& end) {
    const Dims& d = dimsOf(v);
    Dims b{}, e{};
    for (size_t a = 0; a < 3; ++a) {
        b[a] = std::clamp<int64_t>(begin[a], 0, d[a]);
        e[a] = std::clamp<int64_t>(end[a], b[a], d[a]);
    }
    return std::visit(
        [&](const auto& src) -> AnyVolume {
            using V = std::decay_t<decltype(src)>;
            V out({e[0] - b[0], e[1] - b[1], e[2] - b[2]}, typename V::value_type{},
                  subGridGeometry(src.geometry(), b));
            for (int64_t z = b[2]; z < e[2]; ++z)
                for (int64_t y = b[1]; y < e[1]; ++y)
                    std::copy(&src(b[0], y, z), &src(b[0], y, z) + (e[0] - b[0]),
                              &out(0, y - b[1], z - b[2]));
            return out;
        },
        v);
}

}  // namespace cryoatlas
