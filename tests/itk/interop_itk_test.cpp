// Interop conformance against ITK 5.2's ImageFileReader and ImageFileWriter (itk::NrrdImageIO,
// itk::NiftiImageIO, itk::MetaImageIO, each set explicitly: no IO factory is registered), in both
// directions, on small volumes (23x17x9) with anisotropic spacing, an origin far from 0 and three
// non-identity frames (an oblique rotation, the same rotation with one axis flipped so that the
// grid is left-handed, and a permutation with flips):
//  - ITK reads what we write: ingest::writeNrrd (raw and gzip; uint8, uint16, float, RGB), the
//    label writers that `cryoatlas export` uses (interop::writeLabelFile: label NRRD, NIfTI label
//    volume, .seg.nrrd, whose first layer ITK sees as a scalar 3-D image when there is one layer
//    and as the first component of a vector pixel when a "list" axis holds several), and the
//    phantom's labels.nrrd, with the same size, spacing, origin, direction (ITK's frame is LPS,
//    as the atlas world), pixel type and voxels. The project has no MetaImage writer
//    (writeLabelFile refuses LabelFormat::MetaImage), so there is nothing of ours to check there.
//  - We read what ITK writes, for uint8, uint16, float and RGB: NRRD (.nrrd raw and gzip, .nhdr
//    with .raw or .raw.gz), NIfTI (.nii, .nii.gz) and MetaImage (.mha raw and compressed, .mhd
//    with .raw or .zraw), with ingest::readVolumeFile, and the integer ones with
//    interop::readLabelFile too.
//  - NIfTI carries its geometry twice (qform and sform); copies of the .nii files with one of the
//    two codes set to 0 check each transform alone, on both sides.
// Frames: NIfTI stores RAS; ITK turns it into LPS on reading and back on writing. readLabelFile
// turns it into LPS too (its geometry compares with ITK's directly), while readVolumeFile keeps
// the file's RAS frame as the scanner frame (ingest/nifti.h), so its geometry is compared with
// ITK's flipped in x and y.
// Tolerances: NRRD and MetaImage headers carry decimal numbers that round-trip doubles, so their
// geometry must agree to 1e-9 mm (or 1e-12 relative); NIfTI stores its transform in float32, so
// there it is 1e-6 relative (of the spacing, of the origin's magnitude, of the unit direction).
// Voxels compare exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <itkRGBPixel.h>
#include <itkVectorImage.h>

#include "atlas/core/error.h"
#include "atlas/core/mask.h"
#include "atlas/core/volume.h"
#include "ingest/nrrd.h"
#include "ingest/phantom.h"
#include "ingest/volume_file.h"
#include "interop/label_file.h"
#include "interop/label_volume.h"
#include "interop/palette.h"
#include "support/test_support.h"

using namespace cryoatlas;
namespace fs = std::filesystem;

namespace {

using test::TempDir;
using ItkRgb = itk::RGBPixel<uint8_t>;

template <typename T>
struct ItkPixel {
    using type = T;
};
template <>
struct ItkPixel<Rgb8> {
    using type = ItkRgb;
};
template <typename T>
using ItkImage = itk::Image<typename ItkPixel<T>::type, 3>;

const Dims kDims{23, 17, 9};

// ---- frames and tolerances ------------------------------------------------------------------

struct Frame {
    std::string name;
    Geometry geometry;
};

// Rotation by `angle` radians about `axis` (Rodrigues), as glm columns.
glm::dmat3 rotation(glm::dvec3 axis, double angle) {
    axis = glm::normalize(axis);
    const double c = std::cos(angle), s = std::sin(angle);
    glm::dmat3 r;
    for (int col = 0; col < 3; ++col)
        for (int row = 0; row < 3; ++row) {
            double v = (1 - c) * axis[row] * axis[col] + (row == col ? c : 0.0);
            // + s * [axis]x (row, col)
            if (row == 0 && col == 1) v -= s * axis.z;
            if (row == 0 && col == 2) v += s * axis.y;
            if (row == 1 && col == 0) v += s * axis.z;
            if (row == 1 && col == 2) v -= s * axis.x;
            if (row == 2 && col == 0) v -= s * axis.y;
            if (row == 2 && col == 1) v += s * axis.x;
            r[col][row] = v;
        }
    return r;
}

std::vector<Frame> frames() {
    Geometry base;
    base.spacing = {0.33, 0.71, 2.3};
    base.origin = {-1234.56, 876.25, 10432.1};
    std::vector<Frame> out;
    Geometry g = base;
    g.direction = rotation({1, 2, 3}, 0.5);
    out.push_back({"oblique", g});
    g.direction[1] = -g.direction[1];  // left-handed
    out.push_back({"oblique flipped", g});
    g.direction = glm::dmat3(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, -1));
    out.push_back({"permuted flipped", g});
    return out;
}

