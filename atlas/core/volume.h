// Volume<T>: a dense voxel volume in one contiguous buffer, x fastest, with int64_t strides, plus
// its Geometry. It is the vocabulary type that ingest produces, segment consumes and render
// samples. AnyVolume holds one of the four supported voxel types when the type is known only at
// run time (a file on disk); code visits it once and then runs typed loops.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/geometry.h"
#include "atlas/core/uninitialised_allocator.h"
#include "atlas/core/voxel.h"

namespace cryoatlas {

template <typename T>
class Volume {
public:
    using value_type = T;

    Volume() = default;
    /// Allocates dims voxels set to `fill`. Throws UsageError on negative or overflowing dims.
    explicit Volume(const Dims& dims, const T& fill = T{}, const Geometry& geometry = {})
        : mDims(checkedDims(dims)), mGeometry(geometry),
          mData(static_cast<size_t>(voxelCount(mDims)), fill) {}
    /// Allocates dims voxels without writing them (huge pages where large): the caller must
    /// write every voxel before anything reads the volume. Throws as the constructor. For
    /// producers that write each voxel once themselves, often in a threaded loop, where the
    /// constructor's fill would be a single-threaded pass over fresh memory.
    static Volume uninitialised(const Dims& dims, const Geometry& geometry = {}) {
        Volume v;
        v.mDims = checkedDims(dims);
        v.mGeometry = geometry;
        v.mData.resize(static_cast<size_t>(voxelCount(v.mDims)));  // default-initialised
        return v;
    }

    const Dims& dims() const { return mDims; }
    int64_t dim(int axis) const { return mDims[axis]; }
    int64_t size() const { return voxelCount(mDims); }
    bool empty() const { return size() == 0; }
    /// Element strides: x = 1, y = dims.x, z = dims.x * dims.y.
    int64_t strideY() const { return mDims[0]; }
    int64_t strideZ() const { return mDims[0] * mDims[1]; }
    int64_t index(int64_t x, int64_t y, int64_t z) const { return x + strideY() * y + strideZ() * z; }
    bool contains(int64_t x, int64_t y, int64_t z) const {
        return x >= 0 && y >= 0 && z >= 0 && x < mDims[0] && y < mDims[1] && z < mDims[2];
    }

    T& operator()(int64_t x, int64_t y, int64_t z) { return mData[size_t(index(x, y, z))]; }
    const T& operator()(int64_t x, int64_t y, int64_t z) const {
        return mData[size_t(index(x, y, z))];
    }
    T* data() { return mData.data(); }
    const T* data() const { return mData.data(); }
    /// Pointer to the first voxel of slice z.
    T* slice(int64_t z) { return mData.data() + strideZ() * z; }
    const T* slice(int64_t z) const { return mData.data() + strideZ() * z; }
    size_t bytes() const { return mData.size() * sizeof(T); }

    const Geometry& geometry() const { return mGeometry; }
    Geometry& geometry() { return mGeometry; }

    friend bool operator==(const Volume&, const Volume&) = default;

private:
    static Dims checkedDims(const Dims& d) {
        int64_t n = 1;
        for (int64_t v : d) {
            if (v < 0 || (v > 0 && n > (int64_t(1) << 40) / v))
                throw UsageError("volume dimensions " + formatDims(d) +
                                 " are negative or too large (at most 2^40 voxels)");
            n *= v;
        }
        return d;
    }

    Dims mDims{0, 0, 0};
    Geometry mGeometry;
    std::vector<T, UninitialisedAllocator<T>> mData;
};

using AnyVolume =
    std::variant<Volume<uint8_t>, Volume<uint16_t>, Volume<float>, Volume<Rgb8>>;

/// Voxel type of whichever volume the variant holds.
VoxelType voxelTypeOf(const AnyVolume& v);
/// Dims of whichever volume the variant holds.
const Dims& dimsOf(const AnyVolume& v);
/// Geometry of whichever volume the variant holds.
const Geometry& geometryOf(const AnyVolume& v);
Geometry& geometryOf(AnyVolume& v);
/// Raw voxel bytes of whichever volume the variant holds.
const uint8_t* bytesOf(const AnyVolume& v);
uint8_t* bytesOf(AnyVolume& v);
size_t byteCount(const AnyVolume& v);
/// An empty volume of the given type and dims, zero-filled.
AnyVolume makeVolume(VoxelType t, const Dims& dims, const Geometry& g = {});

/// The sub-volume of voxels begin <= index < end (clipped to the volume), copied, with the
/// geometry that keeps every voxel where it was in the world (subGridGeometry).
AnyVolume cropVolume(const AnyVolume& v, const Dims& begin, const Dims& end);

}  // namespace cryoatlas
