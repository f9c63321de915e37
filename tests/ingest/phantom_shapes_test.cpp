// Tests of the analytic phantom shapes against closed-form answers: ray hits on spheres along the
// axes and at grazing incidence, superellipsoids and torus segments where the hit is known,
// agreement of signedDistance with contains, conservative ball classification, volumes, bounds
// and the JSON round trip that benchmarks rely on for exact ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/core/error.h"
#include "ingest/phantom_shapes.h"

namespace cryoatlas::ingest {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHitTol = 1e-9;  // mm, what firstHit promises

std::vector<Shape> sampleShapes() {
    return {
        makeEllipsoid({1.0, -2.0, 0.5}, {3.0, 4.0, 2.0}, rotationFromEulerDeg(20, -35, 50)),
        makeSuperellipsoid({0.0, 1.0, -1.0}, {3.0, 2.5, 4.0}, 0.4, 0.7,
                           rotationFromEulerDeg(10, 25, -15)),
        makeSuperellipsoid({0.5, 0.0, 0.0}, {2.0, 3.0, 2.5}, 0.1, 0.1),
        makeTorusSegment({0.0, 0.0, 0.0}, rotationFromEulerDeg(30, 0, 10), 6.0, 1.5, -0.4, 2.2),
        makeShell(makeEllipsoid({0, 0, 0}, {5.0, 4.0, 3.0}),
                  makeEllipsoid({0, 0, 0}, {4.0, 3.0, 2.0})),
    };
}

glm::dvec3 randomPoint(std::mt19937_64& rng, double extent) {
    std::uniform_real_distribution<double> u(-extent, extent);
    return {u(rng), u(rng), u(rng)};
}

glm::dvec3 randomUnit(std::mt19937_64& rng) {
    std::normal_distribution<double> n;
    glm::dvec3 d;
    do d = {n(rng), n(rng), n(rng)};
    while (glm::length(d) < 1e-3);
    return glm::normalize(d);
}

TEST(PhantomShapes, SphereHitsAlongAxes) {
    const Shape s = makeEllipsoid({1.0, 2.0, 3.0}, {2.0, 2.0, 2.0});
    for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
            glm::dvec3 dir(0.0);
            dir[axis] = sign;
            const glm::dvec3 origin = s.centre - 10.0 * dir;
            const auto t = firstHit(s, origin, dir, 0.0, 100.0);
            ASSERT_TRUE(t.has_value());
            EXPECT_NEAR(*t, 8.0, 1e-12);
            // From the centre the first crossing is the exit.
            const auto exit = firstHit(s, s.centre, dir, 0.0, 100.0);
            ASSERT_TRUE(exit.has_value());
            EXPECT_NEAR(*exit, 2.0, 1e-12);
            // tMin past the entry gives the exit; tMax before the entry gives nothing.
            EXPECT_NEAR(*firstHit(s, origin, dir, 9.0, 100.0), 12.0, 1e-12);
            EXPECT_FALSE(firstHit(s, origin, dir, 0.0, 7.9).has_value());
            EXPECT_FALSE(firstHit(s, origin, -dir, 0.0, 100.0).has_value());
        }
}

TEST(PhantomShapes, SphereGrazingRays) {
    const double r = 2.0;
    const Shape s = makeEllipsoid({0, 0, 0}, {r, r, r});
    const glm::dvec3 dir(1.0, 0.0, 0.0);
    // Exactly tangent: one touching point at t = 10.
    const auto touch = firstHit(s, {-10.0, r, 0.0}, dir, 0.0, 100.0);
    ASSERT_TRUE(touch.has_value());
    EXPECT_NEAR(*touch, 10.0, 1e-9);
    for (double eps : {1e-4, 1e-6, 1e-8}) {
        const double y = r - eps;
        const auto in = firstHit(s, {-10.0, y, 0.0}, dir, 0.0, 100.0);
        ASSERT_TRUE(in.has_value()) << eps;
        EXPECT_NEAR(*in, 10.0 - std::sqrt(r * r - y * y), 1e-9) << eps;
        EXPECT_FALSE(firstHit(s, {-10.0, r + eps, 0.0}, dir, 0.0, 100.0).has_value()) << eps;
    }
}

TEST(PhantomShapes, EllipsoidHitFarFromOrigin) {
    // A world offset of 1e6 mm must not cost the hit its precision.
    const glm::dvec3 c(1e6, -2e6, 5e5);
    const Shape s = makeEllipsoid(c, {3.0, 4.0, 5.0});
    const auto t = firstHit(s, c + glm::dvec3(-1000.0, 0.0, 0.0), {1.0, 0.0, 0.0}, 0.0, 1e4);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 997.0, 1e-9);
}