struct Tol {
    double absMm;
    double rel;
};
constexpr Tol kTextTol{1e-9, 1e-12};    // NRRD, MetaImage: round-trip decimal numbers
constexpr Tol kFloat32Tol{1e-9, 1e-6};  // NIfTI: float32 transform

double bound(Tol t, double scale) { return std::max(t.absMm, t.rel * std::abs(scale)); }

// The same geometry seen in the other one of RAS and LPS (x and y change sign).
Geometry flipRasLps(const Geometry& g) {
    Geometry out = g;
    for (int a = 0; a < 2; ++a) {
        out.origin[a] = -g.origin[a];
        for (int c = 0; c < 3; ++c) out.direction[c][a] = -g.direction[c][a];
    }
    return out;
}

void expectSameGeometry(const Geometry& got, const Geometry& want, Tol tol,
                        const std::string& what) {
    const double originScale =
        std::max({std::abs(want.origin.x), std::abs(want.origin.y), std::abs(want.origin.z)});
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(got.spacing[a], want.spacing[a], bound(tol, want.spacing[a]))
            << what << ": spacing[" << a << "]";
        EXPECT_NEAR(got.origin[a], want.origin[a], bound(tol, originScale))
            << what << ": origin[" << a << "]";
        for (int r = 0; r < 3; ++r)
            EXPECT_NEAR(got.direction[a][r], want.direction[a][r], bound(tol, 1.0))
                << what << ": direction of index axis " << a << ", component " << r;
    }
    EXPECT_TRUE(got.registration == glm::dmat4(1.0)) << what << ": registration not identity";
}

// ---- ITK images -----------------------------------------------------------------------------

enum class Io { Nrrd, Nifti, Meta };

itk::ImageIOBase::Pointer makeIo(Io io) {
    switch (io) {
        case Io::Nrrd:
            return itk::NrrdImageIO::New().GetPointer();
        case Io::Nifti:
            return itk::NiftiImageIO::New().GetPointer();
        case Io::Meta:
            return itk::MetaImageIO::New().GetPointer();
    }
    return nullptr;
}

template <typename Image>
Geometry geometryOfItk(const Image* image) {
    Geometry g;
    for (unsigned a = 0; a < 3; ++a) {
        g.spacing[int(a)] = image->GetSpacing()[a];
        g.origin[int(a)] = image->GetOrigin()[a];
        for (unsigned r = 0; r < 3; ++r)
            g.direction[int(a)][int(r)] = image->GetDirection()[r][a];  // ITK: column a = axis a
    }
    return g;
}

template <typename Image>
void setItkGeometry(Image* image, const Geometry& g) {
    typename Image::SpacingType spacing;
    typename Image::PointType origin;
    typename Image::DirectionType direction;
    for (unsigned a = 0; a < 3; ++a) {
        spacing[a] = g.spacing[int(a)];
        origin[a] = g.origin[int(a)];
        for (unsigned r = 0; r < 3; ++r) direction[r][a] = g.direction[int(a)][int(r)];
    }
    image->SetSpacing(spacing);
    image->SetOrigin(origin);
    image->SetDirection(direction);
}

template <typename T>
typename ItkPixel<T>::type toItkPixel(const T& v) {
    return v;
}
template <>
ItkRgb toItkPixel(const Rgb8& v) {
    ItkRgb p;
    p.Set(v.r, v.g, v.b);
    return p;
}

template <typename T>
T fromItkPixel(const typename ItkPixel<T>::type& v) {
    return v;
}
template <>
Rgb8 fromItkPixel(const ItkRgb& v) {
    return {v.GetRed(), v.GetGreen(), v.GetBlue()};
}

template <typename T>
typename ItkImage<T>::Pointer toItk(const Volume<T>& v) {
    using Image = ItkImage<T>;
    auto image = Image::New();
    typename Image::SizeType size;
    for (unsigned a = 0; a < 3; ++a) size[a] = itk::SizeValueType(v.dim(int(a)));
    image->SetRegions(typename Image::RegionType(size));
    setItkGeometry(image.GetPointer(), v.geometry());
    image->Allocate();
    auto* p = image->GetBufferPointer();
    for (int64_t i = 0; i < v.size(); ++i) p[i] = toItkPixel(v.data()[i]);
    return image;
}

