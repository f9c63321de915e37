// NIfTI-1 single-file reader. The 348-byte header is read field by field at its fixed offsets,
// in the byte order that makes sizeof_hdr read 348; a .nii.gz (detected by its gzip magic, not its
// name) is inflated whole first, bounded by deflate's maximum ratio. Orientation follows the
// standard's three methods in its order of preference: the sform affine (sform_code > 0), the
// qform quaternion with pixdim and qfac (qform_code > 0), else pixdim alone. Lengths are
// converted to millimetres from xyzt_units (metres and micrometres; unknown means mm).
#include "ingest/nifti.h"

#include <cmath>

#include "atlas/core/error.h"
#include "ingest/compression.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

namespace {

constexpr size_t kHeaderBytes = 348;

// Field offsets in the NIfTI-1 header (nifti1.h).
enum Offset : size_t {
    kSizeofHdr = 0,
    kDim = 40,
    kDatatype = 70,
    kPixdim = 76,
    kVoxOffset = 108,
    kSclSlope = 112,
    kSclInter = 116,
    kXyztUnits = 123,
    kQformCode = 252,
    kSformCode = 254,
    kQuaternB = 256,
    kQoffsetX = 268,
    kSrowX = 280,
    kMagic = 344,
};

class NiftiHeader {
public:
    NiftiHeader(const uint8_t* p, size_t bytes, const std::string& file) : mP(p), mFile(file) {
        if (bytes < kHeaderBytes)
            throw InputError(file + ": truncated NIfTI-1 header: " + std::to_string(bytes) +
                             " bytes, but the header needs " + std::to_string(kHeaderBytes));
        const int32_t le = loadValue<int32_t>(p + kSizeofHdr, false);
        const int32_t be = loadValue<int32_t>(p + kSizeofHdr, true);
        if (le == 540 || be == 540)
            throw InputError(file + ": this is a NIfTI-2 file; only NIfTI-1 is supported");
        if (le != 348 && be != 348)
            throw InputError(file + ": not a NIfTI-1 file (sizeof_hdr is " + std::to_string(le) +
                             ", expected 348)");
        mBig = le != 348;
        const std::string magic(reinterpret_cast<const char*>(p + kMagic), 3);
        if (magic == "ni1")
            throw InputError(file +
                             ": a NIfTI-1 .hdr/.img pair; only single files (.nii, "
                             ".nii.gz) are supported");
        if (magic != "n+1" || p[kMagic + 3] != 0)
            throw InputError(file + ": not a single-file NIfTI-1 image (magic must be 'n+1')");
    }