TEST(PhantomShapes, SuperellipsoidHitsAlongAxes) {
    const Shape s = makeSuperellipsoid({1.0, 1.0, 1.0}, {3.0, 4.0, 5.0}, 0.3, 0.6);
    for (int axis = 0; axis < 3; ++axis) {
        glm::dvec3 dir(0.0);
        dir[axis] = 1.0;
        const auto t = firstHit(s, s.centre - 20.0 * dir, dir, 0.0, 100.0);
        ASSERT_TRUE(t.has_value());
        EXPECT_NEAR(*t, 20.0 - s.radii[axis], kHitTol);
        const auto exit = firstHit(s, s.centre, dir, 0.0, 100.0);
        ASSERT_TRUE(exit.has_value());
        EXPECT_NEAR(*exit, s.radii[axis], kHitTol);
    }
}

TEST(PhantomShapes, SuperellipsoidWithUnitExponentsIsTheEllipsoid) {
    const glm::dmat3 rot = rotationFromEulerDeg(15, 40, -70);
    const Shape e = makeEllipsoid({0.5, -1.0, 2.0}, {2.0, 3.0, 4.5}, rot);
    const Shape s = makeSuperellipsoid({0.5, -1.0, 2.0}, {2.0, 3.0, 4.5}, 1.0, 1.0, rot);
    std::mt19937_64 rng(7);
    int hits = 0;
    for (int i = 0; i < 500; ++i) {
        const glm::dvec3 o = randomPoint(rng, 12.0);
        const glm::dvec3 target = e.centre + randomPoint(rng, 3.0);
        const glm::dvec3 d = glm::normalize(target - o);
        const auto te = firstHit(e, o, d, 0.0, 100.0);
        const auto ts = firstHit(s, o, d, 0.0, 100.0);
        ASSERT_EQ(te.has_value(), ts.has_value()) << i;
        if (te) {
            EXPECT_NEAR(*te, *ts, kHitTol) << i;
            ++hits;
        }
    }
    EXPECT_GT(hits, 200);
}

TEST(PhantomShapes, BoxySuperellipsoidGrazingRays) {
    // e = 0.1 is nearly a box: a ray just inside a face hits, one just outside misses.
    const Shape s = makeSuperellipsoid({0, 0, 0}, {2.0, 3.0, 4.0}, 0.1, 0.1);
    const glm::dvec3 dir(1.0, 0.0, 0.0);
    const auto in = firstHit(s, {-10.0, 3.0 * (1 - 1e-6), 0.0}, dir, 0.0, 100.0);
    ASSERT_TRUE(in.has_value());
    EXPECT_TRUE(contains(s, {-10.0 + *in + 1e-6, 3.0 * (1 - 1e-6), 0.0}));
    EXPECT_FALSE(firstHit(s, {-10.0, 3.0 * (1 + 1e-6), 0.0}, dir, 0.0, 100.0).has_value());
}

TEST(PhantomShapes, TorusSegmentKnownHits) {
    const double R = 10.0, r = 1.0;
    const Shape s = makeTorusSegment({0, 0, 0}, glm::dmat3(1.0), R, r, 0.0, 0.5 * kPi);
    const double c45 = std::cos(0.25 * kPi) * R, s45 = std::sin(0.25 * kPi) * R;
    // Along z through the arc at 45 degrees: the tube surface is r below the arc.
    auto t = firstHit(s, {c45, s45, -5.0}, {0, 0, 1}, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 4.0, kHitTol);
    // Radially outward from the circle's centre: the inner wall at R - r.
    const glm::dvec3 radial(std::cos(0.25 * kPi), std::sin(0.25 * kPi), 0.0);
    t = firstHit(s, {0, 0, 0}, radial, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, R - r, kHitTol);
    // From inside the tube, the exit on the outer wall.
    t = firstHit(s, R * radial, radial, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, r, kHitTol);
    // The round cap at angle 0 (the arc end at (R, 0, 0)), met from -y.
    t = firstHit(s, {R, -5.0, 0.0}, {0, 1, 0}, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 5.0 - r, kHitTol);
    // Grazing the cap: just inside hits where the sphere says, just outside misses.
    const double y = -(r - 1e-6);
    t = firstHit(s, {R - 5.0, y, 0.0}, {1, 0, 0}, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 5.0 - std::sqrt(r * r - y * y), kHitTol);
    EXPECT_FALSE(firstHit(s, {R - 5.0, -(r + 1e-6), 0.0}, {1, 0, 0}, 0.0, 100.0).has_value());
    // Past the open side of the arc (angles beyond 90 degrees) a ray along -x at y = -R misses.
    EXPECT_FALSE(firstHit(s, {20.0, -R, 0.0}, {-1, 0, 0}, 0.0, 100.0).has_value());
}

