// Writing a rendered frame (image_output.h). The beauty image goes through core's image files:
// 8-bit sRGB for PNG, TIFF and JPEG (rounded to nearest after the IEC 61966-2-1 encoding), linear
// 32-bit float for OpenEXR. AOVs go beside it, named after the beauty image's stem. Every value
// is made finite before it is written (NaN and Inf become 0, colours are clamped to [0, 1]), so no
// reader ever meets a NaN; every extension and buffer size is checked before the first file is
// written, so a bad request writes nothing (a write that fails midway, such as a full disk, can
// still leave the files written before it).
#include "render/image_output.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "atlas/core/error.h"
#include "atlas/core/image_file.h"
#include "atlas/core/text.h"

namespace cryoatlas::render {

namespace fs = std::filesystem;

namespace {

// Finite, else 0: what every written value goes through.
float finite(float v) { return std::isfinite(v) ? v : 0.0f; }

double unitClamp(double v) { return std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0; }

enum class Format { Srgb8, Exr };

Format formatOf(const fs::path& file) {
    const std::string ext = text::lower(file.extension().string());
    if (ext == ".exr") return Format::Exr;
    if (ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".jpg" || ext == ".jpeg")
        return Format::Srgb8;
    throw UsageError(file.string() + ": unknown image extension '" + ext +
                     "'; valid: .png, .tif, .tiff, .jpg, .jpeg (8-bit sRGB) or .exr (linear "
                     "float)");
}

// NAME.png -> NAME.<suffix>
fs::path besides(const fs::path& file, const std::string& suffix) {
    return file.parent_path() / (file.stem().string() + "." + suffix);
}

void requireSize(const fs::path& file, const char* what, size_t have, size_t want) {
    if (have != want)
        throw UsageError(file.string() + ": the rendered " + what + " buffer holds " +
                         std::to_string(have) + " values, not " + std::to_string(want));
}

}  // namespace

std::vector<Aov> parseAovs(const std::string& list) {
    std::vector<Aov> out;
    if (text::trim(list).empty()) return out;
    for (const auto& raw : text::split(list, ",")) {
        const std::string item = text::lower(text::trim(raw));
        Aov a;
        if (item.empty())
            throw InputError("AOV list '" + list + "' has an empty item; valid: depth, id, normal");
        if (item == "depth")
            a = Aov::Depth;
        else if (item == "id")
            a = Aov::Id;
        else if (item == "normal")
            a = Aov::Normal;
        else
            throw InputError("AOV '" + std::string(text::trim(raw)) + "' in '" + list +
                             "' is unknown; valid: depth, id, normal (comma-separated)");
        if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
    }
    return out;
}

glm::dvec3 decodeSrgb(const glm::dvec3& c) {
    return {srgbToLinear(std::clamp(c.r, 0.0, 1.0)), srgbToLinear(std::clamp(c.g, 0.0, 1.0)),
            srgbToLinear(std::clamp(c.b, 0.0, 1.0))};
}

double srgbToLinear(double v) {
    v = unitClamp(v);
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

double linearToSrgb(double v) {
    v = unitClamp(v);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

std::vector<uint8_t> toSrgb8(const RenderImage& image) {
    std::vector<uint8_t> out(image.rgb.size());
    for (size_t i = 0; i < image.rgb.size(); ++i)
        out[i] = uint8_t(std::lround(std::clamp(linearToSrgb(image.rgb[i]) * 255.0, 0.0, 255.0)));
    return out;
}

std::vector<fs::path> writeRender(const RenderImage& image, const fs::path& file,
                                  const std::vector<Aov>& aovs) {
    const Format format = formatOf(file);
    if (image.width <= 0 || image.height <= 0)
        throw UsageError(file.string() + ": the rendered image is " + std::to_string(image.width) +
                         "x" + std::to_string(image.height) + " pixels; it must be at least 1x1");
    const size_t pixels = size_t(image.width) * size_t(image.height);
    requireSize(file, "colour", image.rgb.size(), 3 * pixels);
    for (Aov a : aovs) {
        if (a == Aov::Depth) requireSize(file, "depth", image.depth.size(), pixels);
        if (a == Aov::Normal) requireSize(file, "normal", image.normal.size(), 3 * pixels);
        if (a == Aov::Id) {
            requireSize(file, "id", image.id.size(), pixels);
            const uint32_t top =
                image.id.empty() ? 0 : *std::max_element(image.id.begin(), image.id.end());
            if (top > 65535)
                throw UsageError(file.string() + ": entry id " + std::to_string(top) +
                                 " does not fit the 16-bit id image (at most 65535 entries)");
        }
    }

    std::vector<fs::path> written;
    if (format == Format::Exr) {
        std::vector<float> rgb(image.rgb.size());
        for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = float(unitClamp(image.rgb[i]));
        writeFloatImageFile(file, image.width, image.height, {"R", "G", "B"}, rgb.data());
    } else {
        const std::vector<uint8_t> srgb = toSrgb8(image);
        writeImageFile(file, image.width, image.height, 3, 8, srgb.data());
    }
    written.push_back(file);

    for (Aov a : aovs) {
        switch (a) {
            case Aov::Depth: {
                const fs::path p = besides(file, "depth.exr");
                std::vector<float> z(pixels);
                for (size_t i = 0; i < pixels; ++i) z[i] = std::max(0.0f, finite(image.depth[i]));
                writeFloatImageFile(p, image.width, image.height, {"Z"}, z.data());
                written.push_back(p);
                break;
            }
            case Aov::Id: {
                const fs::path p = besides(file, "id.png");
                std::vector<uint16_t> ids(pixels);
                for (size_t i = 0; i < pixels; ++i) ids[i] = uint16_t(image.id[i]);
                writeImageFile(p, image.width, image.height, 1, 16, ids.data());
                written.push_back(p);
                break;
            }
            case Aov::Normal: {
                const fs::path p = besides(file, "normal.exr");
                std::vector<float> n(3 * pixels);
                for (size_t i = 0; i < n.size(); ++i)
                    n[i] = std::clamp(finite(image.normal[i]), -1.0f, 1.0f);
                writeFloatImageFile(p, image.width, image.height, {"N.X", "N.Y", "N.Z"}, n.data());
                written.push_back(p);
                break;
            }
        }
    }
    return written;
}

}  // namespace cryoatlas::render
