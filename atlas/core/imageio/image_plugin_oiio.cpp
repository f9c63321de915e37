// The OpenImageIO side of atlas/core/image_file.h (see there for why it is a plugin). Built as the
// module libcryoatlas_imageio.so; nothing but these functions is exported.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "atlas/core/imageio/image_plugin_api.h"

namespace {

void setError(char* err, size_t size, const std::string& message) {
    if (size) std::snprintf(err, size, "%s", message.c_str());
}

OIIO::TypeDesc typeOf(int bits) {
    return bits == 16 ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8;
}

/// The writer that the extension names, or null with the reason in err.
std::unique_ptr<OIIO::ImageOutput> createOutput(const char* path, char* err, size_t errSize) {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        (void)OIIO::geterror();  // clear it: OpenImageIO's error text accumulates per thread
        setError(err, errSize, "unknown image format");
    }
    return out;
}

/// Writes the whole image in spec.format; 0 on success, else 2 with the reason in err.
int writeWhole(OIIO::ImageOutput& out, const char* path, const OIIO::ImageSpec& spec,
               const void* pixels, char* err, size_t errSize) {
    if (!out.open(path, spec) || !out.write_image(spec.format, pixels) || !out.close()) {
        const std::string msg = out.geterror();
        setError(err, errSize, msg.empty() ? "write failed" : msg);
        return 2;
    }
    return 0;
}

void* openImage(const char* path, CryoatlasImageSpec* out, char* err, size_t errSize) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        std::string msg = OIIO::geterror();
        setError(err, errSize, msg.empty() ? "unreadable image" : msg);
        return nullptr;
    }
    const OIIO::ImageSpec& s = in->spec();
    out->width = s.width;
    out->height = s.height;
    out->depth = s.depth;
    out->channels = s.nchannels;
    const OIIO::TypeDesc f = s.format;
    out->bits = (f == OIIO::TypeDesc::UINT8 || f == OIIO::TypeDesc::INT8)     ? 8
                : (f == OIIO::TypeDesc::UINT16 || f == OIIO::TypeDesc::INT16) ? 16
                                                                              : 0;
    std::snprintf(out->typeName, sizeof out->typeName, "%s", f.c_str());
    return in.release();
}

int readAs(void* handle, int channels, OIIO::TypeDesc type, void* dst, char* err, size_t errSize) {
    auto* in = static_cast<OIIO::ImageInput*>(handle);
    if (!in->read_image(0, 0, 0, channels, type, dst)) {
        std::string msg = in->geterror();
        setError(err, errSize, msg.empty() ? "decoding failed" : msg);
        return 1;
    }
    return 0;
}

int readImage(void* handle, int channels, int bits, void* dst, char* err, size_t errSize) {
    return readAs(handle, channels, typeOf(bits), dst, err, errSize);
}

int readFloatImage(void* handle, int channels, float* dst, char* err, size_t errSize) {
    return readAs(handle, channels, OIIO::TypeDesc::FLOAT, dst, err, errSize);
}

void closeImage(void* handle) {
    std::unique_ptr<OIIO::ImageInput> in(static_cast<OIIO::ImageInput*>(handle));
}

int writeImage(const char* path, int width, int height, int channels, int bits, const void* pixels,
               int compression, char* err, size_t errSize) {
    auto out = createOutput(path, err, errSize);
    if (!out) return 1;
    OIIO::ImageSpec spec{width, height, channels, typeOf(bits)};
    spec.attribute("png:compressionLevel", compression);
    return writeWhole(*out, path, spec, pixels, err, errSize);
}

int channelName(void* handle, int channel, char* dst, size_t dstSize) {
    const OIIO::ImageSpec& s = static_cast<OIIO::ImageInput*>(handle)->spec();
    if (channel < 0 || channel >= s.nchannels) return 1;
    setError(dst, dstSize, s.channel_name(channel));
    return 0;
}

int writeFloatImage(const char* path, int width, int height, int channels,
                    const char* const* channelNames, const float* pixels, char* err,
                    size_t errSize) {
    auto out = createOutput(path, err, errSize);
    if (!out) return 1;
    // Only OpenEXR keeps both 32-bit floats and channel names; anything else would quantise.
    if (std::string(out->format_name()) != "openexr") {
        setError(
            err, errSize,
            std::string("float images are written as OpenEXR (.exr), not ") + out->format_name());
        return 1;
    }
    OIIO::ImageSpec spec{width, height, channels, OIIO::TypeDesc::FLOAT};
    spec.channelnames.assign(channelNames, channelNames + channels);
    spec.alpha_channel = spec.z_channel = -1;  // only by name, never by position
    for (int c = 0; c < channels; ++c) {
        if (spec.channelnames[size_t(c)] == "A") spec.alpha_channel = c;
        if (spec.channelnames[size_t(c)] == "Z") spec.z_channel = c;
    }
    spec.attribute("compression", "zip");
    return writeWhole(*out, path, spec, pixels, err, errSize);
}

int encodeImage(const char* format, int width, int height, int channels, const void* pixels,
                int level, void** out, size_t* size, char* err, size_t errSize) {
    const std::string f = format;
    if (f != "png" && f != "jpeg") {
        setError(err, errSize, "unknown format (valid: png, jpeg)");
        return 1;
    }
    const std::string name = f == "png" ? "memory.png" : "memory.jpg";
    auto output = createOutput(name.c_str(), err, errSize);
    if (!output) return 1;
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    OIIO::ImageSpec spec{width, height, channels, OIIO::TypeDesc::UINT8};
    if (f == "png") {
        spec.attribute("png:compressionLevel", level);
        // Filters only pay with compression; with none (level 0) they cost time for nothing.
        if (level <= 1) spec.attribute("png:filter", 8 /* PNG_FILTER_NONE */);
    } else {
        spec.attribute("CompressionQuality", level);
    }
    if (!output->set_ioproxy(&proxy)) {
        setError(err, errSize, "the encoder cannot write to memory");
        return 2;
    }
    if (const int rc = writeWhole(*output, name.c_str(), spec, pixels, err, errSize)) return rc;
    void* buffer = std::malloc(bytes.size() ? bytes.size() : 1);
    if (!buffer) {
        setError(err, errSize, "out of memory");
        return 2;
    }
    std::memcpy(buffer, bytes.data(), bytes.size());
    *out = buffer;
    *size = bytes.size();
    return 0;
}

void freeBuffer(void* buffer) { std::free(buffer); }

const CryoatlasImageApi kApi = {
    .version = kCryoatlasImageApiVersion,
    .open = openImage,
    .read = readImage,
    .close = closeImage,
    .write = writeImage,
    .readFloat = readFloatImage,
    .channelName = channelName,
    .writeFloat = writeFloatImage,
    .encode = encodeImage,
    .freeBuffer = freeBuffer,
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const CryoatlasImageApi* cryoatlas_image_api() {
    // Threads come from TBB only (DESIGN.md section 6): callers parallelise over files, so
    // OpenImageIO and OpenEXR must not start pools of their own ("exr_threads" -1: none).
    static const bool singleThreaded = [] {
        OIIO::attribute("threads", 1);
        OIIO::attribute("exr_threads", -1);
        return true;
    }();
    (void)singleThreaded;
    return &kApi;
}