TEST(PhantomShapes, TorusDistanceIsExact) {
    const Shape s =
        makeTorusSegment({1, 2, 3}, rotationFromEulerDeg(10, 20, 30), 8.0, 2.0, 0.3, 2.0);
    std::mt19937_64 rng(3);
    for (int i = 0; i < 200; ++i) {
        const glm::dvec3 p = s.centre + randomPoint(rng, 12.0);
        // Brute force over the arc, then a ternary search near the best sample (the distance
        // to a point is unimodal along a circular arc).
        const auto dist = [&](double a) {
            return glm::length(p - (s.centre + s.rotation * glm::dvec3(8.0 * std::cos(a),
                                                                       8.0 * std::sin(a), 0.0)));
        };
        const int n = 2000;
        int bestK = 0;
        for (int k = 0; k <= n; ++k)
            if (dist(s.angleStart + s.angleSpan * k / n) <
                dist(s.angleStart + s.angleSpan * bestK / n))
                bestK = k;
        double lo = s.angleStart + s.angleSpan * std::max(0, bestK - 1) / n;
        double hi = s.angleStart + s.angleSpan * std::min(n, bestK + 1) / n;
        for (int it = 0; it < 200; ++it) {
            const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
            if (dist(m1) < dist(m2))
                hi = m2;
            else
                lo = m1;
        }
        const double best = dist(0.5 * (lo + hi));
        EXPECT_NEAR(signedDistance(s, p), best - 2.0, 1e-9) << i;
    }
}

TEST(PhantomShapes, RandomRaysHitTheSurfaceFirst) {
    std::mt19937_64 rng(11);
    for (const Shape& s : sampleShapes()) {
        int hits = 0;
        for (int i = 0; i < 300; ++i) {
            // Aimed near the shape, so that most rays hit and some graze or miss.
            const glm::dvec3 o = randomPoint(rng, 10.0);
            const glm::dvec3 d = glm::normalize(s.centre + randomPoint(rng, 6.0) - o);
            const auto t = firstHit(s, o, d, 0.0, 40.0);
            // Dense samples before the hit keep the start's membership; one just past it flips.
            const bool startInside = contains(s, o);
            const double end = t ? *t : 40.0;
            bool same = true;
            for (double u = 0.0; u < end - 1e-6; u += 0.005)
                if (contains(s, o + u * d) != startInside) same = false;
            EXPECT_TRUE(same) << shapeTypeName(s.type) << " ray " << i;
            if (!t) continue;
            ++hits;
            EXPECT_LT(std::abs(signedDistance(s, o + *t * d)), 1e-8) << shapeTypeName(s.type);
        }
        EXPECT_GT(hits, 50) << shapeTypeName(s.type);
    }
}

TEST(PhantomShapes, SignedDistanceSignAgreesWithContains) {
    std::mt19937_64 rng(5);
    for (const Shape& s : sampleShapes()) {
        int inside = 0;
        for (int i = 0; i < 20000; ++i) {
            const glm::dvec3 p = randomPoint(rng, 8.0);
            const double d = signedDistance(s, p);
            ASSERT_TRUE(std::isfinite(d));
            if (std::abs(d) < 1e-9) continue;
            EXPECT_EQ(d < 0.0, contains(s, p))
                << shapeTypeName(s.type) << " at " << p.x << "," << p.y << "," << p.z;
            inside += d < 0.0;
        }
        EXPECT_GT(inside, 100) << shapeTypeName(s.type);
    }
}

TEST(PhantomShapes, SphereDistanceAndNormalAreExact) {
    const Shape s = makeEllipsoid({1, 1, 1}, {3, 3, 3});
    std::mt19937_64 rng(9);
    for (int i = 0; i < 1000; ++i) {
        const glm::dvec3 p = s.centre + randomPoint(rng, 6.0);
        const double len = glm::length(p - s.centre);
        if (len < 1e-6) continue;
        EXPECT_NEAR(signedDistance(s, p), len - 3.0, 1e-12);
        const glm::dvec3 n = normal(s, p);
        EXPECT_NEAR(glm::length(n - (p - s.centre) / len), 0.0, 1e-12);
    }
}