// The reader's output, its ImageIO (for the pixel type it saw) and any error.
template <typename Image>
struct ItkRead {
    typename Image::Pointer image;
    itk::ImageIOBase::Pointer io;
    std::string error;
};

template <typename Image>
ItkRead<Image> itkRead(const fs::path& path, Io io) {
    ItkRead<Image> out;
    auto reader = itk::ImageFileReader<Image>::New();
    out.io = makeIo(io);
    reader->SetImageIO(out.io);
    reader->SetFileName(path.string());
    try {
        reader->Update();
        out.image = reader->GetOutput();
    } catch (const itk::ExceptionObject& e) {
        out.error = e.GetDescription();
    }
    return out;
}

template <typename T>
std::string itkWrite(const Volume<T>& v, const fs::path& path, Io io, bool compress) {
    auto writer = itk::ImageFileWriter<ItkImage<T>>::New();
    writer->SetImageIO(makeIo(io));
    writer->SetFileName(path.string());
    const auto image = toItk(v);
    writer->SetInput(image);
    writer->SetUseCompression(compress);
    try {
        writer->Update();
    } catch (const itk::ExceptionObject& e) {
        return e.GetDescription();
    }
    return {};
}

// What ITK's ImageIO should report for our voxel types.
template <typename T>
itk::IOComponentEnum expectedComponent() {
    if constexpr (std::is_same_v<T, uint16_t>) return itk::IOComponentEnum::USHORT;
    if constexpr (std::is_same_v<T, float>) return itk::IOComponentEnum::FLOAT;
    return itk::IOComponentEnum::UCHAR;
}
template <typename T>
itk::IOPixelEnum expectedPixel() {
    return std::is_same_v<T, Rgb8> ? itk::IOPixelEnum::RGB : itk::IOPixelEnum::SCALAR;
}

// ---- voxels ---------------------------------------------------------------------------------

template <typename T>
std::string formatVoxel(const T& v) {
    if constexpr (std::is_same_v<T, Rgb8>)
        return "(" + std::to_string(v.r) + "," + std::to_string(v.g) + "," + std::to_string(v.b) +
               ")";
    else {
        std::ostringstream s;
        s.precision(9);
        s << +v;
        return s.str();
    }
}

// Pseudo-random voxels over the whole range of the type (float: negative, fractional, large).
template <typename T>
Volume<T> randomVolume(const Geometry& g, uint64_t seed) {
    Volume<T> v(kDims, T{}, g);
    std::mt19937_64 rng(seed);
    for (int64_t i = 0; i < v.size(); ++i) {
        const uint64_t r = rng();
        if constexpr (std::is_same_v<T, Rgb8>)
            v.data()[i] = {uint8_t(r), uint8_t(r >> 8), uint8_t(r >> 16)};
        else if constexpr (std::is_same_v<T, float>)
            v.data()[i] = float((double(r >> 11) / double(1ull << 53) - 0.5) * 2e4);
        else
            v.data()[i] = T(r);
    }
    return v;
}

// A label volume: background and a few label values, including the type's largest.
template <typename T>
Volume<T> labelVolume(const Geometry& g, uint64_t seed) {
    static_assert(std::is_same_v<T, uint8_t> || std::is_same_v<T, uint16_t>);
    const std::vector<uint16_t> values = std::is_same_v<T, uint8_t>
                                             ? std::vector<uint16_t>{0, 0, 1, 2, 7, 255}
                                             : std::vector<uint16_t>{0, 0, 1, 300, 40000, 65535};
    Volume<T> v(kDims, T{}, g);
    std::mt19937_64 rng(seed);
    for (int64_t i = 0; i < v.size(); ++i) v.data()[i] = T(values[rng() % values.size()]);
    return v;
}

// Number of voxels that differ between our volume and a buffer of ITK pixels (x fastest); the
// first difference goes into `first`.
template <typename T, typename P>
int64_t voxelDifferences(const Volume<T>& ours, const P* itk, std::string& first) {
    int64_t n = 0;
    for (int64_t i = 0; i < ours.size(); ++i)
        if (!(fromItkPixel<T>(itk[i]) == ours.data()[i])) {
            if (n++ == 0)
                first = "voxel " + std::to_string(i) + ": ours " + formatVoxel(ours.data()[i]) +
                        ", ITK's " + formatVoxel(fromItkPixel<T>(itk[i]));
        }
    return n;
}

