// Reading and writing 2-D image files (PNG, TIFF, JPEG, OpenEXR) through OpenImageIO, loaded on
// first use. It is in core because ingest (slice stacks) and render (images) both need it.
// OpenImageIO links some 240 shared libraries (codecs, OpenCV, GDAL, ffmpeg...); resolving their
// symbols costs about 200 ms at every start of the process, which commands that never touch an
// image (ls, log, show, verify, replay) should not pay. So the OpenImageIO calls live in a small
// plugin, libcryoatlas_imageio.so (atlas/core/imageio/), with a plain C interface, and this file
// dlopens it the first time an image is read or written. It is looked for in
// $CRYOATLAS_PLUGIN_DIR, beside the running executable, then in the build tree. OpenImageIO and
// OpenEXR are kept single-threaded; to go faster, read or write several files in parallel.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cryoatlas {

struct ImageFileSpec {
    int width = 0, height = 0, depth = 1;
    int channels = 0;
    int bits = 0;          ///< 8 or 16 for integer pixels, 0 for any other type
    std::string typeName;  ///< the file's pixel type, for messages ("float", "uint32"...)
    std::vector<std::string> channelNames;  ///< one per channel ("R", "G", "B", "Z", "N.X"...)
};

/// One open image file. Not thread-safe; open one per thread (different readers may run
/// concurrently).
class ImageFileReader {
public:
    /// Opens the file; InputError naming it when it is not a readable image, IoError when the
    /// image plugin cannot be loaded.
    explicit ImageFileReader(const std::filesystem::path& file);
    ~ImageFileReader();
    ImageFileReader(const ImageFileReader&) = delete;
    ImageFileReader& operator=(const ImageFileReader&) = delete;

    const ImageFileSpec& spec() const { return mSpec; }
    /// Reads the first `channels` channels of the whole image as 8- or 16-bit integers
    /// (interleaved, rows top to bottom; width * height * channels values). UsageError for
    /// `channels` outside 1..spec().channels or `bits` other than 8 or 16, InputError on a
    /// decoding failure.
    void read(int channels, int bits, void* dst);
    /// Reads the first `channels` channels of the whole image as 32-bit floats (interleaved, rows
    /// top to bottom; width * height * channels values). Float and half files come back as
    /// stored; integer pixels are scaled to 0..1. UsageError for `channels` outside
    /// 1..spec().channels, InputError on a decoding failure.
    void readFloat(int channels, float* dst);

private:
    void requireChannels(int channels) const;

    std::filesystem::path mFile;
    void* mHandle = nullptr;
    ImageFileSpec mSpec;
};

/// Writes an 8- or 16-bit image of 1 or 3 channels (interleaved, rows top to bottom); the format
/// follows the extension (PNG compression level 0..9 where it applies). 8-bit values are written
/// as given (sRGB-encoded for colour images). UsageError for an unknown format, IoError
/// otherwise. Thread-safe for different files.
void writeImageFile(const std::filesystem::path& file, int width, int height, int channels,
                    int bits, const void* pixels, int compression = 6);

/// An 8-bit image of 1 or 3 channels (interleaved, rows top to bottom) encoded in memory as a
/// PNG file's bytes (level = zlib compression 0..9; 0 and 1 skip the row filters, for speed) or
/// a JPEG file's (level = quality 1..100). UsageError for another format or level, IoError when
/// the encoder fails. Thread-safe.
std::vector<unsigned char> encodeImage(const std::string& format, int width, int height,
                                       int channels, const void* pixels, int level);

/// Writes 32-bit float pixels (interleaved in the order of `channelNames`, rows top to bottom;
/// width * height * channelNames.size() values, in whatever unit the caller uses: linear
/// radiance, depth in mm, unit normals) as a ZIP-compressed OpenEXR file with those channel names
/// ("R", "G", "B"; "Z"; "N.X", "N.Y", "N.Z"). Lossless: the values read back bit for bit. OpenEXR
/// stores channels by name, so readers may list them in another order (ImageFileReader lists
/// R, G, B, A and Z first, then the rest alphabetically). UsageError for an extension other than
/// .exr, no, duplicate or empty channel names, a size that is not positive or null pixels;
/// IoError for a failed write. Thread-safe for different files.
void writeFloatImageFile(const std::filesystem::path& file, int width, int height,
                         const std::vector<std::string>& channelNames, const float* pixels);

}  // namespace cryoatlas
