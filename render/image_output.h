// Writing a rendered frame: the beauty image as 8-bit sRGB PNG (or any 8-bit format
// OpenImageIO writes) or as linear float OpenEXR, chosen by the extension; and the AOVs beside
// it: NAME.depth.exr (mm, channel Z), NAME.id.png (16-bit entry ids, 0 = background) and
// NAME.normal.exr (world normal, channels N.X, N.Y, N.Z).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "render/ray_caster.h"

namespace cryoatlas::render {

enum class Aov { Depth, Id, Normal };

/// Parses "depth,id,normal" (any subset, any order). InputError naming the bad item.
std::vector<Aov> parseAovs(const std::string& list);

/// sRGB transfer functions (IEC 61966-2-1), per channel, for values in [0, 1].
double srgbToLinear(double v);
double linearToSrgb(double v);
/// An sRGB colour, each channel clamped to [0, 1] and decoded to linear light.
glm::dvec3 decodeSrgb(const glm::dvec3& srgb);
/// 8-bit sRGB pixels of the beauty image (rounded to nearest), 3 per pixel.
std::vector<uint8_t> toSrgb8(const RenderImage& image);

/// Writes the beauty image to `file` and each requested AOV beside it; returns the files
/// written. UsageError for an unknown extension, IoError when a file cannot be written.
std::vector<std::filesystem::path> writeRender(const RenderImage& image,
                                               const std::filesystem::path& file,
                                               const std::vector<Aov>& aovs);

}  // namespace cryoatlas::render
