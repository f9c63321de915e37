// Tests of the synthetic phantom: determinism (seed, threads), labels against the analytic
// shapes, label volumes against analytic volumes, tissue colour and CT statistics, the touching
// pair that only morphology separates, landmarks and the CT transform, slab artefacts, option
// checking and the files writePhantom leaves. Most tests use small grids; the ground-truth tests
// share one default-size phantom, generated once.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "ingest/nrrd.h"
#include "ingest/phantom.h"
#include "ingest/registration.h"
#include "ingest/slice_stack.h"
#include "ingest/tissue_colours.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename T>
std::string hashOf(const Volume<T>& v) {
    return hashVolume(AnyVolume(v));
}

PhantomOptions smallOptions(uint64_t seed = 1) {
    PhantomOptions o;
    o.seed = seed;
    o.size = {64, 64, 48};
    return o;
}

const Phantom& defaultPhantom() {
    static const Phantom p = makePhantom(PhantomOptions{});
    return p;
}

glm::dvec3 centreOf(const Geometry& g, int64_t x, int64_t y, int64_t z) {
    return g.origin + g.spacing * glm::dvec3(double(x), double(y), double(z));
}

int labelOf(const nlohmann::json& description, const std::string& name) {
    for (const auto& o : description.at("objects"))
        if (o.at("name") == name) return o.at("label").get<int>();
    ADD_FAILURE() << "no object " << name;
    return -1;
}

// Binary mask helpers for the morphology checks; outside the volume counts as background.
using Mask = std::vector<uint8_t>;

// 1-D erosion (min) or dilation (max) along one axis over a window of 2r + 1.
Mask lineFilter(const Mask& a, const Dims& d, int axis, int r, bool erode) {
    Mask b(a.size());
    const int64_t stride[3] = {1, d[0], d[0] * d[1]};
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
                const int64_t c[3] = {x, y, z};
                const int64_t i = x + d[0] * (y + d[1] * z);
                uint8_t v = erode ? 1 : 0;
                for (int k = -r; k <= r; ++k) {
                    const int64_t q = c[axis] + k;
                    const uint8_t s = (q < 0 || q >= d[axis]) ? 0 : a[size_t(i + k * stride[axis])];
                    v = erode ? std::min(v, s) : std::max(v, s);
                }
                b[size_t(i)] = v;
            }
    return b;
}

enum class Element { Box, Cross };  // side 2r + 1 cube, or the three axis segments of length 2r + 1

Mask filter(const Mask& m, const Dims& d, int r, bool erode, Element e) {
    if (e == Element::Box) {
        Mask a = m;
        for (int axis = 0; axis < 3; ++axis) a = lineFilter(a, d, axis, r, erode);
        return a;
    }
    // A union of segments: erosion is the AND of the segment erosions, dilation the OR.
    Mask out = lineFilter(m, d, 0, r, erode);
    for (int axis = 1; axis < 3; ++axis) {
        const Mask a = lineFilter(m, d, axis, r, erode);
        for (size_t i = 0; i < out.size(); ++i) out[i] = erode ? (out[i] & a[i]) : (out[i] | a[i]);
    }
    return out;
}

Mask opening(const Mask& m, const Dims& d, int r, Element e = Element::Box) {
    return filter(filter(m, d, r, true, e), d, r, false, e);
}

// 6-connected components: component id per voxel (0 = background) and sizes.
std::vector<int> components(const Mask& m, const Dims& d, std::vector<int64_t>& sizes) {
    std::vector<int> id(m.size(), 0);
    sizes.assign(1, 0);
    for (size_t start = 0; start < m.size(); ++start) {
        if (!m[start] || id[start]) continue;
        const int c = int(sizes.size());
        sizes.push_back(0);
        std::deque<int64_t> queue{int64_t(start)};
        id[start] = c;
        while (!queue.empty()) {
            const int64_t i = queue.front();
            queue.pop_front();
            ++sizes[size_t(c)];
            const int64_t x = i % d[0], y = (i / d[0]) % d[1], z = i / (d[0] * d[1]);
            const int64_t nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z},
                                      {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
            for (const auto& n : nb) {
                if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= d[0] || n[1] >= d[1] ||
                    n[2] >= d[2])
                    continue;
                const int64_t j = n[0] + d[0] * (n[1] + d[1] * n[2]);
                if (m[size_t(j)] && !id[size_t(j)]) {
                    id[size_t(j)] = c;
                    queue.push_back(j);
                }
            }
        }
    }
    return id;
}

