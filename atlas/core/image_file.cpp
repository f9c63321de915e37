#include "atlas/core/image_file.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/imageio/image_plugin_api.h"

namespace cryoatlas {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPluginName = "libcryoatlas_imageio.so";

const CryoatlasImageApi& api() {
    static const CryoatlasImageApi* loaded = nullptr;
    static std::string failure;
    static std::once_flag once;
    std::call_once(once, [] {
        std::vector<fs::path> dirs;
        if (const char* env = std::getenv("CRYOATLAS_PLUGIN_DIR"); env && *env) dirs.push_back(env);
        std::error_code ec;
        const fs::path self = fs::read_symlink("/proc/self/exe", ec);
        if (!ec) dirs.push_back(self.parent_path());
        dirs.push_back(CRYOATLAS_PLUGIN_BUILD_DIR);
        std::string tried;
        for (const fs::path& d : dirs) {
            const fs::path p = d / kPluginName;
            tried += (tried.empty() ? "" : ", ") + d.string();
            if (!fs::exists(p)) continue;
            void* lib = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!lib) {
                failure = std::string("cannot load ") + p.string() + ": " + ::dlerror();
                return;
            }
            auto entry =
                reinterpret_cast<CryoatlasImageApiEntry>(::dlsym(lib, "cryoatlas_image_api"));
            const CryoatlasImageApi* a = entry ? entry() : nullptr;
            if (!a) {
                failure = p.string() + " is not a cryoatlas image plugin";
                return;
            }
            // The table grows with the version, so an older plugin lacks functions we call.
            if (a->version != kCryoatlasImageApiVersion) {
                failure = p.string() + " is image plugin version " + std::to_string(a->version) +
                          ", this program needs version " +
                          std::to_string(kCryoatlasImageApiVersion) + " (rebuild it)";
                return;
            }
            loaded = a;
            return;
        }
        failure = std::string("the image plugin ") + kPluginName + " was not found (looked in " +
                  tried + "; set CRYOATLAS_PLUGIN_DIR)";
    });
    if (!loaded) throw IoError(failure);
    return *loaded;
}

}  // namespace

ImageFileReader::ImageFileReader(const fs::path& file) : mFile(file) {
    CryoatlasImageSpec s{};
    char err[512] = {};
    mHandle = api().open(file.c_str(), &s, err, sizeof err);
    if (!mHandle) throw InputError("cannot read image " + file.string() + ": " + err);
    mSpec.width = s.width;
    mSpec.height = s.height;
    mSpec.depth = s.depth;
    mSpec.channels = s.channels;
    mSpec.bits = s.bits;
    mSpec.typeName = s.typeName;
    for (int c = 0; c < s.channels; ++c) {
        char name[256] = {};
        api().channelName(mHandle, c, name, sizeof name);
        mSpec.channelNames.emplace_back(name);
    }
}

ImageFileReader::~ImageFileReader() {
    if (mHandle) api().close(mHandle);
}

void ImageFileReader::requireChannels(int channels) const {
    if (channels < 1 || channels > mSpec.channels)
        throw UsageError("cannot read " + std::to_string(channels) + " channel(s) of image " +
                         mFile.string() + " (valid: 1.." + std::to_string(mSpec.channels) + ")");
}

void ImageFileReader::read(int channels, int bits, void* dst) {
    requireChannels(channels);
    if (bits != 8 && bits != 16)
        throw UsageError("cannot read image " + mFile.string() + " as " + std::to_string(bits) +
                         "-bit (valid: 8, 16)");
    char err[512] = {};
    if (api().read(mHandle, channels, bits, dst, err, sizeof err) != 0)
        throw InputError("cannot read image " + mFile.string() + ": " + err);
}

void ImageFileReader::readFloat(int channels, float* dst) {
    requireChannels(channels);
    char err[512] = {};
    if (api().readFloat(mHandle, channels, dst, err, sizeof err) != 0)
        throw InputError("cannot read image " + mFile.string() + ": " + err);
}

void writeImageFile(const fs::path& file, int width, int height, int channels, int bits,
                    const void* pixels, int compression) {
    char err[512] = {};
    const int rc = api().write(file.c_str(), width, height, channels, bits, pixels, compression,
                               err, sizeof err);
    if (rc == 1) throw UsageError("cannot write " + file.string() + ": unknown image format");
    if (rc != 0) throw IoError("cannot write " + file.string() + ": " + err);
}

std::vector<unsigned char> encodeImage(const std::string& format, int width, int height,
                                       int channels, const void* pixels, int level) {
    if (format != "png" && format != "jpeg")
        throw UsageError("image format '" + format + "' cannot be encoded; valid: png, jpeg", "format");
    if (format == "png" && (level < 0 || level > 9))
        throw UsageError("PNG compression level " + std::to_string(level) + ": valid: 0 to 9");
    if (format == "jpeg" && (level < 1 || level > 100))
        throw UsageError("JPEG quality " + std::to_string(level) + ": valid: 1 to 100", "quality");
    if (width <= 0 || height <= 0 || (channels != 1 && channels != 3) || !pixels)
        throw UsageError("cannot encode an image of " + std::to_string(width) + "x" +
                         std::to_string(height) + "x" + std::to_string(channels));
    void* buffer = nullptr;
    size_t size = 0;
    char err[512] = {};
    const int rc = api().encode(format.c_str(), width, height, channels, pixels, level, &buffer,
                                &size, err, sizeof err);
    if (rc != 0) throw IoError("cannot encode a " + format + " image: " + err);
    std::vector<unsigned char> out(static_cast<unsigned char*>(buffer),
                                   static_cast<unsigned char*>(buffer) + size);
    api().freeBuffer(buffer);
    return out;
}

void writeFloatImageFile(const fs::path& file, int width, int height,
                         const std::vector<std::string>& channelNames, const float* pixels) {
    if (width <= 0 || height <= 0)
        throw UsageError("cannot write " + file.string() + ": size " + std::to_string(width) + "x" +
                         std::to_string(height) + " (valid: positive)");
    if (!pixels) throw UsageError("cannot write " + file.string() + ": no pixels given");
    if (channelNames.empty())
        throw UsageError("cannot write " + file.string() + ": no channel names given");
    std::set<std::string> seen;
    std::vector<const char*> names;
    for (const std::string& n : channelNames) {
        if (n.empty() || !seen.insert(n).second)
            throw UsageError("cannot write " + file.string() + ": channel name '" + n +
                             "' is empty or given twice");
        names.push_back(n.c_str());
    }
    char err[512] = {};
    const int rc = api().writeFloat(file.c_str(), width, height, int(names.size()), names.data(),
                                    pixels, err, sizeof err);
    if (rc == 1) throw UsageError("cannot write " + file.string() + ": " + err);
    if (rc != 0) throw IoError("cannot write " + file.string() + ": " + err);
}

}  // namespace cryoatlas