template <typename T>
const char* typeName() {
    if constexpr (std::is_same_v<T, uint8_t>) return "uint8";
    if constexpr (std::is_same_v<T, uint16_t>) return "uint16";
    if constexpr (std::is_same_v<T, float>) return "float";
    return "rgb";
}

// ITK reads `path` (which we wrote from `ours`) as ItkImage<T>: the pixel type it saw, the size,
// the geometry (compared with `want`, ours by default) and the voxels.
template <typename T>
void expectItkReads(const fs::path& path, Io io, const Volume<T>& ours, Tol tol,
                    const std::string& what) {
    const auto r = itkRead<ItkImage<T>>(path, io);
    ASSERT_TRUE(r.error.empty()) << what << ": ITK cannot read " << path << ": " << r.error;
    EXPECT_EQ(r.io->GetComponentType(), expectedComponent<T>())
        << what << ": ITK sees component type "
        << itk::ImageIOBase::GetComponentTypeAsString(r.io->GetComponentType());
    EXPECT_EQ(r.io->GetPixelType(), expectedPixel<T>())
        << what << ": ITK sees pixel type "
        << itk::ImageIOBase::GetPixelTypeAsString(r.io->GetPixelType());
    EXPECT_EQ(r.io->GetNumberOfDimensions(), 3u) << what;
    const auto size = r.image->GetLargestPossibleRegion().GetSize();
    ASSERT_EQ((Dims{int64_t(size[0]), int64_t(size[1]), int64_t(size[2])}), ours.dims()) << what;
    expectSameGeometry(geometryOfItk(r.image.GetPointer()), ours.geometry(), tol, what);
    std::string first;
    EXPECT_EQ(voxelDifferences(ours, r.image->GetBufferPointer(), first), 0)
        << what << ": " << first;
}

// Our reading of `path` (which ITK wrote from `itk`): the type, dims, geometry (against `want`)
// and voxels.
template <typename T>
void expectSameVolume(const AnyVolume& got, const Volume<T>& want, const Geometry& wantGeometry,
                      Tol tol, const std::string& what) {
    ASSERT_EQ(voxelTypeOf(got), voxelTypeOf<T>())
        << what << ": read as " << voxelTypeName(voxelTypeOf(got)) << ", written as "
        << typeName<T>();
    const Volume<T>& v = std::get<Volume<T>>(got);
    ASSERT_EQ(v.dims(), want.dims()) << what;
    expectSameGeometry(v.geometry(), wantGeometry, tol, what);
    int64_t n = 0;
    std::string first;
    for (int64_t i = 0; i < v.size(); ++i)
        if (!(v.data()[i] == want.data()[i]) && n++ == 0)
            first = "voxel " + std::to_string(i) + ": ours " + formatVoxel(v.data()[i]) +
                    ", ITK wrote " + formatVoxel(want.data()[i]);
    EXPECT_EQ(n, 0) << what << ": " << first;
}

template <typename F>
void forEachType(F&& f) {
    f(uint8_t{});
    f(uint16_t{});
    f(float{});
    f(Rgb8{});
}

std::string readError(const std::function<void()>& read) {
    try {
        read();
    } catch (const std::exception& e) {
        return e.what();
    }
    return {};
}

// A copy of the single-file .nii at `path` with one transform's code set to 0 (NIfTI-1 header:
// qform_code at byte 252, sform_code at 254, int16), so that a reader must use the other one.
// Fails the test unless both codes were set (> 0) in the original.
enum class Keep { QformOnly, SformOnly };
fs::path withOneTransform(const fs::path& path, Keep keep, const std::string& what) {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < 352) {
        ADD_FAILURE() << what << ": " << path << " is not a single-file NIfTI-1";
        return path;
    }
    int16_t qformCode = 0, sformCode = 0;
    std::memcpy(&qformCode, bytes.data() + 252, 2);
    std::memcpy(&sformCode, bytes.data() + 254, 2);
    EXPECT_GT(qformCode, 0) << what << ": qform_code";
    EXPECT_GT(sformCode, 0) << what << ": sform_code";
    const int16_t zero = 0;
    std::memcpy(bytes.data() + (keep == Keep::QformOnly ? 254 : 252), &zero, 2);
    fs::path out = path;
    out.replace_filename((keep == Keep::QformOnly ? "qform-" : "sform-") +
                         path.filename().string());
    std::ofstream(out, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return out;
}

// ============================================================================================
// ITK reads what we write
// ============================================================================================