// Voxels whose 3x3x3 neighbourhood has one label: none of their sub-samples can straddle.
Mask deepInterior(const Volume<uint8_t>& labels) {
    const Dims& d = labels.dims();
    Mask deep(size_t(labels.size()), 0);
    for (int64_t z = 1; z + 1 < d[2]; ++z)
        for (int64_t y = 1; y + 1 < d[1]; ++y)
            for (int64_t x = 1; x + 1 < d[0]; ++x) {
                const uint8_t l = labels(x, y, z);
                bool same = true;
                for (int k = -1; k <= 1 && same; ++k)
                    for (int j = -1; j <= 1 && same; ++j)
                        for (int i = -1; i <= 1 && same; ++i)
                            same = labels(x + i, y + j, z + k) == l;
                deep[size_t(labels.index(x, y, z))] = same;
            }
    return deep;
}

TEST(Phantom, SameSeedSameVolumes) {
    const Phantom a = makePhantom(smallOptions(7));
    const Phantom b = makePhantom(smallOptions(7));
    EXPECT_EQ(hashOf(a.rgb), hashOf(b.rgb));
    EXPECT_EQ(hashOf(a.ct), hashOf(b.ct));
    EXPECT_EQ(hashOf(a.labels), hashOf(b.labels));
    EXPECT_EQ(a.description, b.description);
}

TEST(Phantom, DifferentSeedDifferentVolumes) {
    const Phantom a = makePhantom(smallOptions(1));
    const Phantom b = makePhantom(smallOptions(2));
    EXPECT_NE(hashOf(a.rgb), hashOf(b.rgb));
    EXPECT_NE(hashOf(a.ct), hashOf(b.ct));
    EXPECT_NE(hashOf(a.labels), hashOf(b.labels));  // the seed also jitters the geometry
    EXPECT_NE(a.description.at("objects"), b.description.at("objects"));
}

TEST(Phantom, ThreadedEqualsSerial) {
    const PhantomOptions o = smallOptions(3);
    const Phantom serial = makePhantom(o, Progress::none(), false);
    for (int threads : {1, 2, 4}) {
        ThreadLimit limit(threads);
        const Phantom threaded = makePhantom(o, Progress::none(), true);
        EXPECT_EQ(hashOf(serial.rgb), hashOf(threaded.rgb)) << threads;
        EXPECT_EQ(hashOf(serial.ct), hashOf(threaded.ct)) << threads;
        EXPECT_EQ(hashOf(serial.labels), hashOf(threaded.labels)) << threads;
    }
}

TEST(Phantom, LabelsAreLabelAtVoxelCentres) {
    const Phantom p = makePhantom(smallOptions(5));
    // The objects as a benchmark would read them: from the description's text.
    const auto objects = objectsFromJson(nlohmann::json::parse(p.description.dump()));
    const Geometry& g = p.labels.geometry();
    const Dims& d = p.labels.dims();
    int64_t mismatches = 0;
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x)
                mismatches += labelAt(objects, centreOf(g, x, y, z)) != p.labels(x, y, z);
    EXPECT_EQ(mismatches, 0);
}

