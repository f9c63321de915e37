// The synthetic phantom generator. The body is a list of analytic shapes in world mm (axes LPS:
// +x patient left, +y posterior, +z superior), jittered by the seed; a block rasteriser turns it
// into the colour volume, the labels and the CT, and the description records everything a test
// needs to check a result against the truth. See phantom.h for the colour model.
#include "ingest/phantom.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "ingest/nrrd.h"
#include "ingest/slice_stack.h"
#include "ingest/tissue_colours.h"

namespace cryoatlas::ingest {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Field of view (mm) and the CT: its scanner frame maps to RGB world by
// rgbWorld = diag(s, s, 1) ctScanner + t, the translation-scale model (as the Visible Human CT).
const glm::dvec3 kFovMm(160.0, 160.0, 120.0);
constexpr double kCtScale = 1.04;
const glm::dvec3 kCtTranslationMm(2.5, -3.5, 4.0);
const glm::dvec3 kCtFovMm(144.0, 144.0, 105.0);    // in CT scanner mm
const glm::dvec3 kCtSpacingFactor(1.2, 1.2, 1.6);  // CT spacing / RGB spacing
constexpr double kCtNoiseHu = 8.0;
constexpr double kSkinThicknessMm = 2.5;
constexpr double kMuscleGapMm = 2.0;     // between the two back muscles, bridged
constexpr double kBridgeRadiusMm = 1.0;  // cross-section radius of the bridge
constexpr int kBlock = 8;                // rasteriser block edge, voxels

// Counter-based random numbers: SplitMix64's finaliser applied to key + counter * golden, with
// one key per (seed, stream). Any voxel's numbers are computable on their own, in any order.
enum Stream : uint64_t { kStreamJitter = 1, kStreamColour = 2, kStreamCt = 3, kStreamSlabs = 4 };
constexpr uint64_t kGolden = 0x9e3779b97f4a7c15ULL;

inline uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

inline uint64_t streamKey(uint64_t seed, Stream stream) {
    return mix64(mix64(seed) ^ (uint64_t(stream) * 0xd1b54a32d192ed03ULL));
}

inline uint64_t draw(uint64_t key, uint64_t counter) { return mix64(key + counter * kGolden); }

// Uniform in (0, 1) from 32 bits.
inline double unit32(uint32_t bits) { return (double(bits) + 0.5) * (1.0 / 4294967296.0); }

// Standard normal by Acklam's rational approximation of the inverse normal CDF (relative error
// < 1.2e-9): pure arithmetic, so no state and no dependence on evaluation order.
inline double inverseNormal(double p) {
    static constexpr double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                    -2.759285104469687e+02, 1.383577518672690e+02,
                                    -3.066479806614716e+01, 2.506628277459239e+00};
    static constexpr double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                    -1.556989798598866e+02, 6.680131188771972e+01,
                                    -1.328068155288572e+01};
    static constexpr double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                    -2.400758277161838e+00, -2.549732539343734e+00,
                                    4.374664141464968e+00,  2.938163982698783e+00};
    static constexpr double d[4] = {7.784695709041462e-03, 3.224671290700398e-01,
                                    2.445134137142996e+00, 3.754408661907416e+00};
    constexpr double low = 0.02425;
    if (p < low) {
        const double q = std::sqrt(-2.0 * std::log(p));
        return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
               ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    }
    if (p > 1.0 - low) {
        const double q = std::sqrt(-2.0 * std::log(1.0 - p));
        return -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
               ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    }
    const double q = p - 0.5, r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

// The hot path reads the inverse CDF from a table of 4096 bins with linear interpolation
// (error < 1e-4 where used) and keeps the rational approximation for the outer 32 bins on each
// side (|z| > 2.4), which the table would resolve poorly. Four times faster, same determinism.
class NormalTable {
public:
    static constexpr int kBits = 12, kBins = 1 << kBits, kEdge = 32;
    NormalTable() {
        for (int i = 1; i < kBins; ++i) mV[i] = inverseNormal(double(i) / kBins);
    }
    double operator()(uint32_t bits) const {
        const uint32_t i = bits >> (32 - kBits);
        if (i < uint32_t(kEdge) || i >= uint32_t(kBins - kEdge)) return inverseNormal(unit32(bits));
        const double f =
            (double(bits & ((1u << (32 - kBits)) - 1)) + 0.5) * (1.0 / (1u << (32 - kBits)));
        return mV[i] + f * (mV[i + 1] - mV[i]);
    }
    static const NormalTable& get() {
        static const NormalTable table;
        return table;
    }

private:
    double mV[kBins + 1] = {};
};