TEST(ItkReadsOurFiles, NrrdOfEveryTypeEncodingAndFrame) {
    TempDir dir;
    uint64_t seed = 1;
    for (const Frame& frame : frames())
        for (const auto encoding : {ingest::NrrdEncoding::Raw, ingest::NrrdEncoding::Gzip})
            forEachType([&](auto tag) {
                using T = decltype(tag);
                const std::string what =
                    std::string("writeNrrd ") + typeName<T>() +
                    (encoding == ingest::NrrdEncoding::Raw ? " raw " : " gzip ") + frame.name;
                const Volume<T> v = randomVolume<T>(frame.geometry, seed++);
                const fs::path path = dir / ("v" + std::to_string(seed) + ".nrrd");
                ingest::writeNrrd(AnyVolume(v), path, encoding);
                expectItkReads(path, Io::Nrrd, v, kTextTol, what);
            });
}

// Two masks that share no voxel and a third that lies inside the first (so .seg.nrrd needs a
// second layer), on `g`.
std::vector<Mask> labelMasks(const Geometry& g) {
    std::vector<Mask> masks(3, Mask(kDims, g));
    for (int64_t z = 0; z < kDims[2]; ++z)
        for (int64_t y = 0; y < kDims[1]; ++y)
            for (int64_t x = 0; x < kDims[0]; ++x) {
                const double dx = double(x) - 7, dy = double(y) - 8, dz = double(z) - 4;
                const double r2 = dx * dx + dy * dy + 4 * dz * dz;
                masks[0].set(x, y, z, r2 <= 36);
                masks[1].set(x, y, z, x >= 15 && (y + z) % 3 != 0);
                masks[2].set(x, y, z, r2 <= 9);
            }
    return masks;
}

interop::LabelLayers packMasks(const std::vector<Mask>& masks, const std::vector<size_t>& which,
                               bool singleLayer) {
    std::vector<interop::LabelledMask> in;
    for (size_t i : which)
        in.push_back({"entry_" + std::to_string(i), &masks[i], interop::paletteColour(i), true});
    return interop::packLabels(in, singleLayer);
}

// A uint16 label layer (what export packs once a layer holds more than 255 entries) with a
// segment per label value.
interop::LabelLayers wideLabels(const Geometry& g) {
    interop::LabelLayers out;
    const Volume<uint16_t> v = labelVolume<uint16_t>(g, 99);
    std::set<uint16_t> values(v.data(), v.data() + v.size());
    values.erase(0);
    for (uint16_t value : values) {
        interop::Segment s;
        s.name = "label_" + std::to_string(value);
        s.label = value;
        s.extent = {0, kDims[0] - 1, 0, kDims[1] - 1, 0, kDims[2] - 1};
        out.segments.push_back(s);
    }
    out.layers.push_back(AnyVolume(v));
    return out;
}

template <typename F>
void visitLabels(const AnyVolume& layer, F&& f) {
    if (const auto* v8 = std::get_if<Volume<uint8_t>>(&layer))
        f(*v8);
    else if (const auto* v16 = std::get_if<Volume<uint16_t>>(&layer))
        f(*v16);
    else
        ADD_FAILURE() << "a packed label layer is " << voxelTypeName(voxelTypeOf(layer));
}

TEST(ItkReadsOurFiles, LabelNrrdAsExportWritesIt) {
    TempDir dir;
    int n = 0;
    for (const Frame& frame : frames()) {
        const std::vector<Mask> masks = labelMasks(frame.geometry);
        for (const interop::LabelLayers& labels :
             {packMasks(masks, {0, 1}, true), wideLabels(frame.geometry)}) {
            ASSERT_EQ(labels.layers.size(), 1u);
            const fs::path path = dir / ("labels" + std::to_string(n++) + ".nrrd");
            interop::writeLabelFile(labels, interop::LabelFormat::Nrrd, path);
            visitLabels(labels.layers[0], [&](const auto& v) {
                expectItkReads(path, Io::Nrrd, v, kTextTol,
                               "label nrrd " +
                                   std::string(voxelTypeName(voxelTypeOf(labels.layers[0]))) + " " +
                                   frame.name);
            });
        }
    }
}