TEST(Phantom, LabelsDoNotDependOnSupersampling) {
    PhantomOptions o = smallOptions(4);
    const Phantom a = makePhantom(o);
    o.supersample = 1;
    const Phantom b = makePhantom(o);
    o.supersample = 4;  // even: the centre is not a sub-sample
    const Phantom c = makePhantom(o);
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_EQ(a.labels, c.labels);
    EXPECT_NE(hashOf(a.rgb), hashOf(b.rgb));  // partial volume changes boundary colours
}

TEST(Phantom, GeometryAndDescription) {
    const Phantom& p = defaultPhantom();
    const nlohmann::json& j = p.description;
    EXPECT_EQ(j.at("format"), "cryoatlas-phantom-1");
    EXPECT_EQ(j.at("seed"), 1);
    const glm::dvec3 fov = phantomFovMm();
    const Geometry& g = p.rgb.geometry();
    for (int a = 0; a < 3; ++a) {
        EXPECT_DOUBLE_EQ(g.spacing[a], fov[a] / double(p.rgb.dim(a)));
        EXPECT_DOUBLE_EQ(j["rgb"]["spacing"][a].get<double>(), g.spacing[a]);
        EXPECT_DOUBLE_EQ(j["rgb"]["origin"][a].get<double>(), g.origin[a]);
        // Voxel centres span the field of view, centred on the origin.
        EXPECT_NEAR(g.origin[a] - 0.5 * g.spacing[a], -0.5 * fov[a], 1e-12);
    }
    EXPECT_NEAR(g.spacing.x, 0.8333333, 1e-6);
    EXPECT_NEAR(g.spacing.z, 0.9375, 1e-12);
    EXPECT_EQ(p.labels.geometry(), g);
    // CT: another spacing and another extent.
    const Geometry& cg = p.ct.geometry();
    EXPECT_NE(cg.spacing, g.spacing);
    EXPECT_NE(p.ct.dims(), p.rgb.dims());
    EXPECT_EQ(j["ct"]["model"], "translation-scale");
    const auto& m = j["ct"]["rgbWorldFromCtScanner"];
    ASSERT_EQ(m.size(), 4u);
    EXPECT_NE(m[0][0].get<double>(), 1.0);
    EXPECT_EQ(m[0][0].get<double>(), m[1][1].get<double>());
    EXPECT_EQ(m[2][2].get<double>(), 1.0);
    EXPECT_EQ(m[3], nlohmann::json::array({0.0, 0.0, 0.0, 1.0}));
    // Objects: labels 1..N in order, 10 or more, thin ones flagged.
    const auto& objects = j.at("objects");
    EXPECT_GE(objects.size(), 10u);
    EXPECT_LE(objects.size(), 20u);
    std::map<std::string, bool> thin;
    for (size_t i = 0; i < objects.size(); ++i) {
        EXPECT_EQ(objects[i].at("label").get<size_t>(), i + 1);
        thin[objects[i].at("name")] = objects[i].at("thin");
        EXPECT_TRUE(j.at("tissues").contains(objects[i].at("tissue").get<std::string>()));
    }
    EXPECT_TRUE(thin.at("skin"));
    EXPECT_TRUE(thin.at("muscle_bridge"));
    EXPECT_FALSE(thin.at("aorta"));
    std::set<std::string> types;
    for (const auto& o : objects) types.insert(o.at("type"));
    EXPECT_EQ(types,
              (std::set<std::string>{"ellipsoid", "superellipsoid", "torus_segment", "shell"}));
    EXPECT_EQ(j.at("tissues").size(), phantomTissues().size());
}