    bool bigEndian() const { return mBig; }
    int16_t i16(size_t off) const { return loadValue<int16_t>(mP + off, mBig); }
    uint8_t u8(size_t off) const { return mP[off]; }
    // A float field as stored (possibly NaN).
    float rawF32(size_t off) const { return loadValue<float>(mP + off, mBig); }
    // A float field, which must be finite.
    double f32(size_t off, const std::string& field) const {
        const float v = rawF32(off);
        if (!std::isfinite(v))
            throw InputError(mFile + ": NIfTI field " + field + " is not finite");
        return v;
    }
    std::string what(const std::string& field) const { return mFile + ": NIfTI field " + field; }

private:
    const uint8_t* mP;
    std::string mFile;
    bool mBig = false;
};

struct DataType {
    SampleType type;
    int channels;
};

DataType parseDatatype(int code, const NiftiHeader& h) {
    switch (code) {
        case 2:
            return {SampleType::UInt8, 1};
        case 4:
            return {SampleType::Int16, 1};
        case 8:
            return {SampleType::Int32, 1};
        case 16:
            return {SampleType::Float32, 1};
        case 64:
            return {SampleType::Float64, 1};
        case 128:
            return {SampleType::UInt8, 3};  // RGB24, interleaved per voxel
        case 256:
            return {SampleType::Int8, 1};
        case 512:
            return {SampleType::UInt16, 1};
        case 768:
            return {SampleType::UInt32, 1};
        case 1024:
            return {SampleType::Int64, 1};
        case 1280:
            return {SampleType::UInt64, 1};
    }
    throw InputError(h.what("datatype") + ": " + std::to_string(code) +
                     " is not supported; valid: 2 (uint8), 4 (int16), 8 (int32), 16 (float32), 64 "
                     "(float64), 128 (RGB24), 256 (int8), 512 (uint16), 768 (uint32), 1024 "
                     "(int64), 1280 (uint64)");
}

Dims readDims(const NiftiHeader& h) {
    const int rank = h.i16(kDim);
    if (rank < 2 || rank > 7)
        throw InputError(h.what("dim[0]") + ": " + std::to_string(rank) +
                         "; valid: 2 or 3 (or more when every extra dim is 1)");
    Dims d{1, 1, 1};
    for (int i = 1; i <= rank; ++i) {
        const int64_t n = h.i16(kDim + 2 * size_t(i));
        if (i <= 3) {
            if (n < 1 || n > kMaxSize)
                throw InputError(h.what("dim[" + std::to_string(i) + "]") + ": " +
                                 std::to_string(n) + " must be at least 1");
            d[size_t(i - 1)] = n;
        } else if (n != 1) {
            throw InputError(h.what("dim[" + std::to_string(i) + "]") + ": " + std::to_string(n) +
                             "; only 2-D and 3-D images are supported (extra dims must be 1)");
        }
    }
    return d;
}

// Millimetres per file unit, from the spatial bits of xyzt_units.
double unitScale(const NiftiHeader& h) {
    switch (h.u8(kXyztUnits) & 0x07) {
        case 1:
            return 1000.0;  // metres
        case 3:
            return 0.001;  // micrometres
        default:
            return 1.0;  // millimetres, or unknown
    }
}

// pixdim[1..3] in mm; a non-positive value is allowed (as 1) only on an axis of one voxel.
glm::dvec3 voxelSize(const NiftiHeader& h, const Dims& dims, double unit) {
    glm::dvec3 s;
    for (int a = 0; a < 3; ++a) {
        const std::string field = "pixdim[" + std::to_string(a + 1) + "]";
        const double v = h.f32(kPixdim + 4 * size_t(a + 1), field);
        if (v <= 0.0 && dims[size_t(a)] > 1)
            throw InputError(h.what(field) + ": " + std::to_string(v) +
                             " must be > 0 (the voxel size)");
        s[a] = v > 0.0 ? v * unit : 1.0;
    }
    return s;
}

Geometry readGeometry(const NiftiHeader& h, const Dims& dims) {
    const double unit = unitScale(h);
    if (h.i16(kSformCode) > 0) {
        glm::dmat3 axes;
        glm::dvec3 origin;
        for (int r = 0; r < 3; ++r) {
            const std::string row = std::string("srow_") + "xyz"[r];
            for (int c = 0; c < 3; ++c)
                axes[c][r] = h.f32(kSrowX + 16 * size_t(r) + 4 * size_t(c), row) * unit;
            origin[r] = h.f32(kSrowX + 16 * size_t(r) + 12, row) * unit;
        }
        return geometryFromAxes(axes, origin, h.what("sform (srow_x/y/z)"));
    }
    Geometry g;
    g.spacing = voxelSize(h, dims, unit);
    if (h.i16(kQformCode) > 0) {
        double b = h.f32(kQuaternB, "quatern_b"), c = h.f32(kQuaternB + 4, "quatern_c"),
               d = h.f32(kQuaternB + 8, "quatern_d");
        // As nifti1_io.c: a = sqrt(1 - b^2 - c^2 - d^2), renormalizing when that is negative.
        double a = 1.0 - (b * b + c * c + d * d);
        if (a < 1e-7) {
            const double n = std::sqrt(b * b + c * c + d * d);
            b /= n, c /= n, d /= n;
            a = 0.0;
        } else {
            a = std::sqrt(a);
        }
        const double qfac = h.f32(kPixdim, "pixdim[0]") < 0.0 ? -1.0 : 1.0;
        // Rows of the rotation matrix; glm is column-major, so set m[col][row].
        const double r[3][3] = {
            {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
            {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
            {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b},
        };
        for (int row = 0; row < 3; ++row)
            for (int col = 0; col < 3; ++col)
                g.direction[col][row] = r[row][col] * (col == 2 ? qfac : 1.0);
        for (int i = 0; i < 3; ++i)
            g.origin[i] =
                h.f32(kQoffsetX + 4 * size_t(i), std::string("qoffset_") + "xyz"[i]) * unit;
    }
    return g;
}


// The header and where the data lies. A .nii is read header first (`inflated` stays empty). A
// .nii.gz (by its gzip magic) is inflated whole, header and data, into `inflated` when it is
// given (the whole-volume read); without it, only the header is inflated, and the result
// describes the compressed stream.
RawFileData describeNifti(const fs::path& path, std::vector<uint8_t>* inflated) {
    const std::string file = path.string();
    std::vector<uint8_t> bytes =
        readFileBytes(path, 0, std::min<uint64_t>(fileSize(path), kHeaderBytes));
    const bool gzip = bytes.size() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b;
    if (gzip && inflated) {
        const auto compressed = readFileRest(path, 0);
        *inflated = inflateBytes(compressed.data(), compressed.size(), -1, file);
    } else if (gzip) {
        bytes.resize(kHeaderBytes);
        InflateFile(path, 0, file).read(bytes.data(), bytes.size());
    }
    const std::vector<uint8_t>& head = gzip && inflated ? *inflated : bytes;
    const NiftiHeader h(head.data(), head.size(), file);

    const DataType dt = parseDatatype(h.i16(kDatatype), h);
    RawFileData d;
    d.path = path;
    d.what = file;
    d.extra = ExtraBytes::Allow;
    RawLayout& layout = d.layout;
    layout.dims = readDims(h);
    layout.type = dt.type;
    layout.channels = dt.channels;
    layout.bigEndian = h.bigEndian();
    // Scaling applies to scalar data only; slope 0 means "no scaling" in NIfTI-1. As in
    // nifti1_io.c, a non-finite slope or intercept counts as 0 (nibabel writes NaN for "unset").
    const auto finiteOrZero = [](float v) { return std::isfinite(v) ? double(v) : 0.0; };
    const double slope = finiteOrZero(h.rawF32(kSclSlope));
    const double inter = finiteOrZero(h.rawF32(kSclInter));
    if (dt.channels == 1 && slope != 0.0 && !(slope == 1.0 && inter == 0.0))
        layout.scale = LinearScale{slope, inter};
    d.geometry = readGeometry(h, layout.dims);

    const double voxOffset = h.f32(kVoxOffset, "vox_offset");
    if (voxOffset < double(kHeaderBytes) || voxOffset != std::floor(voxOffset) ||
        voxOffset > double(kMaxSize))
        throw InputError(h.what("vox_offset") + ": " + std::to_string(voxOffset) +
                         " must be a whole number of bytes, at least 348 (usually 352)");
    d.offset = int64_t(voxOffset);
    if (gzip && !inflated) {
        d.compressed = true;  // the header is inside the stream: skip it there
        d.skip = uint64_t(voxOffset);
        d.offset = 0;
    }
    return d;
}

AnyVolume decodeInflated(const RawFileData& d, const std::vector<uint8_t>& inflated) {
    const size_t start = size_t(std::min<uint64_t>(uint64_t(d.offset), inflated.size()));
    return decodeRaw(inflated.data() + start, inflated.size() - start, d.layout, d.geometry,
                     ExtraBytes::Allow, d.what);
}

}  // namespace

AnyVolume readNifti(const fs::path& path) {
    std::vector<uint8_t> inflated;
    const RawFileData d = describeNifti(path, &inflated);
    return inflated.empty() ? readRawFile(d) : decodeInflated(d, inflated);
}

std::unique_ptr<SlabReader> openNifti(const fs::path& path) {
    return openRawFile(describeNifti(path, nullptr));
}

}  // namespace cryoatlas::ingest