// The first layer of a .seg.nrrd as ITK sees it: a scalar 3-D image for one layer; for several,
// ITK takes the leading "list" axis as the pixel's components (a 3-D image of vectors) or, if it
// took it for a domain axis, a 4-D image.
template <typename T>
void expectItkReadsSegNrrd(const fs::path& path, const interop::LabelLayers& labels,
                           const std::string& what) {
    const size_t layers = labels.layers.size();
    auto info = itk::NrrdImageIO::New();
    info->SetFileName(path.string());
    ASSERT_NO_THROW(info->ReadImageInformation()) << what;
    // ITK keeps the segmentation header's key/value pairs in its dictionary.
    for (size_t i = 0; i < labels.segments.size(); ++i) {
        const std::string key = "Segment" + std::to_string(i) + "_";
        std::string name, label, layer;
        EXPECT_TRUE(itk::ExposeMetaData(info->GetMetaDataDictionary(), key + "Name", name)) << what;
        EXPECT_TRUE(itk::ExposeMetaData(info->GetMetaDataDictionary(), key + "LabelValue", label))
            << what;
        EXPECT_TRUE(itk::ExposeMetaData(info->GetMetaDataDictionary(), key + "Layer", layer))
            << what;
        EXPECT_EQ(name, labels.segments[i].name) << what;
        EXPECT_EQ(label, std::to_string(labels.segments[i].label)) << what;
        EXPECT_EQ(layer, std::to_string(labels.segments[i].layer)) << what;
    }
    const Volume<T>& first = std::get<Volume<T>>(labels.layers[0]);
    if (layers == 1) {
        EXPECT_EQ(info->GetNumberOfComponents(), 1u) << what;
        expectItkReads(path, Io::Nrrd, first, kTextTol, what);
        return;
    }
    if (info->GetNumberOfDimensions() == 3) {
        EXPECT_EQ(info->GetNumberOfComponents(), layers) << what;
        const auto r = itkRead<itk::VectorImage<T, 3>>(path, Io::Nrrd);
        ASSERT_TRUE(r.error.empty()) << what << ": " << r.error;
        EXPECT_EQ(r.io->GetComponentType(), expectedComponent<T>()) << what;
        ASSERT_EQ(r.image->GetNumberOfComponentsPerPixel(), layers) << what;
        const auto size = r.image->GetLargestPossibleRegion().GetSize();
        ASSERT_EQ((Dims{int64_t(size[0]), int64_t(size[1]), int64_t(size[2])}), first.dims());
        expectSameGeometry(geometryOfItk(r.image.GetPointer()), first.geometry(), kTextTol, what);
        for (size_t l = 0; l < layers; ++l) {
            const Volume<T>& layer = std::get<Volume<T>>(labels.layers[l]);
            std::vector<T> component(size_t(layer.size()));
            for (size_t i = 0; i < component.size(); ++i)
                component[i] = r.image->GetBufferPointer()[i * layers + l];
            std::string firstDiff;
            EXPECT_EQ(voxelDifferences(layer, component.data(), firstDiff), 0)
                << what << ": layer " << l << ": " << firstDiff;
        }
        return;
    }
    ASSERT_EQ(info->GetNumberOfDimensions(), 4u) << what;
    const auto r = itkRead<itk::Image<T, 4>>(path, Io::Nrrd);
    ASSERT_TRUE(r.error.empty()) << what << ": " << r.error;
    const auto size = r.image->GetLargestPossibleRegion().GetSize();
    ASSERT_EQ(size[0], layers) << what;
    for (unsigned a = 0; a < 3; ++a) {
        EXPECT_EQ(int64_t(size[a + 1]), first.dim(int(a))) << what;
        EXPECT_NEAR(r.image->GetSpacing()[a + 1], first.geometry().spacing[int(a)], 1e-9) << what;
        EXPECT_NEAR(r.image->GetOrigin()[a + 1], first.geometry().origin[int(a)], 1e-9) << what;
    }
    std::vector<T> layer0(size_t(first.size()));
    for (size_t i = 0; i < layer0.size(); ++i) layer0[i] = r.image->GetBufferPointer()[i * layers];
    std::string firstDiff;
    EXPECT_EQ(voxelDifferences(first, layer0.data(), firstDiff), 0) << what << ": " << firstDiff;
}

TEST(ItkReadsOurFiles, SegNrrdFirstLayer) {
    TempDir dir;
    int n = 0;
    for (const Frame& frame : frames()) {
        const std::vector<Mask> masks = labelMasks(frame.geometry);
        const interop::LabelLayers oneLayer = packMasks(masks, {0, 1}, false);
        const interop::LabelLayers twoLayers = packMasks(masks, {0, 1, 2}, false);
        ASSERT_EQ(oneLayer.layers.size(), 1u);
        ASSERT_EQ(twoLayers.layers.size(), 2u);
        for (const interop::LabelLayers* labels : {&oneLayer, &twoLayers}) {
            const fs::path path = dir / ("s" + std::to_string(n++) + ".seg.nrrd");
            interop::writeLabelFile(*labels, interop::LabelFormat::SegNrrd, path);
            expectItkReadsSegNrrd<uint8_t>(
                path, *labels,
                "seg.nrrd, " + std::to_string(labels->layers.size()) + " layer(s), " + frame.name);
        }
        const interop::LabelLayers wide = wideLabels(frame.geometry);
        const fs::path path = dir / ("s" + std::to_string(n++) + ".seg.nrrd");
        interop::writeLabelFile(wide, interop::LabelFormat::SegNrrd, path);
        expectItkReadsSegNrrd<uint16_t>(path, wide, "seg.nrrd uint16, " + frame.name);
    }
}