TEST(Phantom, LabelVolumesMatchAnalyticVolumes) {
    const Phantom& p = defaultPhantom();
    const auto objects = objectsFromJson(p.description);
    const Geometry& g = p.labels.geometry();
    const double voxelVolume = g.spacing.x * g.spacing.y * g.spacing.z;
    const double h = (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0;
    std::vector<int64_t> counts(objects.size() + 1, 0);
    for (int64_t i = 0; i < p.labels.size(); ++i) ++counts[p.labels.data()[i]];

    // Owned volume = the shape minus the objects painted inside it.
    const std::map<std::string, std::string> inner = {{"vertebra", "vertebra_marrow"},
                                                      {"heart", "heart_ventricle"},
                                                      {"stomach", "stomach_contents"},
                                                      {"kidney_left", "kidney_left_medulla"}};
    const auto byName = [&](const std::string& n) -> const PhantomObject& {
        for (const auto& o : objects)
            if (o.name == n) return o;
        throw std::runtime_error("no object " + n);
    };
    // Surface area bound: a convex body's area is at most its bounding box's; exact for tubes.
    const auto area = [&](const Shape& s) {
        if (s.type == ShapeType::TorusSegment)
            return 2 * kPi * s.minorRadius * s.majorRadius * s.angleSpan +
                   4 * kPi * s.minorRadius * s.minorRadius;
        const glm::dvec3 r = s.radii;
        const double box = 8.0 * (r.x * r.y + r.y * r.z + r.z * r.x);
        if (s.type == ShapeType::Shell) {
            const glm::dvec3 q = s.innerRadii;
            return box + 8.0 * (q.x * q.y + q.y * q.z + q.z * q.x);
        }
        return box;
    };
    int checked = 0;
    for (const auto& o : objects) {
        if (o.name == "fat" || o.name == "muscle_bridge") continue;  // owned volume not closed-form
        double expected = shapeVolume(o.shape), surface = area(o.shape);
        if (inner.count(o.name)) {
            const Shape& child = byName(inner.at(o.name)).shape;
            expected -= shapeVolume(child);
            surface += area(child);
        }
        const double measured = double(counts[size_t(o.label)]) * voxelVolume;
        // Centre sampling of a smooth surface errs far less than a tenth of a voxel layer.
        const double tolerance = 0.1 * surface * h;
        EXPECT_NEAR(measured, expected, tolerance) << o.name;
        if (o.shape.type == ShapeType::Ellipsoid && !inner.count(o.name)) {
            EXPECT_NEAR(measured / expected, 1.0, 0.02) << o.name;  // sphere-like: within 2 %
        }
        ++checked;
    }
    EXPECT_GE(checked, 12);
}

TEST(Phantom, OrgansLieInsideTheBodyAndApart) {
    // Over many seeds: every organ inside the fat, and non-nested organs disjoint, checked on
    // a 1 mm grid of each object's bounds with the analytic shapes.
    const std::set<std::pair<std::string, std::string>> allowed = {
        {"vertebra", "vertebra_marrow"},       {"heart", "heart_ventricle"},
        {"stomach", "stomach_contents"},       {"kidney_left", "kidney_left_medulla"},
        {"muscle_bridge", "muscle_back_left"}, {"muscle_bridge", "muscle_back_right"}};
    for (uint64_t seed : {1, 2, 3, 17, 123456789}) {
        const auto objects = phantomObjects(seed);
        ASSERT_GE(objects.size(), 3u);
        const Shape& fat = objects[1].shape;
        for (size_t a = 2; a < objects.size(); ++a) {
            const BoundsMm b = shapeBounds(objects[a].shape);
            for (double z = b.lo.z; z <= b.hi.z; z += 1.0)
                for (double y = b.lo.y; y <= b.hi.y; y += 1.0)
                    for (double x = b.lo.x; x <= b.hi.x; x += 1.0) {
                        const glm::dvec3 p(x, y, z);
                        if (!contains(objects[a].shape, p)) continue;
                        ASSERT_TRUE(contains(fat, p)) << objects[a].name << " seed " << seed;
                        for (size_t c = a + 1; c < objects.size(); ++c) {
                            if (allowed.count({objects[a].name, objects[c].name})) continue;
                            ASSERT_FALSE(contains(objects[c].shape, p))
                                << objects[a].name << " overlaps " << objects[c].name << " seed "
                                << seed;
                        }
                    }
        }
    }
}

TEST(Phantom, DeepInteriorColoursMatchTheTissues) {
    const Phantom& p = defaultPhantom();
    const Mask deep = deepInterior(p.labels);
    const auto& objects = p.description.at("objects");
    const auto& tissues = phantomTissues();
    std::vector<int> tissueOfLabel(objects.size() + 1, tissueIndex("gel"));
    for (const auto& o : objects)
        tissueOfLabel[o.at("label").get<size_t>()] = tissueIndex(o.at("tissue").get<std::string>());
    struct Acc {
        int64_t n = 0;
        double s[3] = {0, 0, 0}, ss[3][3] = {{0}};
    };
    std::vector<Acc> acc(tissues.size());
    for (int64_t i = 0; i < p.rgb.size(); ++i) {
        if (!deep[size_t(i)]) continue;
        Acc& a = acc[size_t(tissueOfLabel[p.labels.data()[i]])];
        const Rgb8 c = p.rgb.data()[i];
        const double v[3] = {double(c.r), double(c.g), double(c.b)};
        ++a.n;
        for (int k = 0; k < 3; ++k) {
            a.s[k] += v[k];
            for (int l = 0; l < 3; ++l) a.ss[k][l] += v[k] * v[l];
        }
    }
    const double sigma2 = PhantomOptions{}.sensorNoise * PhantomOptions{}.sensorNoise;
    int checked = 0;
    for (size_t t = 0; t < tissues.size(); ++t) {
        const Acc& a = acc[t];
        if (a.n < 2000) continue;
        ++checked;
        for (int k = 0; k < 3; ++k) {
            const double mean = a.s[k] / double(a.n);
            EXPECT_NEAR(mean, tissues[t].mean[size_t(k)], 2.0) << tissues[t].name << " " << k;
            for (int l = 0; l < 3; ++l) {
                const double cov = a.ss[k][l] / double(a.n) - mean * a.s[l] / double(a.n);
                const double want =
                    tissues[t].covariance[size_t(k)][size_t(l)] + (k == l ? sigma2 : 0.0);
                // Sampling error plus 8-bit rounding (1/12) and clamping near 0 and 255.
                EXPECT_NEAR(cov, want, 0.1 * std::abs(want) + 3.0)
                    << tissues[t].name << " cov " << k << l;
            }
        }
    }
    EXPECT_GE(checked, 8);
}

TEST(Phantom, TouchingMusclesSeparateOnlyAfterOpening) {
    const Phantom& p = defaultPhantom();
    const Dims& d = p.labels.dims();
    const int left = labelOf(p.description, "muscle_back_left");
    const int right = labelOf(p.description, "muscle_back_right");
    const int bridge = labelOf(p.description, "muscle_bridge");
    Mask both(size_t(p.labels.size())), union3(both.size());
    for (int64_t i = 0; i < p.labels.size(); ++i) {
        const int l = p.labels.data()[i];
        both[size_t(i)] = l == left || l == right;
        union3[size_t(i)] = both[size_t(i)] || l == bridge;
    }
    std::vector<int64_t> sizes;
    components(both, d, sizes);
    EXPECT_EQ(sizes.size(), 3u) << "the muscles themselves must not touch";
    components(union3, d, sizes);
    EXPECT_EQ(sizes.size(), 2u) << "same tissue and connected: colour alone sees one object";
    for (const auto& [r, element] :
         {std::pair{1, Element::Box}, std::pair{2, Element::Box}, std::pair{2, Element::Cross}}) {
        const Mask opened = opening(union3, d, r, element);
        const std::vector<int> id = components(opened, d, sizes);
        ASSERT_GE(sizes.size(), 3u) << "radius " << r;
        // The two largest components are the left and the right muscle.
        std::vector<int> order(sizes.size() - 1);
        for (size_t k = 0; k < order.size(); ++k) order[k] = int(k + 1);
        std::sort(order.begin(), order.end(),
                  [&](int a, int b) { return sizes[size_t(a)] > sizes[size_t(b)]; });
        bool leftFirst = false;
        for (int k = 0; k < 2; ++k) {
            int64_t l = 0, rr = 0;
            for (int64_t i = 0; i < p.labels.size(); ++i)
                if (id[size_t(i)] == order[size_t(k)]) {
                    l += p.labels.data()[i] == left;
                    rr += p.labels.data()[i] == right;
                }
            EXPECT_GT(double(std::max(l, rr)) / double(l + rr), 0.99) << "radius " << r;
            if (k == 0) {
                leftFirst = l > rr;
            } else {
                EXPECT_NE(leftFirst, l > rr) << "radius " << r << ": both are one side";
            }
        }
    }
}

TEST(Phantom, ObjectsNotMarkedThinAreThick) {
    // An opening with the radius-2 cross (5 voxels along each axis, which fits any wall at least
    // 5 voxels thick whatever its orientation) keeps most of a thick object and removes most of
    // a thin one. Each object is cropped to its bounding box (plus a margin) first.
    const Phantom& p = defaultPhantom();
    const Dims& d = p.labels.dims();
    for (const auto& o : p.description.at("objects")) {
        const int label = o.at("label");
        int64_t lo[3] = {d[0], d[1], d[2]}, hi[3] = {-1, -1, -1};
        for (int64_t z = 0; z < d[2]; ++z)
            for (int64_t y = 0; y < d[1]; ++y)
                for (int64_t x = 0; x < d[0]; ++x)
                    if (p.labels(x, y, z) == label) {
                        const int64_t c[3] = {x, y, z};
                        for (int a = 0; a < 3; ++a) {
                            lo[a] = std::min(lo[a], c[a] - 3);
                            hi[a] = std::max(hi[a], c[a] + 3);
                        }
                    }
        ASSERT_GE(hi[0], 0) << o.at("name") << " has no voxels";
        const Dims sub{hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
        Mask m(size_t(voxelCount(sub)), 0);
        int64_t before = 0, after = 0;
        for (int64_t z = 0; z < sub[2]; ++z)
            for (int64_t y = 0; y < sub[1]; ++y)
                for (int64_t x = 0; x < sub[0]; ++x) {
                    const int64_t X = x + lo[0], Y = y + lo[1], Z = z + lo[2];
                    const bool in = p.labels.contains(X, Y, Z) && p.labels(X, Y, Z) == label;
                    m[size_t(x + sub[0] * (y + sub[1] * z))] = in;
                    before += in;
                }
        for (uint8_t v : opening(m, sub, 2, Element::Cross)) after += v;
        const double kept = double(after) / double(before);
        if (o.at("thin").get<bool>()) {
            EXPECT_LT(kept, 0.5) << o.at("name");
        } else {
            EXPECT_GT(kept, 0.8) << o.at("name");
        }
    }
}

TEST(Phantom, CtValuesAndLandmarks) {
    const Phantom& p = defaultPhantom();
    const nlohmann::json& ct = p.description.at("ct");
    glm::dmat4 m(1.0);  // rgbWorldFromCtScanner, from its row-major JSON
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = ct["rgbWorldFromCtScanner"][r][c].get<double>();
    const Geometry& cg = p.ct.geometry();
    const Geometry& rg = p.rgb.geometry();
    ASSERT_GE(p.ctLandmarks.pairs.size(), 8u);
    ASSERT_LE(p.ctLandmarks.pairs.size(), 12u);
    EXPECT_EQ(p.ctLandmarks.units, LandmarkUnits::Voxel);
    std::vector<LandmarkPair> mm;
    for (const auto& l : p.ctLandmarks.pairs) {
        const glm::dvec3 ctScanner = cg.origin + cg.spacing * l.moving;
        const glm::dvec3 rgbWorld = rg.origin + rg.spacing * l.fixed;
        const glm::dvec3 mapped = glm::dvec3(m * glm::dvec4(ctScanner, 1.0));
        EXPECT_NEAR(glm::length(mapped - rgbWorld), 0.0, 1e-9) << l.name;
        for (int a = 0; a < 3; ++a) {
            EXPECT_GE(l.moving[a], 0.0) << l.name;
            EXPECT_LE(l.moving[a], double(p.ct.dim(a) - 1)) << l.name;
            EXPECT_GE(l.fixed[a], 0.0) << l.name;
            EXPECT_LE(l.fixed[a], double(p.rgb.dim(a) - 1)) << l.name;
        }
        mm.push_back({l.name, ctScanner, rgbWorld});
    }
    // The registration module recovers the true transform from these landmarks.
    const RegistrationResult fit = fitLandmarks(mm, TransformModel::TranslationScale);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(fit.fixedFromMoving[c][r], m[c][r], 1e-6);
    EXPECT_LT(fit.rmsMm, 1e-6);

    // CT values: mean HU of the CT voxels whose centre and neighbourhood lie deep inside a
    // tissue, found through the true transform and the analytic shapes.
    const auto objects = objectsFromJson(p.description);
    std::map<std::string, std::pair<double, int64_t>> hu;
    const Dims& d = p.ct.dims();
    // Sub-samples lie within half a voxel of the centre; probes one voxel diagonal away along
    // each axis enclose them.
    const double reach = glm::length(glm::dvec3(m * glm::dvec4(cg.spacing, 0.0)));
    for (int64_t z = 0; z < d[2]; z += 2)
        for (int64_t y = 0; y < d[1]; y += 2)
            for (int64_t x = 0; x < d[0]; x += 2) {
                const glm::dvec3 w = glm::dvec3(m * glm::dvec4(centreOf(cg, x, y, z), 1.0));
                const int l = labelAt(objects, w);
                // Deep: the label is the same a couple of voxels away in every axis direction.
                bool deep = true;
                for (int a = 0; a < 3 && deep; ++a)
                    for (double s : {-reach, reach}) {
                        glm::dvec3 q = w;
                        q[a] += s;
                        deep = deep && labelAt(objects, q) == l;
                    }
                if (!deep) continue;
                const std::string tissue = l == 0 ? "gel" : objects[size_t(l - 1)].tissue;
                auto& e = hu[tissue];
                e.first += double(p.ct(x, y, z)) - 1024.0;
                ++e.second;
            }
    const auto& tissues = phantomTissues();
    int checked = 0;
    for (const auto& [name, e] : hu) {
        if (e.second < 100) continue;
        EXPECT_NEAR(e.first / double(e.second), tissues[size_t(tissueIndex(name))].hu, 3.0) << name;
        ++checked;
    }
    EXPECT_GE(checked, 6);
    EXPECT_TRUE(hu.count("bone") && hu.count("fat") && hu.count("gel"));
}

TEST(Phantom, SlabArtefacts) {
    PhantomOptions o = smallOptions(9);
    o.sensorNoise = 0.0;
    const Phantom plain = makePhantom(o);
    o.slabArtefacts = true;
    const Phantom slabs = makePhantom(o);
    EXPECT_EQ(plain.labels, slabs.labels);
    EXPECT_NE(hashOf(plain.rgb), hashOf(slabs.rgb));
    EXPECT_TRUE(plain.description.at("slabs").empty());
    const auto& list = slabs.description.at("slabs");
    ASSERT_FALSE(list.empty());
    int64_t next = 0;
    for (const auto& s : list) {
        const int64_t z0 = s.at("z0"), z1 = s.at("z1");
        const double gain = s.at("gain");
        EXPECT_EQ(z0, next);
        EXPECT_GE(gain, 0.94);
        EXPECT_LE(gain, 1.06);
        if (z1 < o.size[2]) {
            EXPECT_GE(z1 - z0, 8);
            EXPECT_LE(z1 - z0, 24);
        }
        next = z1;
        // Without sensor noise every voxel of the slab is the plain colour times the gain.
        for (int64_t z = z0; z < z1; ++z)
            for (int64_t i = 0; i < o.size[0] * o.size[1]; i += 97) {
                const Rgb8 a = plain.rgb.slice(z)[i], b = slabs.rgb.slice(z)[i];
                if (a.b == 0 || a.b == 255) continue;  // clamped: the gain is not visible
                EXPECT_NEAR(double(b.b), std::min(255.0, double(a.b) * gain), 1.1);
            }
    }
    EXPECT_EQ(next, o.size[2]);
}

TEST(Phantom, BadOptionsAreRefused) {
    const auto expectUsage = [](PhantomOptions o, const std::string& word) {
        try {
            makePhantom(o);
            ADD_FAILURE() << "no error for " << word;
        } catch (const UsageError& e) {
            EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
        }
    };
    PhantomOptions o = smallOptions();
    o.size = {64, 0, 48};
    expectUsage(o, "size");
    o = smallOptions();
    o.supersample = 0;
    expectUsage(o, "supersample");
    o.supersample = 9;
    expectUsage(o, "supersample");
    o = smallOptions();
    o.sensorNoise = NAN;
    expectUsage(o, "noise");
    o.sensorNoise = -1.0;
    expectUsage(o, "noise");
}

class CountingProgress : public Progress {
public:
    void begin(const std::string& label, int64_t total, const std::string& unit) override {
        Progress::begin(label, total, unit);
        ++stages;
        totals += total;
    }
    void end() override { finished += done(); }
    int stages = 0;
    int64_t totals = 0, finished = 0;
};

TEST(Phantom, ReportsProgress) {
    CountingProgress progress;
    makePhantom(smallOptions(), progress);
    EXPECT_GE(progress.stages, 2);
    EXPECT_EQ(progress.finished, progress.totals);
}

TEST(Phantom, WritesAllFiles) {
    test::TempDir dir;
    PhantomOptions o = smallOptions(6);
    o.size = {32, 32, 24};
    const Phantom p = makePhantom(o);
    writePhantom(p, dir.path());
    for (const char* f : {"labels.nrrd", "phantom.json", "ct_landmarks.json"})
        EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path() / "rgb" / "0000.png"));
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path() / "rgb" / "0023.png"));
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "rgb" / "0024.png"));
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path() / "ct" / "0000.png"));

    EXPECT_EQ(nlohmann::json::parse(test::readFile(dir / "phantom.json")), p.description);
    const nlohmann::json lm = nlohmann::json::parse(test::readFile(dir / "ct_landmarks.json"));
    EXPECT_EQ(lm.at("units"), "voxel");
    ASSERT_EQ(lm.at("pairs").size(), p.ctLandmarks.pairs.size());
    EXPECT_EQ(lm["pairs"][0]["name"], p.ctLandmarks.pairs[0].name);
    EXPECT_EQ(lm["pairs"][0]["moving"][0].get<double>(), p.ctLandmarks.pairs[0].moving.x);

    // Read back through the ingest readers.
    const LandmarkSet back = readLandmarkFile(dir / "ct_landmarks.json");
    ASSERT_EQ(back.pairs.size(), p.ctLandmarks.pairs.size());
    EXPECT_EQ(back.pairs[3].fixed, p.ctLandmarks.pairs[3].fixed);
    const AnyVolume labels = readNrrd(dir / "labels.nrrd");
    ASSERT_TRUE(std::holds_alternative<Volume<uint8_t>>(labels));
    EXPECT_EQ(hashVolume(labels), hashOf(p.labels));
    const AnyVolume rgb = readSliceStack(listSliceFiles({(dir.path() / "rgb").string()}));
    EXPECT_EQ(hashVolume(rgb), hashOf(p.rgb));
    const AnyVolume ct = readSliceStack(listSliceFiles({(dir.path() / "ct").string()}));
    EXPECT_EQ(hashVolume(ct), hashOf(p.ct));
}

}  // namespace
}  // namespace cryoatlas::ingest