inline void normalPair(const NormalTable& table, uint64_t bits, double& n0, double& n1) {
    n0 = table(uint32_t(bits));
    n1 = table(uint32_t(bits >> 32));
}

// Jitter of object parameters: u(k) in [-1, 1], a pure function of (seed, object, k).
struct Jitter {
    uint64_t key;
    int object;
    double u(int k) const {
        return 2.0 * unit32(uint32_t(draw(key, uint64_t(object) * 64 + uint64_t(k)))) - 1.0;
    }
    glm::dvec3 vec(int k, double amplitude) const {
        return amplitude * glm::dvec3(u(k), u(k + 1), u(k + 2));
    }
    glm::dvec3 scale(int k, double relative) const {
        return glm::dvec3(1.0) + relative * glm::dvec3(u(k), u(k + 1), u(k + 2));
    }
};

PhantomObject object(std::string name, std::string tissue, Shape shape, bool thin = false) {
    PhantomObject o;
    o.name = std::move(name);
    o.tissue = std::move(tissue);
    o.shape = std::move(shape);
    o.thin = thin;
    return o;
}

// Geometry of a grid as world = offset + scale * index per axis (both grids are axis-aligned).
struct GridMap {
    Dims dims;
    glm::dvec3 scale;
    glm::dvec3 offset;
    glm::dvec3 at(double x, double y, double z) const {
        return {offset.x + scale.x * x, offset.y + scale.y * y, offset.z + scale.z * z};
    }
};

// Per-label appearance, resolved once outside the hot loops.
struct LabelLook {
    glm::dvec3 mean{0.0};
    glm::dmat3 chol{0.0};  // lower triangular: covariance = chol chol^T
    double hu = 0.0;
};

