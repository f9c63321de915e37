// The C interface between atlas/core/image_file.cpp and the OpenImageIO plugin: plain functions and
// C types only, so the plugin shares no C++ ABI, allocator or exception with its host. Errors come
// back as a non-zero status and a message written into the caller's buffer. The host refuses a
// plugin whose version differs from its own, so new functions go at the end with a version bump.
#pragma once

#include <stddef.h>

extern "C" {

/* 2: added readFloat, channelName and writeFloat. 3: added encode and freeBuffer. */
enum { kCryoatlasImageApiVersion = 3 };

struct CryoatlasImageSpec {
    int width, height, depth, channels;
    int bits; /* 8 or 16 for integer pixels, else 0 */
    char typeName[32];
};

struct CryoatlasImageApi {
    int version;
    /* Returns a handle, or null with the reason in err. */
    void* (*open)(const char* path, CryoatlasImageSpec* spec, char* err, size_t errSize);
    /* 0 on success. */
    int (*read)(void* handle, int channels, int bits, void* dst, char* err, size_t errSize);
    void (*close)(void* handle);
    /* 0 on success, 1 for an unknown format, 2 for a failed write. */
    int (*write)(const char* path, int width, int height, int channels, int bits,
                 const void* pixels, int compression, char* err, size_t errSize);
    /* Since version 2. */
    /* The first `channels` channels as 32-bit floats (integer pixels scaled to 0..1); 0 on
       success. */
    int (*readFloat)(void* handle, int channels, float* dst, char* err, size_t errSize);
    /* The name of channel `channel` into dst (truncated to dstSize); 0 on success, 1 when out of
       range. */
    int (*channelName)(void* handle, int channel, char* dst, size_t dstSize);
    /* 32-bit float pixels with the given channel names, written as ZIP-compressed OpenEXR.
       0 on success, 1 for a format that cannot hold named float channels, 2 for a failed write. */
    int (*writeFloat)(const char* path, int width, int height, int channels,
                      const char* const* channelNames, const float* pixels, char* err,
                      size_t errSize);
    /* Since version 3. */
    /* An 8-bit image encoded in memory as "png" or "jpeg" (quality 1..100 for JPEG, compression
       level 0..9 for PNG); the bytes in *out (free them with freeBuffer), their count in *size.
       0 on success, 1 for an unknown format, 2 for a failed encoding. */
    int (*encode)(const char* format, int width, int height, int channels, const void* pixels,
                  int level, void** out, size_t* size, char* err, size_t errSize);
    void (*freeBuffer)(void* buffer);
};

/* The one symbol the plugin exports. */
const CryoatlasImageApi* cryoatlas_image_api(void);
typedef const CryoatlasImageApi* (*CryoatlasImageApiEntry)(void);
}
