#include "atlas/core/voxel.h"

#include "atlas/core/error.h"

namespace cryoatlas {

size_t voxelBytes(VoxelType t) {
    switch (t) {
        case VoxelType::UInt8: return 1;
        case VoxelType::UInt16: return 2;
        case VoxelType::Float32: return 4;
        case VoxelType::Rgb8: return 3;
    }
    return 0;
}

int voxelChannels(VoxelType t) { return t == VoxelType::Rgb8 ? 3 : 1; }

std::string_view voxelTypeName(VoxelType t) {
    switch (t) {
        case VoxelType::UInt8: return "uint8";
        case VoxelType::UInt16: return "uint16";
        case VoxelType::Float32: return "float32";
        case VoxelType::Rgb8: return "rgb8";
    }
    return "unknown";
}

VoxelType parseVoxelType(std::string_view name) {
    for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32, VoxelType::Rgb8})
        if (voxelTypeName(t) == name) return t;
    throw InputError("unknown voxel type '" + std::string(name) +
                     "' (valid: uint8, uint16, float32, rgb8)");
}

}  // namespace cryoatlas
