// Voxel types that a Volume may hold: 8-bit RGB colour, 8- and 16-bit unsigned scalars and 32-bit
// float. VoxelType names them at run time (file headers, catalog rows); voxelTypeOf<T> maps the
// C++ type to it so that templates resolve the type once, outside the hot loop.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace cryoatlas {

/// One colour voxel, 8 bits per channel, packed (3 bytes, no padding).
struct Rgb8 {
    uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const Rgb8&, const Rgb8&) = default;
};
static_assert(sizeof(Rgb8) == 3, "Rgb8 must be packed");

enum class VoxelType : uint8_t { UInt8, UInt16, Float32, Rgb8 };

template <typename T>
constexpr VoxelType voxelTypeOf();
template <>
constexpr VoxelType voxelTypeOf<uint8_t>() { return VoxelType::UInt8; }
template <>
constexpr VoxelType voxelTypeOf<uint16_t>() { return VoxelType::UInt16; }
template <>
constexpr VoxelType voxelTypeOf<float>() { return VoxelType::Float32; }
template <>
constexpr VoxelType voxelTypeOf<Rgb8>() { return VoxelType::Rgb8; }

/// Bytes per voxel of a type.
size_t voxelBytes(VoxelType t);
/// Channels per voxel (3 for Rgb8, else 1).
int voxelChannels(VoxelType t);
/// Stable lower-case name: "uint8", "uint16", "float32", "rgb8" (used on disk).
std::string_view voxelTypeName(VoxelType t);
/// Inverse of voxelTypeName; throws InputError naming the valid values.
VoxelType parseVoxelType(std::string_view name);

}  // namespace cryoatlas