glm::dmat3 cholesky(const std::array<std::array<double, 3>, 3>& c, std::string_view name) {
    double l[3][3] = {{0}};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j <= i; ++j) {
            double s = c[i][j];
            for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
            if (i == j) {
                if (!(s > 0.0))
                    throw InputError("phantom: covariance of tissue '" + std::string(name) +
                                     "' is not positive definite");
                l[i][i] = std::sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    glm::dmat3 m(0.0);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[j][i] = l[i][j];  // glm: m[col][row]
    return m;
}

std::vector<LabelLook> labelLooks(const std::vector<PhantomObject>& objects) {
    const auto& tissues = phantomTissues();
    std::vector<LabelLook> looks(objects.size() + 1);
    for (size_t l = 0; l <= objects.size(); ++l) {
        const TissueColour& t = tissues[size_t(l == 0 ? 0 : tissueIndex(objects[l - 1].tissue))];
        looks[l].mean = glm::dvec3(t.mean[0], t.mean[1], t.mean[2]);
        looks[l].chol = cholesky(t.covariance, t.name);
        looks[l].hu = t.hu;
    }
    return looks;
}

// The rasteriser. For every voxel of slices [zBegin, zEnd) of the grid it calls either
//   sink.pure(x, y, z, index, label)                       (the whole voxel is one label), or
//   sink.mixed(x, y, z, index, centreLabel, counts, n)     (counts[label] of n sub-points).
// Blocks of kBlock^3 voxels first keep only the objects whose surface may cross them (and the
// topmost object that contains them entirely), then single voxels do the same with the
// remaining ones; only voxels that a surface may cross are supersampled. The ball tests are
// conservative, so the result equals evaluating labelAt at every sub-point, and so does not
// depend on where the blocks fall: a slab of slices gives what the whole grid gives there (index
// is always the voxel's index in the whole grid, which keys its noise).
template <typename Sink>
void rasterise(const std::vector<PhantomObject>& objects, const GridMap& grid, int64_t zBegin,
               int64_t zEnd, int ss, Sink& sink, Progress& progress, const std::string& stage,
               bool threaded) {
    const int64_t nbx = (grid.dims[0] + kBlock - 1) / kBlock;
    const int64_t nby = (grid.dims[1] + kBlock - 1) / kBlock;
    const int64_t nbz = (zEnd - zBegin + kBlock - 1) / kBlock;
    const int64_t blocks = nbx * nby * nbz;
    const int nObjects = int(objects.size());
    const double voxelRadius = 0.5 * glm::length(grid.scale);
    std::vector<double> offsets(static_cast<size_t>(ss));
    for (int k = 0; k < ss; ++k) offsets[size_t(k)] = (k + 0.5) / ss - 0.5;
    const int nSub = ss * ss * ss;
    const bool centreIsSub = ss % 2 == 1;
    const int centreSub = (ss / 2) * (ss * ss + ss + 1);

    progress.begin(stage, blocks, "blocks");
    parallelChunks(
        0, blocks, 16,
        [&](int64_t b0, int64_t b1) {
            std::vector<int> blockCand(static_cast<size_t>(nObjects)), voxelCand(blockCand.size());
            std::vector<uint16_t> counts(static_cast<size_t>(nObjects) + 1);
            std::vector<uint8_t> subLabels(static_cast<size_t>(nSub));
            for (int64_t b = b0; b < b1; ++b) {
                const int64_t bx = b % nbx, by = (b / nbx) % nby, bz = b / (nbx * nby);
                const int64_t x0 = bx * kBlock, y0 = by * kBlock, z0 = zBegin + bz * kBlock;
                const int64_t x1 = std::min(x0 + kBlock, grid.dims[0]);
                const int64_t y1 = std::min(y0 + kBlock, grid.dims[1]);
                const int64_t z1 = std::min(z0 + kBlock, zEnd);
                const glm::dvec3 lo = grid.at(x0 - 0.5, y0 - 0.5, z0 - 0.5);
                const glm::dvec3 hi = grid.at(x1 - 0.5, y1 - 0.5, z1 - 0.5);
                const glm::dvec3 bc = 0.5 * (lo + hi);
                const double br = 0.5 * glm::length(hi - lo);
                int nCand = 0, base = 0;
                for (int i = nObjects - 1; i >= 0; --i) {
                    const BallClass c = classifyBall(objects[size_t(i)].shape, bc, br);
                    if (c == BallClass::Outside) continue;
                    if (c == BallClass::Inside) {
                        base = i + 1;
                        break;
                    }
                    blockCand[size_t(nCand++)] = i;
                }
                for (int64_t z = z0; z < z1; ++z)
                    for (int64_t y = y0; y < y1; ++y) {
                        int64_t index = x0 + grid.dims[0] * (y + grid.dims[1] * z);
                        for (int64_t x = x0; x < x1; ++x, ++index) {
                            if (nCand == 0) {
                                sink.pure(x, y, z, index, base);
                                continue;
                            }
                            const glm::dvec3 p = grid.at(double(x), double(y), double(z));
                            int nv = 0, vbase = base;
                            for (int k = 0; k < nCand; ++k) {
                                const int i = blockCand[size_t(k)];
                                const BallClass c =
                                    classifyBall(objects[size_t(i)].shape, p, voxelRadius);
                                if (c == BallClass::Outside) continue;
                                if (c == BallClass::Inside) {
                                    vbase = i + 1;
                                    break;
                                }
                                voxelCand[size_t(nv++)] = i;
                            }
                            if (nv == 0) {
                                sink.pure(x, y, z, index, vbase);
                                continue;
                            }
                            const auto labelOf = [&](const glm::dvec3& q) {
                                for (int k = 0; k < nv; ++k) {
                                    const int i = voxelCand[size_t(k)];
                                    if (contains(objects[size_t(i)].shape, q)) return i + 1;
                                }
                                return vbase;
                            };
                            std::fill(counts.begin(), counts.end(), uint16_t(0));
                            int s = 0;
                            for (int kz = 0; kz < ss; ++kz)
                                for (int ky = 0; ky < ss; ++ky)
                                    for (int kx = 0; kx < ss; ++kx, ++s) {
                                        const int l =
                                            labelOf(grid.at(double(x) + offsets[size_t(kx)],
                                                            double(y) + offsets[size_t(ky)],
                                                            double(z) + offsets[size_t(kz)]));
                                        subLabels[size_t(s)] = uint8_t(l);
                                        ++counts[size_t(l)];
                                    }
                            const int centre =
                                centreIsSub ? subLabels[size_t(centreSub)] : labelOf(p);
                            sink.mixed(x, y, z, index, centre, counts.data(), nSub);
                        }
                    }
            }
            progress.advance(b1 - b0);
        },
        threaded);
    progress.end();
}

// Round half up to 0..255 (clamped first, so truncation is floor).
inline uint8_t toByte(double v) {
    const double c = v < 0.0 ? 0.0 : (v > 255.0 ? 255.0 : v);
    return uint8_t(int(c + 0.5));
}

// mean + L t for a lower-triangular L (glm: L[col][row]).
inline glm::dvec3 affineColour(const glm::dvec3& mean, const glm::dmat3& L, const glm::dvec3& t) {
    return {mean.x + L[0][0] * t.x, mean.y + L[0][1] * t.x + L[1][1] * t.y,
            mean.z + L[0][2] * t.x + L[1][2] * t.y + L[2][2] * t.z};
}

struct ColourSink {
    const std::vector<LabelLook>& looks;
    const std::vector<double>& gains;  // per slice
    uint64_t key;
    double sensor;
    Rgb8* rgb;        // voxels from index `first` on
    uint8_t* labels;  // the same
    int64_t first = 0;
    const NormalTable& normals = NormalTable::get();

    void noise(int64_t index, glm::dvec3& t, glm::dvec3& n) const {
        const uint64_t c = uint64_t(index) * 3;
        normalPair(normals, draw(key, c), t.x, t.y);
        normalPair(normals, draw(key, c + 1), t.z, n.x);
        normalPair(normals, draw(key, c + 2), n.y, n.z);
    }
    void store(int64_t z, int64_t index, const glm::dvec3& colour, const glm::dvec3& n) const {
        const glm::dvec3 v = colour * gains[size_t(z)] + sensor * n;
        rgb[index - first] = Rgb8{toByte(v.x), toByte(v.y), toByte(v.z)};
    }
    void pure(int64_t, int64_t, int64_t z, int64_t index, int label) const {
        glm::dvec3 t, n;
        noise(index, t, n);
        const LabelLook& look = looks[size_t(label)];
        store(z, index, affineColour(look.mean, look.chol, t), n);
        labels[index - first] = uint8_t(label);
    }
    void mixed(int64_t, int64_t, int64_t z, int64_t index, int centre, const uint16_t* counts,
               int n) const {
        glm::dvec3 t, e;
        noise(index, t, e);
        glm::dvec3 colour(0.0);
        for (size_t l = 0; l < looks.size(); ++l)
            if (counts[l])
                colour += (double(counts[l]) / n) * affineColour(looks[l].mean, looks[l].chol, t);
        store(z, index, colour, e);
        labels[index - first] = uint8_t(centre);
    }
};

struct CtSink {
    const std::vector<LabelLook>& looks;
    uint64_t key;
    uint16_t* ct;
    const NormalTable& normals = NormalTable::get();

    void store(int64_t index, double hu) const {
        const double v = hu + kCtNoiseHu * normals(uint32_t(draw(key, uint64_t(index)))) + 1024.0;
        const double c = v < 0.0 ? 0.0 : (v > 65535.0 ? 65535.0 : v);
        ct[index] = uint16_t(int(c + 0.5));
    }
    void pure(int64_t, int64_t, int64_t, int64_t index, int label) const {
        store(index, looks[size_t(label)].hu);
    }
    void mixed(int64_t, int64_t, int64_t, int64_t index, int, const uint16_t* counts, int n) const {
        double hu = 0.0;
        for (size_t l = 0; l < looks.size(); ++l)
            if (counts[l]) hu += (double(counts[l]) / n) * looks[l].hu;
        store(index, hu);
    }
};

struct Slab {
    int64_t z0, z1;  // slices [z0, z1)
    double gain;
};

std::vector<Slab> makeSlabs(uint64_t seed, int64_t slices) {
    std::vector<Slab> slabs;
    const uint64_t key = streamKey(seed, kStreamSlabs);
    for (int64_t z = 0, k = 0; z < slices; ++k) {
        const uint64_t bits = draw(key, uint64_t(k));
        const int64_t thickness = 8 + int64_t((bits & 0xffffffffULL) % 17);  // 8..24 slices
        const double gain = 0.94 + 0.12 * unit32(uint32_t(bits >> 32));
        slabs.push_back({z, std::min(z + thickness, slices), gain});
        z += thickness;
    }
    return slabs;
}

void validate(const PhantomOptions& o) {
    for (int a = 0; a < 3; ++a)
        if (o.size[a] < 4 || o.size[a] > 8192)
            throw UsageError("phantom size must be 4..8192 voxels on every axis, got " +
                             formatDims(o.size));
    if (o.supersample < 1 || o.supersample > 8)
        throw UsageError("phantom supersample must be an integer in 1..8, got " +
                         std::to_string(o.supersample));
    if (!std::isfinite(o.sensorNoise) || o.sensorNoise < 0.0 || o.sensorNoise > 64.0)
        throw UsageError("phantom sensor noise must be a sigma in [0, 64] (8-bit units), got " +
                         std::to_string(o.sensorNoise));
}

nlohmann::json vec(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
nlohmann::json dims(const Dims& d) { return nlohmann::json::array({d[0], d[1], d[2]}); }

const PhantomObject& find(const std::vector<PhantomObject>& objects, const std::string& name) {
    for (const auto& o : objects)
        if (o.name == name) return o;
    throw Error("phantom: internal: no object '" + name + "'");
}

}  // namespace

glm::dvec3 phantomFovMm() { return kFovMm; }

std::vector<PhantomObject> phantomObjects(uint64_t seed) {
    const uint64_t key = streamKey(seed, kStreamJitter);
    const auto jitter = [&](int object) { return Jitter{key, object}; };
    std::vector<PhantomObject> out;

    // Body: skin shell 2.5 mm thick over the fat, which fills the rest of the body.
    {
        const Jitter j = jitter(0);
        const glm::dvec3 c = j.vec(0, 0.5);
        const glm::dvec3 outer = glm::dvec3(76.0, 56.0, 57.5) * j.scale(3, 0.01);
        const glm::dvec3 inner = outer - kSkinThicknessMm;
        out.push_back(object("skin", "skin",
                             makeShell(makeEllipsoid(c, outer), makeEllipsoid(c, inner)), true));
        out.push_back(object("fat", "fat", makeEllipsoid(c, inner)));
    }
    // Vertebral body: a rounded-box superellipsoid of cortical bone around cancellous bone.
    {
        const Jitter j = jitter(1);
        const glm::dvec3 c = glm::dvec3(0.0, 22.0, 0.0) + j.vec(0, 1.0);
        const glm::dvec3 r = glm::dvec3(16.0, 12.0, 15.0) * j.scale(3, 0.03);
        const glm::dmat3 rot = rotationFromEulerDeg(0.0, 0.0, 3.0 * j.u(6));
        const double e1 = 0.5 + 0.05 * j.u(7), e2 = 0.8 + 0.05 * j.u(8);
        out.push_back(object("vertebra", "bone", makeSuperellipsoid(c, r, e1, e2, rot)));
        out.push_back(
            object("vertebra_marrow", "marrow", makeSuperellipsoid(c, r - 5.0, e1, e2, rot)));
    }
    // Back muscles: two ellipsoids of the same tissue, 2 mm apart behind the vertebra, joined by
    // a thin bridge (painted first, so the muscles own the overlap). Colour alone sees one
    // object; an opening of radius 1-2 voxels and connected components see two.
    {
        const Jitter j = jitter(2);
        const double midX = 0.5 * j.u(0);
        const double cy = 42.0 + j.u(1), cz = j.u(2);
        const glm::dvec3 r = glm::dvec3(12.0, 6.0, 26.0) * j.scale(3, 0.03);
        const double half = 0.5 * kMuscleGapMm;
        out.push_back(
            object("muscle_bridge", "muscle",
                   makeEllipsoid(glm::dvec3(midX, cy, cz),
                                 glm::dvec3(half + 1.5, kBridgeRadiusMm, kBridgeRadiusMm)),
                   true));
        out.push_back(object("muscle_back_left", "muscle",
                             makeEllipsoid(glm::dvec3(midX + half + r.x, cy, cz), r)));
        out.push_back(object("muscle_back_right", "muscle",
                             makeEllipsoid(glm::dvec3(midX - half - r.x, cy, cz), r)));
    }
    // Aorta: a tube along a sagittal arc in front of the vertebra, bowing anteriorly.
    {
        const Jitter j = jitter(3);
        const double major = 102.0 * (1.0 + 0.02 * j.u(0));
        const double minor = 6.5 * (1.0 + 0.03 * j.u(1));
        const glm::dvec3 c(8.0 + j.u(2), major - 2.0 + j.u(3), j.u(4));
        // Local x points anterior (-y), local y superior (+z): columns (ex, ey, ex x ey).
        glm::dmat3 rot(0.0);
        rot[0] = glm::dvec3(0.0, -1.0, 0.0);
        rot[1] = glm::dvec3(0.0, 0.0, 1.0);
        rot[2] = glm::cross(rot[0], rot[1]);
        out.push_back(object("aorta", "blood",
                             makeTorusSegment(c, rot, major, minor, -24.0 * kDeg, 48.0 * kDeg)));
    }
    // Heart: myocardium around one blood-filled chamber.
    {
        const Jitter j = jitter(4);
        const glm::dvec3 c = glm::dvec3(10.0, -26.0, 22.0) + j.vec(0, 1.0);
        const glm::dvec3 r = glm::dvec3(20.0, 14.0, 17.0) * j.scale(3, 0.03);
        const glm::dmat3 rot = rotationFromEulerDeg(0.0, 10.0 + 3.0 * j.u(6), 20.0 + 3.0 * j.u(7));
        out.push_back(object("heart", "myocardium", makeEllipsoid(c, r, rot)));
        out.push_back(object(
            "heart_ventricle", "blood",
            makeEllipsoid(c + rot * glm::dvec3(3.0, -1.0, 1.0), glm::dvec3(9.0, 7.0, 9.0), rot)));
    }
    // Liver.
    {
        const Jitter j = jitter(5);
        const glm::dvec3 c = glm::dvec3(-30.0, -12.0, -22.0) + j.vec(0, 1.0);
        const glm::dvec3 r = glm::dvec3(26.0, 20.0, 18.0) * j.scale(3, 0.03);
        const glm::dmat3 rot = rotationFromEulerDeg(0.0, 10.0 + 3.0 * j.u(6), 3.0 * j.u(7));
        out.push_back(object("liver", "liver", makeEllipsoid(c, r, rot)));
    }
    // Stomach: a hollow organ, wall 5 mm thick, filled with its contents (a camera can fly in).
    {
        const Jitter j = jitter(6);
        const glm::dvec3 c = glm::dvec3(22.0, -26.0, -18.0) + j.vec(0, 1.0);
        const glm::dvec3 r = glm::dvec3(16.0, 12.0, 14.0) * j.scale(3, 0.03);
        const glm::dmat3 rot = rotationFromEulerDeg(0.0, 0.0, -15.0 + 3.0 * j.u(6));
        out.push_back(object("stomach", "stomach_wall", makeEllipsoid(c, r, rot)));
        out.push_back(
            object("stomach_contents", "stomach_contents", makeEllipsoid(c, r - 5.0, rot)));
    }
    // Kidneys: cortex ellipsoids; only the left one has a medulla, which also makes a left-right
    // flip of the data visible.
    for (int side = 0; side < 2; ++side) {
        const Jitter j = jitter(7 + side);
        const double sx = side == 0 ? 1.0 : -1.0;
        const glm::dvec3 c = glm::dvec3(43.0 * sx, 19.0, -15.0) + j.vec(0, 1.0);
        const glm::dvec3 r = glm::dvec3(11.0, 8.5, 17.0) * j.scale(3, 0.03);
        const glm::dmat3 rot = rotationFromEulerDeg(0.0, 0.0, sx * (-25.0 + 3.0 * j.u(6)));
        const std::string name = side == 0 ? "kidney_left" : "kidney_right";
        out.push_back(object(name, "kidney_cortex", makeEllipsoid(c, r, rot)));
        if (side == 0)
            out.push_back(object("kidney_left_medulla", "kidney_medulla",
                                 makeEllipsoid(c, glm::dvec3(5.5, 3.5, 11.0), rot)));
    }
    for (size_t i = 0; i < out.size(); ++i) out[i].label = int(i + 1);
    return out;
}

nlohmann::json landmarksToJson(const LandmarkSet& set) {
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& p : set.pairs)
        pairs.push_back({{"name", p.name}, {"moving", vec(p.moving)}, {"fixed", vec(p.fixed)}});
    return {{"units", set.units == LandmarkUnits::Voxel ? "voxel" : "mm"}, {"pairs", pairs}};
}