TEST(PhantomShapes, NormalsPointOutwardOnEverySurface) {
    std::mt19937_64 rng(13);
    for (const Shape& s : sampleShapes()) {
        int checked = 0;
        for (int i = 0; i < 400; ++i) {
            const glm::dvec3 o = randomPoint(rng, 10.0);
            const glm::dvec3 d = glm::normalize(s.centre + randomPoint(rng, 6.0) - o);
            const auto t = firstHit(s, o, d, 0.0, 40.0);
            if (!t) continue;
            const glm::dvec3 p = o + *t * d, n = normal(s, p);
            EXPECT_NEAR(glm::length(n), 1.0, 1e-12);
            EXPECT_TRUE(contains(s, p - 1e-4 * n)) << shapeTypeName(s.type);
            EXPECT_FALSE(contains(s, p + 1e-4 * n)) << shapeTypeName(s.type);
            ++checked;
        }
        EXPECT_GT(checked, 100) << shapeTypeName(s.type);
    }
}

TEST(PhantomShapes, BallClassificationIsConservative) {
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> radius(0.01, 2.0);
    for (const Shape& s : sampleShapes()) {
        int decided = 0;
        for (int i = 0; i < 3000; ++i) {
            const glm::dvec3 c = randomPoint(rng, 8.0);
            const double r = radius(rng);
            const BallClass k = classifyBall(s, c, r);
            if (k == BallClass::Straddles) continue;
            ++decided;
            for (int j = 0; j < 30; ++j) {
                // Points on the ball's boundary and inside it.
                const glm::dvec3 p = c + randomUnit(rng) * (j < 15 ? r : r * j / 30.0);
                ASSERT_EQ(contains(s, p), k == BallClass::Inside)
                    << shapeTypeName(s.type) << " ball " << i;
            }
        }
        EXPECT_GT(decided, 1000) << shapeTypeName(s.type);
    }
}

TEST(PhantomShapes, VolumesMatchCounting) {
    for (const Shape& s : sampleShapes()) {
        const BoundsMm b = shapeBounds(s);
        const int n = 110;
        const glm::dvec3 step = (b.hi - b.lo) / double(n);
        int64_t count = 0;
        for (int z = 0; z < n; ++z)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x)
                    count += contains(s, b.lo + step * glm::dvec3(x + 0.5, y + 0.5, z + 0.5));
        const double counted = double(count) * step.x * step.y * step.z;
        EXPECT_NEAR(counted / shapeVolume(s), 1.0, 0.01) << shapeTypeName(s.type);
    }
}

TEST(PhantomShapes, BoundsEncloseTheShape) {
    std::mt19937_64 rng(19);
    for (const Shape& s : sampleShapes()) {
        const BoundsMm b = shapeBounds(s);
        for (int i = 0; i < 20000; ++i) {
            const glm::dvec3 p = randomPoint(rng, 12.0);
            if (!contains(s, p)) continue;
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(p[a], b.lo[a]) << shapeTypeName(s.type);
                EXPECT_LE(p[a], b.hi[a]) << shapeTypeName(s.type);
            }
        }
    }
    const BoundsMm e = shapeBounds(makeEllipsoid({1, 2, 3}, {4, 5, 6}));
    EXPECT_EQ(e.lo, glm::dvec3(-3, -3, -3));
    EXPECT_EQ(e.hi, glm::dvec3(5, 7, 9));
}

TEST(PhantomShapes, EulerRotation) {
    const glm::dmat3 r = rotationFromEulerDeg(0, 0, 90);
    const glm::dvec3 x = r * glm::dvec3(1, 0, 0);
    EXPECT_NEAR(glm::length(x - glm::dvec3(0, 1, 0)), 0.0, 1e-15);
    const glm::dmat3 q = rotationFromEulerDeg(12, -34, 56);
    const glm::dmat3 e = glm::transpose(q) * q;
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(e[c][k], c == k ? 1.0 : 0.0, 1e-15);
    EXPECT_NEAR(glm::determinant(q), 1.0, 1e-15);
}

TEST(PhantomShapes, LabelAtPaintsInOrder) {
    std::vector<PhantomObject> objects(2);
    objects[0] = {1, "big", "fat", makeEllipsoid({0, 0, 0}, {5, 5, 5}), false};
    objects[1] = {2, "small", "bone", makeEllipsoid({3, 0, 0}, {2, 2, 2}), false};
    EXPECT_EQ(labelAt(objects, {0, 0, 0}), 1);
    EXPECT_EQ(labelAt(objects, {3, 0, 0}), 2);
    EXPECT_EQ(labelAt(objects, {4.5, 0, 0}), 2);  // in both: the later one wins
    EXPECT_EQ(labelAt(objects, {5.5, 0, 0}), 0);
    EXPECT_EQ(labelAt(objects, {-6, 0, 0}), 0);
}