// Our NIfTI label volume, written from LPS world geometry as RAS, comes out in ITK's LPS as that
// geometry: the file as written (qform and sform, both code 1), and copies that keep only the
// qform or only the sform, so that each transform is checked on its own. Also the same writer
// given a .nii.gz name (export takes --out as given): it writes an uncompressed file under that
// name, which ITK's zlib reads through. ITK 5.2 refuses a file with only an sform when the
// origin is about 10 m from 0 (its own files too: IsAffine inverts the 4x4 sform in single
// precision, and the check fails; "ITK only supports orthonormal direction cosines"), so the
// sform-only copies are checked on the frames with the origin divided by 10 (still ~1 m off).
TEST(ItkReadsOurFiles, NiftiLabelsInLps) {
    TempDir dir;
    int n = 0;
    for (const Frame& base : frames())
        for (const double originScale : {1.0, 0.1}) {
            Frame frame = base;
            frame.geometry.origin *= originScale;
            if (originScale != 1.0) frame.name += ", origin / 10";
            const std::vector<Mask> masks = labelMasks(frame.geometry);
            for (const interop::LabelLayers& labels :
                 {packMasks(masks, {0, 1}, true), wideLabels(frame.geometry)})
                for (const char* ext : {".nii", ".nii.gz"}) {
                    const fs::path path = dir / ("labels" + std::to_string(n++) + ext);
                    interop::writeLabelFile(labels, interop::LabelFormat::Nifti, path);
                    const std::string what =
                        "nifti " + std::string(voxelTypeName(voxelTypeOf(labels.layers[0]))) + " " +
                        ext + " " + frame.name;
                    std::vector<fs::path> paths = {path};
                    if (std::string(ext) == ".nii") {
                        paths.push_back(withOneTransform(path, Keep::QformOnly, what));
                        if (originScale != 1.0)
                            paths.push_back(withOneTransform(path, Keep::SformOnly, what));
                    }
                    for (const fs::path& p : paths)
                        visitLabels(labels.layers[0], [&](const auto& v) {
                            expectItkReads(p, Io::Nifti, v, kFloat32Tol,
                                           what + " (" + p.filename().string() + ")");
                        });
                }
        }
}

// The phantom's labels.nrrd (what `cryoatlas phantom OUT` writes), on a small grid.
TEST(ItkReadsOurFiles, PhantomLabels) {
    TempDir dir;
    ingest::PhantomOptions options;
    options.size = {24, 20, 12};
    options.supersample = 1;
    const ingest::Phantom phantom = ingest::makePhantom(options);
    ingest::writePhantom(phantom, dir.path());
    expectItkReads(dir / "labels.nrrd", Io::Nrrd, phantom.labels, kTextTol, "phantom labels");
}

// The project writes no MetaImage: writeLabelFile refuses it (documented: read only).
TEST(ItkReadsOurFiles, ThereIsNoMetaImageWriter) {
    TempDir dir;
    const std::vector<Mask> masks = labelMasks(frames()[0].geometry);
    EXPECT_THROW(interop::writeLabelFile(packMasks(masks, {0}, true),
                                         interop::LabelFormat::MetaImage, dir / "labels.mha"),
                 UsageError);
}

// ============================================================================================
// We read what ITK writes
// ============================================================================================

struct ItkFile {
    Io io;
    std::string ext;
    bool compress;
};

const std::vector<ItkFile>& itkFiles() {
    static const std::vector<ItkFile> files = {
        {Io::Nrrd, ".nrrd", false}, {Io::Nrrd, ".nrrd", true},  {Io::Nrrd, ".nhdr", false},
        {Io::Nrrd, ".nhdr", true},  {Io::Nifti, ".nii", false}, {Io::Nifti, ".nii.gz", true},
        {Io::Meta, ".mha", false},  {Io::Meta, ".mha", true},   {Io::Meta, ".mhd", false},
        {Io::Meta, ".mhd", true},
    };
    return files;
}