// The colour volume's generator: what makePhantom paints into rgb and labels, for any range of
// slices (PhantomColourReader paints slab after slab with it).
struct PhantomColourModel {
    explicit PhantomColourModel(const PhantomOptions& o) : options(o) {
        validate(o);
        objects = phantomObjects(o.seed);
        looks = labelLooks(objects);
        // RGB grid: voxel centres span the field of view, centred on the world origin.
        for (int a = 0; a < 3; ++a) {
            geometry.spacing[a] = kFovMm[a] / double(o.size[a]);
            geometry.origin[a] = -0.5 * kFovMm[a] + 0.5 * geometry.spacing[a];
        }
        gains.assign(size_t(o.size[2]), 1.0);
        if (o.slabArtefacts) {
            slabs = makeSlabs(o.seed, o.size[2]);
            for (const Slab& s : slabs)
                for (int64_t z = s.z0; z < s.z1; ++z) gains[size_t(z)] = s.gain;
        }
    }
    // Slices [z0, z1) into rgb and labels (each holding those slices only).
    void paint(int64_t z0, int64_t z1, Rgb8* rgb, uint8_t* labels, Progress& progress,
               bool threaded) const {
        const GridMap map{options.size, geometry.spacing, geometry.origin};
        ColourSink sink{looks, gains, streamKey(options.seed, kStreamColour), options.sensorNoise,
                        rgb,   labels, z0 * options.size[0] * options.size[1]};
        rasterise(objects, map, z0, z1, options.supersample, sink, progress, "phantom colour",
                  threaded);
    }