TEST(PhantomShapes, JsonRoundTripIsExact) {
    std::vector<PhantomObject> objects;
    int label = 1;
    for (const Shape& s : sampleShapes())
        objects.push_back({label++, "object" + std::to_string(label), "fat", s, label % 2 == 0});
    nlohmann::json doc = {{"objects", nlohmann::json::array()}};
    for (const auto& o : objects) doc["objects"].push_back(objectToJson(o));
    // Through text, as a benchmark reads phantom.json.
    const auto back = objectsFromJson(nlohmann::json::parse(doc.dump()));
    ASSERT_EQ(back.size(), objects.size());
    for (size_t i = 0; i < objects.size(); ++i) {
        const Shape &a = objects[i].shape, &b = back[i].shape;
        EXPECT_EQ(back[i].name, objects[i].name);
        EXPECT_EQ(back[i].thin, objects[i].thin);
        EXPECT_EQ(a.type, b.type);
        EXPECT_EQ(a.centre, b.centre);
        EXPECT_EQ(a.rotation, b.rotation);
        EXPECT_EQ(a.radii, b.radii);
        EXPECT_EQ(a.unitFromWorld, b.unitFromWorld);
        EXPECT_EQ(a.e1, b.e1);
        EXPECT_EQ(a.majorRadius, b.majorRadius);
        EXPECT_EQ(a.angleStart, b.angleStart);
        EXPECT_EQ(a.angleSpan, b.angleSpan);
        EXPECT_EQ(a.innerRadii, b.innerRadii);
    }
    std::mt19937_64 rng(23);
    for (int i = 0; i < 5000; ++i) {
        const glm::dvec3 p = randomPoint(rng, 8.0);
        ASSERT_EQ(labelAt(objects, p), labelAt(back, p));
    }
    // The bare array works too.
    EXPECT_EQ(objectsFromJson(doc["objects"]).size(), objects.size());
}

TEST(PhantomShapes, BadParametersAreRefused) {
    EXPECT_THROW(makeEllipsoid({0, 0, 0}, {1, 0, 1}), InputError);
    EXPECT_THROW(makeEllipsoid({0, 0, 0}, {1, NAN, 1}), InputError);
    EXPECT_THROW(makeEllipsoid({0, 0, INFINITY}, {1, 1, 1}), InputError);
    glm::dmat3 skew(1.0);
    skew[1][0] = 0.5;
    EXPECT_THROW(makeEllipsoid({0, 0, 0}, {1, 1, 1}, skew), InputError);
    EXPECT_THROW(makeEllipsoid({0, 0, 0}, {1, 1, 1}, glm::dmat3(-1.0)), InputError);
    EXPECT_THROW(makeSuperellipsoid({0, 0, 0}, {1, 1, 1}, 1.5, 0.5), InputError);
    EXPECT_THROW(makeSuperellipsoid({0, 0, 0}, {1, 1, 1}, 0.5, 0.05), InputError);
    EXPECT_THROW(makeTorusSegment({0, 0, 0}, glm::dmat3(1.0), 2.0, 2.0, 0.0, 1.0), InputError);
    EXPECT_THROW(makeTorusSegment({0, 0, 0}, glm::dmat3(1.0), 5.0, 1.0, 0.0, 7.0), InputError);
    EXPECT_THROW(makeShell(makeSuperellipsoid({0, 0, 0}, {2, 2, 2}, 0.5, 0.5),
                           makeEllipsoid({0, 0, 0}, {1, 1, 1})),
                 InputError);
}

TEST(PhantomShapes, BadJsonNamesTheField) {
    const PhantomObject o{1, "liver", "liver", makeEllipsoid({0, 0, 0}, {1, 2, 3}), false};
    nlohmann::json good = objectToJson(o);
    const auto message = [](const nlohmann::json& objects) {
        try {
            objectsFromJson(objects);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    nlohmann::json j = good;
    j.erase("radii");
    EXPECT_NE(message(nlohmann::json::array({j})).find("radii"), std::string::npos);
    j = good;
    j["label"] = 2;
    EXPECT_NE(message(nlohmann::json::array({j})).find("label"), std::string::npos);
    j = good;
    j["type"] = "cone";
    EXPECT_NE(message(nlohmann::json::array({j})).find("cone"), std::string::npos);
    j = good;
    j["radii"] = {1, -2, 3};
    EXPECT_NE(message(nlohmann::json::array({j})).find("liver"), std::string::npos);
    EXPECT_NE(message(nlohmann::json::object()).find("objects"), std::string::npos);
}

}  // namespace
}  // namespace cryoatlas::ingest