std::string describe(const ItkFile& f) {
    return std::string(f.io == Io::Nrrd    ? "ITK NRRD "
                       : f.io == Io::Nifti ? "ITK NIfTI "
                                           : "ITK MetaImage ") +
           f.ext + (f.compress ? " compressed" : "");
}

TEST(OursReadsItkFiles, EveryTypeFormatAndFrame) {
    TempDir dir;
    uint64_t seed = 100;
    int n = 0;
    for (const ItkFile& file : itkFiles())
        for (const Frame& frame : frames())
            forEachType([&](auto tag) {
                using T = decltype(tag);
                const std::string what = describe(file) + " " + typeName<T>() + " " + frame.name;
                const Volume<T> v = randomVolume<T>(frame.geometry, seed++);
                const fs::path path = dir / ("itk" + std::to_string(n++) + file.ext);
                const std::string error = itkWrite(v, path, file.io, file.compress);
                ASSERT_TRUE(error.empty()) << what << ": ITK cannot write it: " << error;
                AnyVolume got;
                const std::string readErr = readError([&] { got = ingest::readVolumeFile(path); });
                ASSERT_TRUE(readErr.empty()) << what << ": " << readErr;
                // readVolumeFile keeps a NIfTI file's RAS frame; ITK's geometry is LPS.
                const bool ras = file.io == Io::Nifti;
                expectSameVolume(got, v, ras ? flipRasLps(v.geometry()) : v.geometry(),
                                 ras ? kFloat32Tol : kTextTol, what);
            });
}

TEST(OursReadsItkFiles, IntegerLabelVolumesInLps) {
    TempDir dir;
    uint64_t seed = 500;
    int n = 0;
    for (const ItkFile& file : itkFiles())
        for (const Frame& frame : frames()) {
            auto check = [&](auto tag) {
                using T = decltype(tag);
                const std::string what =
                    "labels " + describe(file) + " " + typeName<T>() + " " + frame.name;
                const Volume<T> v = labelVolume<T>(frame.geometry, seed++);
                const fs::path path = dir / ("itk" + std::to_string(n++) + file.ext);
                const std::string error = itkWrite(v, path, file.io, file.compress);
                ASSERT_TRUE(error.empty()) << what << ": ITK cannot write it: " << error;
                interop::LabelFile got;
                const std::string readErr = readError([&] { got = interop::readLabelFile(path); });
                ASSERT_TRUE(readErr.empty()) << what << ": " << readErr;
                ASSERT_EQ(got.layers.size(), 1u) << what;
                EXPECT_EQ(got.fromRas, file.io == Io::Nifti) << what;
                expectSameVolume(got.layers[0], v, v.geometry(),
                                 file.io == Io::Nifti ? kFloat32Tol : kTextTol, what);
                std::set<int64_t> values(v.data(), v.data() + v.size());
                values.erase(0);
                std::set<int64_t> labels;
                for (const interop::Segment& s : got.segments) {
                    EXPECT_EQ(s.layer, 0) << what;
                    labels.insert(s.label);
                }
                EXPECT_EQ(labels, values) << what;
            };
            check(uint8_t{});
            check(uint16_t{});
        }
}

// ITK's NIfTI files carry the geometry twice (qform and sform, both code 1); ours prefers the
// sform, so each is also read alone from a copy with the other's code set to 0.
TEST(OursReadsItkFiles, NiftiQformAndSformAlone) {
    TempDir dir;
    uint64_t seed = 900;
    int n = 0;
    for (const Frame& frame : frames())
        forEachType([&](auto tag) {
            using T = decltype(tag);
            const std::string what = std::string("ITK NIfTI ") + typeName<T>() + " " + frame.name;
            const Volume<T> v = randomVolume<T>(frame.geometry, seed++);
            const fs::path path = dir / ("itk" + std::to_string(n++) + ".nii");
            const std::string error = itkWrite(v, path, Io::Nifti, false);
            ASSERT_TRUE(error.empty()) << what << ": ITK cannot write it: " << error;
            for (const Keep keep : {Keep::QformOnly, Keep::SformOnly}) {
                const fs::path one = withOneTransform(path, keep, what);
                const std::string w =
                    what + (keep == Keep::QformOnly ? " (qform only)" : " (sform only)");
                AnyVolume got;
                const std::string readErr = readError([&] { got = ingest::readVolumeFile(one); });
                ASSERT_TRUE(readErr.empty()) << w << ": " << readErr;
                expectSameVolume(got, v, flipRasLps(v.geometry()), kFloat32Tol, w);
            }
        });
}

}  // namespace