    PhantomOptions options;
    std::vector<PhantomObject> objects;
    std::vector<LabelLook> looks;
    Geometry geometry;
    std::vector<Slab> slabs;
    std::vector<double> gains;  // per slice
};

PhantomColourReader::PhantomColourReader(const PhantomOptions& options, LabelSink labels)
    : mModel(std::make_unique<PhantomColourModel>(options)), mLabels(std::move(labels)) {}

PhantomColourReader::~PhantomColourReader() = default;

const Dims& PhantomColourReader::dims() const { return mModel->options.size; }

Geometry PhantomColourReader::geometry() const { return mModel->geometry; }

void PhantomColourReader::read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) {
    requireSlabFits(*this, z0, slab, "the phantom");
    auto* rgb = &std::get<Volume<Rgb8>>(slab);
    // Slabs are read one at a time: one label buffer serves them all.
    if (mLabelBuffer.dims() != rgb->dims()) mLabelBuffer = Volume<uint8_t>::uninitialised(rgb->dims());
    mModel->paint(z0, z0 + rgb->dim(2), rgb->data(), mLabelBuffer.data(), Progress::none(),
                  threaded);
    if (mLabels) mLabels(z0, mLabelBuffer);
    progress.advance(rgb->dim(2));
}

Phantom makePhantom(const PhantomOptions& options, Progress& progress, bool threaded) {
    const PhantomColourModel model(options);
    const std::vector<PhantomObject>& objects = model.objects;
    const std::vector<LabelLook>& looks = model.looks;
    const std::vector<Slab>& slabs = model.slabs;
    const Geometry& rgbGeom = model.geometry;

    // CT grid, in its scanner frame, centred on the scanner origin.
    Geometry ctGeom;
    Dims ctDims{};
    for (int a = 0; a < 3; ++a) {
        ctGeom.spacing[a] = rgbGeom.spacing[a] * kCtSpacingFactor[a];
        ctDims[a] = std::max<int64_t>(2, int64_t(std::llround(kCtFovMm[a] / ctGeom.spacing[a])));
        ctGeom.origin[a] = -0.5 * double(ctDims[a] - 1) * ctGeom.spacing[a];
    }
    const glm::dvec3 ctScale(kCtScale, kCtScale, 1.0);

    Phantom ph;
    ph.rgb = Volume<Rgb8>::uninitialised(options.size, rgbGeom);
    ph.labels = Volume<uint8_t>::uninitialised(options.size, rgbGeom);
    ph.ct = Volume<uint16_t>::uninitialised(ctDims, ctGeom);
    model.paint(0, options.size[2], ph.rgb.data(), ph.labels.data(), progress, threaded);

    // CT voxels in RGB world: S (origin + spacing i) + t, an axis-aligned map again.
    const GridMap ctMap{ctDims, ctScale * ctGeom.spacing,
                        ctScale * ctGeom.origin + kCtTranslationMm};
    CtSink ctSink{looks, streamKey(options.seed, kStreamCt), ph.ct.data()};
    rasterise(objects, ctMap, 0, ctDims[2], options.supersample, ctSink, progress, "phantom ct",
              threaded);

    // Landmarks at well-defined points, exact in both voxel frames.
    const auto rgbIndex = [&](const glm::dvec3& p) {
        return (p - rgbGeom.origin) / rgbGeom.spacing;
    };
    const auto ctIndex = [&](const glm::dvec3& p) {
        return ((p - kCtTranslationMm) / ctScale - ctGeom.origin) / ctGeom.spacing;
    };
    const auto& vertebra = find(objects, "vertebra").shape;
    const auto& heart = find(objects, "heart").shape;
    const auto& aorta = find(objects, "aorta").shape;
    const auto& kidneyL = find(objects, "kidney_left").shape;
    const auto& kidneyR = find(objects, "kidney_right").shape;
    const auto pole = [](const Shape& s, int axis, double sign) {
        glm::dvec3 local(0.0);
        local[axis] = sign * s.radii[axis];
        return s.centre + s.rotation * local;
    };
    const auto arcPoint = [&](double angle) {
        return aorta.centre + aorta.rotation * glm::dvec3(aorta.majorRadius * std::cos(angle),
                                                          aorta.majorRadius * std::sin(angle), 0.0);
    };
    const std::vector<std::pair<std::string, glm::dvec3>> points = {
        {"vertebra_centre", vertebra.centre},
        {"vertebra_top", pole(vertebra, 2, 1.0)},
        {"heart_centre", heart.centre},
        {"heart_apex", pole(heart, 0, 1.0)},
        {"liver_centre", find(objects, "liver").shape.centre},
        {"stomach_centre", find(objects, "stomach").shape.centre},
        {"kidney_left_centre", kidneyL.centre},
        {"kidney_right_centre", kidneyR.centre},
        {"kidney_right_lower_pole", pole(kidneyR, 2, -1.0)},
        {"aorta_mid", arcPoint(aorta.angleStart + 0.5 * aorta.angleSpan)},
        {"aorta_upper_end", arcPoint(aorta.angleStart + aorta.angleSpan)},
        {"muscle_bridge_centre", find(objects, "muscle_bridge").shape.centre},
    };
    ph.ctLandmarks.units = LandmarkUnits::Voxel;
    for (const auto& [name, p] : points)
        ph.ctLandmarks.pairs.push_back(LandmarkPair{name, ctIndex(p), rgbIndex(p)});

    // The description (phantom.json).
    nlohmann::json tissues = nlohmann::json::object();
    for (const auto& t : phantomTissues()) {
        nlohmann::json cov = nlohmann::json::array();
        for (const auto& row : t.covariance) cov.push_back({row[0], row[1], row[2]});
        tissues[std::string(t.name)] = {{"mean", {t.mean[0], t.mean[1], t.mean[2]}},
                                        {"covariance", cov},
                                        {"hu", t.hu},
                                        {"source", std::string(t.source)}};
    }
    nlohmann::json objs = nlohmann::json::array();
    for (const auto& o : objects) objs.push_back(objectToJson(o));
    nlohmann::json slabJson = nlohmann::json::array();
    for (const Slab& s : slabs) slabJson.push_back({{"z0", s.z0}, {"z1", s.z1}, {"gain", s.gain}});
    const glm::dvec3& t = kCtTranslationMm;
    const nlohmann::json transform = {{kCtScale, 0.0, 0.0, t.x},
                                      {0.0, kCtScale, 0.0, t.y},
                                      {0.0, 0.0, 1.0, t.z},
                                      {0.0, 0.0, 0.0, 1.0}};
    ph.description = {
        {"format", "cryoatlas-phantom-1"},
        {"seed", options.seed},
        {"options",
         {{"size", dims(options.size)},
          {"supersample", options.supersample},
          {"sensorNoise", options.sensorNoise},
          {"slabArtefacts", options.slabArtefacts}}},
        {"units", "mm"},
        {"axes", "world = RGB scanner frame; +x patient left, +y posterior, +z superior"},
        {"fovMm", vec(kFovMm)},
        {"rgb",
         {{"dims", dims(options.size)},
          {"spacing", vec(rgbGeom.spacing)},
          {"origin", vec(rgbGeom.origin)},
          {"voxelCentre", "origin + spacing * index"}}},
        {"ct",
         {{"dims", dims(ctDims)},
          {"spacing", vec(ctGeom.spacing)},
          {"origin", vec(ctGeom.origin)},
          {"rgbWorldFromCtScanner", transform},
          {"model", "translation-scale"},
          {"scale", kCtScale},
          {"translation", vec(t)},
          {"noiseHu", kCtNoiseHu},
          {"storedAs", "HU + 1024, uint16"}}},
        {"colourModel",
         {{"formula", "sum_t f_t (mean_t + chol(cov_t) z) * gain(z) + sensorNoise n"},
          {"sensorNoise", options.sensorNoise},
          {"supersample", options.supersample}}},
        {"background", {{"label", 0}, {"tissue", "gel"}}},
        {"tissues", tissues},
        {"objects", objs},
        {"touching",
         nlohmann::json::array(
             {{{"objects", nlohmann::json::array({"muscle_back_left", "muscle_back_right"})},
               {"bridge", "muscle_bridge"},
               {"gapMm", kMuscleGapMm},
               {"bridgeDiameterMm", 2.0 * kBridgeRadiusMm}}})},
        {"slabs", slabJson},
        {"landmarks", "ct_landmarks.json"},
    };
    return ph;
}

void writePhantom(const Phantom& phantom, const std::filesystem::path& dir, Progress& progress,
                  bool threaded) {
    std::error_code ec;
    std::filesystem::create_directories(dir / "rgb", ec);
    if (!ec) std::filesystem::create_directories(dir / "ct", ec);
    if (ec) throw IoError("cannot create phantom directory " + dir.string() + ": " + ec.message());
    // AnyVolume holds volumes by value, so the writers need a copy of each volume.
    writeSliceStack(AnyVolume(phantom.rgb), dir / "rgb", "", 1, progress, threaded);
    writeSliceStack(AnyVolume(phantom.ct), dir / "ct", "", 1, progress, threaded);
    writeNrrd(AnyVolume(phantom.labels), dir / "labels.nrrd", NrrdEncoding::Gzip);
    const auto writeJson = [](const std::filesystem::path& path, const nlohmann::json& j) {
        std::ofstream f(path, std::ios::binary | std::ios::trunc);
        f << j.dump(2) << '\n';
        f.close();
        if (!f) throw IoError("cannot write " + path.string());
    };
    writeJson(dir / "phantom.json", phantom.description);
    writeJson(dir / "ct_landmarks.json", landmarksToJson(phantom.ctLandmarks));
}

}  // namespace cryoatlas::ingest
