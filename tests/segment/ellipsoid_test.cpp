// The ellipsoid, its lattice form and the robust fit: exact expectations and the stability suite
// of the segmentation issue (one sample, identical, collinear, coplanar, 0 and 255, condition
// numbers up to 1e8, even counts and ties, f -> 0 and f huge, NaN and Inf).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "segment/mask_test_support.h"
#include "segment/ellipsoid.h"

namespace cryoatlas::segment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

glm::dvec3 vec(const Rgb8& c) { return {double(c.r), double(c.g), double(c.b)}; }

bool finiteEllipsoid(const Ellipsoid& e) {
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(e.centre()[i]) || !std::isfinite(e.sigma2()[i]) || !(e.sigma2()[i] > 0))
            return false;
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(e.axes()[k][i])) return false;
    }
    return std::isfinite(e.scale()) && e.scale() > 0;
}

// Every fit invariant the issue asks for: finite, positive, every kept sample inside.
void expectValidFit(const std::vector<Rgb8>& samples, const EllipsoidFit& fit) {
    ASSERT_TRUE(finiteEllipsoid(fit.ellipsoid));
    ASSERT_EQ(fit.kept.size(), samples.size());
    EXPECT_EQ(fit.keptCount + fit.rejectedCount, int(samples.size()));
    EXPECT_GT(fit.keptCount, 0);
    for (int k = 0; k < 3; ++k) EXPECT_GE(fit.ellipsoid.sigma2()[k], kQuantisationVariance);
    for (size_t i = 0; i < samples.size(); ++i)
        if (fit.kept[i]) {
            EXPECT_TRUE(fit.ellipsoid.contains(samples[i])) << "sample " << i;
            EXPECT_TRUE(fit.ellipsoid.contains(vec(samples[i]))) << "sample " << i;
        }
}

// An independent, sort-based reference for the medians.
double sortedMedian(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

TEST(Median, OddEvenAndTies) {
    std::vector<double> a{5, 1, 3};
    EXPECT_EQ(median(a), 3.0);
    std::vector<double> b{4, 1, 3, 2};
    EXPECT_EQ(median(b), 2.5);  // mean of the two middle values
    std::vector<double> c{7, 7, 7, 7};
    EXPECT_EQ(median(c), 7.0);
    std::vector<double> d{1, 9, 9, 1};
    EXPECT_EQ(median(d), 5.0);
    std::vector<double> e{2};
    EXPECT_EQ(median(e), 2.0);
    std::vector<double> f{10, 10, 20, 20, 20, 10};
    EXPECT_EQ(median(f), 15.0);
    std::vector<double> none;
    EXPECT_THROW(median(none), UsageError);
}

TEST(Ellipsoid, ValidatesItsParameters) {
    const glm::dmat3 I(1.0);
    EXPECT_NO_THROW(Ellipsoid({1, 2, 3}, I, {1, 2, 3}, 2.0));
    EXPECT_THROW(Ellipsoid({kNaN, 2, 3}, I, {1, 2, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, kInf, 3}, I, {1, 2, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, -2, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, 0, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, kNaN, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, kInf, 3}, 2.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, 2, 3}, 0.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, 2, 3}, -1.0), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, 2, 3}, kNaN), InputError);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1, 2, 3}, kInf), InputError);
    glm::dmat3 skew = I;
    skew[1] = glm::dvec3(0.1, 1, 0);
    EXPECT_THROW(Ellipsoid({1, 2, 3}, skew, {1, 2, 3}, 2.0), InputError);
    glm::dmat3 bad = I;
    bad[2][2] = kNaN;
    EXPECT_THROW(Ellipsoid({1, 2, 3}, bad, {1, 2, 3}, 2.0), InputError);
    // Condition number: exactly 1e8 is accepted, more is not.
    EXPECT_NO_THROW(Ellipsoid({1, 2, 3}, I, {1e4, 1, 1e4 * kRelativeEigenFloor}, 2.0));
    EXPECT_THROW(Ellipsoid({1, 2, 3}, I, {1e4, 1, 0.5e4 * kRelativeEigenFloor}, 2.0), InputError);
    try {
        Ellipsoid({1, 2, 3}, I, {1, -2, 3}, 2.0);
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sigma2[1]"), std::string::npos) << e.what();
    }
}

TEST(Ellipsoid, MahalanobisAndContains) {
    const glm::dmat3 R = rotation(0.3, -0.5, 1.1);
    const Ellipsoid e({100, 120, 140}, R, {400, 100, 25}, 1.0);
    EXPECT_NEAR(e.mahalanobis2(glm::dvec3(100, 120, 140) + 20.0 * R[0]), 1.0, 1e-12);
    EXPECT_NEAR(e.mahalanobis2(glm::dvec3(100, 120, 140) + 10.0 * R[1]), 1.0, 1e-12);
    EXPECT_NEAR(e.mahalanobis2(glm::dvec3(100, 120, 140) + 5.0 * R[2]), 1.0, 1e-12);
    EXPECT_TRUE(e.contains(glm::dvec3(100, 120, 140) + 4.9 * R[2]));
    EXPECT_FALSE(e.contains(glm::dvec3(100, 120, 140) + 5.1 * R[2]));
    // Sigma^-1 * Sigma = I.
    const glm::dmat3 p = e.inverseCovariance() * e.covariance();
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[i][k], i == k ? 1.0 : 0.0, 1e-12);
}

// The lattice form agrees with the double form everywhere except within a relative hair of the
// boundary, for ordinary, thin, huge and ill-conditioned (1e8) ellipsoids.
TEST(Ellipsoid, LatticeFormMatchesTheRealForm) {
    std::vector<Ellipsoid> cases{
        Ellipsoid({100.3, 120.7, 140.2}, rotation(0.3, -0.5, 1.1), {400, 100, 25}, 2.5),
        Ellipsoid({10, 250, 3}, rotation(1.0, 0.2, -0.7), {3000, 1.0 / 12, 1.0 / 12}, 3.0),
        Ellipsoid({128, 128, 128}, rotation(0.1, 0.2, 0.3), {1e4, 1, 1e4 * kRelativeEigenFloor},
                  3.0),
        Ellipsoid({300, -40, 128}, rotation(0.5, 0.5, 0.5), {2e4, 1e4, 5e3}, 4.0),  // past the cube
        Ellipsoid({128, 128, 128}, glm::dmat3(1.0), {1e-12, 1e-12, 1e-12}, 1.0),    // a point
    };
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> u(0, 255);
    for (size_t c = 0; c < cases.size(); ++c) {
        const Ellipsoid& e = cases[c];
        int inside = 0, checked = 0;
        auto check = [&](const Rgb8& x) {
            const double q = e.mahalanobis2(vec(x)), s2 = e.scale() * e.scale();
            if (q <= s2 * (1 - 1e-9)) {
                EXPECT_TRUE(e.contains(x)) << "case " << c;
                ++inside;
            }
            if (q >= s2 * (1 + 1e-9)) {
                EXPECT_FALSE(e.contains(x)) << "case " << c;
            }
            ++checked;
        };
        for (int i = 0; i < 200000; ++i)
            check(Rgb8{uint8_t(u(rng)), uint8_t(u(rng)), uint8_t(u(rng))});
        // And near the centre, where random points rarely land for small ellipsoids.
        for (int dr = -3; dr <= 3; ++dr)
            for (int dg = -3; dg <= 3; ++dg)
                for (int db = -3; db <= 3; ++db) {
                    const glm::dvec3 p =
                        glm::round(glm::clamp(e.centre(), 0.0, 255.0)) + glm::dvec3(dr, dg, db);
                    if (glm::any(glm::lessThan(p, glm::dvec3(0))) ||
                        glm::any(glm::greaterThan(p, glm::dvec3(255))))
                        continue;
                    check(Rgb8{uint8_t(p.x), uint8_t(p.y), uint8_t(p.z)});
                }
        EXPECT_GT(checked, 0);
        (void)inside;
    }
    // The point-like one contains its centre only.
    EXPECT_TRUE(cases[4].contains(Rgb8{128, 128, 128}));
    EXPECT_FALSE(cases[4].contains(Rgb8{129, 128, 128}));
}

TEST(Ellipsoid, DyadicSphereBoundaryIsExact) {
    const Ellipsoid e({128, 128, 128}, glm::dmat3(1.0), {1, 1, 1}, 10.0);
    EXPECT_TRUE(e.contains(Rgb8{138, 128, 128}));  // 100: on the boundary
    EXPECT_TRUE(e.contains(Rgb8{136, 134, 128}));  // 64 + 36 = 100: on the boundary
    EXPECT_TRUE(e.contains(Rgb8{134, 136, 128}));
    EXPECT_TRUE(e.contains(Rgb8{122, 120, 128}));   // 36 + 64
    EXPECT_FALSE(e.contains(Rgb8{139, 128, 128}));  // 121
    EXPECT_FALSE(e.contains(Rgb8{136, 135, 128}));  // 64 + 49 = 113
    EXPECT_TRUE(e.contains(Rgb8{134, 135, 128}));   // 36 + 49 = 85
    EXPECT_FALSE(e.contains(Rgb8{134, 137, 128}));  // 36 + 81 = 117
}

TEST(Ellipsoid, JsonRoundTripIsExact) {
    const Ellipsoid e({100.3, 120.7, 140.2}, rotation(0.3, -0.5, 1.1), {400.1, 100.2, 25.3},
                      2.123456789);
    const Ellipsoid back = ellipsoidFromJson(nlohmann::json::parse(toJson(e).dump()));
    EXPECT_TRUE(back == e);
    const LatticeForm& a = e.lattice();
    const LatticeForm& b = back.lattice();
    EXPECT_EQ(a.lo, b.lo);
    EXPECT_EQ(a.hi, b.hi);
    EXPECT_EQ(a.threshold, b.threshold);
    EXPECT_EQ(a.c01, b.c01);
    EXPECT_EQ(a.b2, b.b2);
}

TEST(Ellipsoid, BadJsonGivesClearErrors) {
    const nlohmann::json good = toJson(Ellipsoid({1, 2, 3}, glm::dmat3(1.0), {1, 2, 3}, 2.0));
    auto expectError = [](const nlohmann::json& j, const std::string& needle) {
        try {
            ellipsoidFromJson(j);
            ADD_FAILURE() << "accepted " << j.dump();
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    auto with = [&](const char* key, nlohmann::json v) {
        nlohmann::json j = good;
        j[key] = std::move(v);
        return j;
    };
    expectError(nlohmann::json::array(), "object");
    nlohmann::json missing = good;
    missing.erase("scale");
    expectError(missing, "scale");
    expectError(with("centre", {1, 2}), "centre");
    expectError(with("centre", {1, nullptr, 3}), "centre[1]");  // NaN serialises as null
    expectError(with("centre", {1, "2", 3}), "centre[1]");
    expectError(with("sigma2", {1, -2, 3}), "sigma2[1]");
    expectError(with("sigma2", {1, 0, 3}), "sigma2[1]");
    expectError(with("scale", -1), "scale");
    expectError(with("scale", 0), "scale");
    expectError(with("scale", nullptr), "scale");
    expectError(with("axes", {{1, 0, 0}, {0, 1, 0}}), "axes");
    expectError(with("axes", {{1, 0, 0}, {0, 1, 0}, {0, 1, 0}}), "orthonormal");
    // A number too large for a double parses as Inf in some readers; it must still be refused.
    expectError(with("scale", kInf), "scale");
}

// ---- The fit ----

TEST(Fit, RejectsBadInput) {
    const std::vector<Rgb8> s{{1, 2, 3}, {4, 5, 6}};
    EXPECT_THROW(fitEllipsoid({}, 3.0), InputError);
    EXPECT_THROW(fitEllipsoid(s, 0.0), InputError);
    EXPECT_THROW(fitEllipsoid(s, -1.0), InputError);
    EXPECT_THROW(fitEllipsoid(s, kNaN), InputError);
    EXPECT_THROW(fitEllipsoid(s, kInf), InputError);
    try {
        fitEllipsoid(s, kNaN);
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("f must be"), std::string::npos) << e.what();
    }
}

TEST(Fit, OneSampleGivesTheQuantisationSphere) {
    const std::vector<Rgb8> s{{40, 50, 60}};
    const EllipsoidFit fit = fitEllipsoid(s, 3.0);
    expectValidFit(s, fit);
    EXPECT_EQ(fit.keptCount, 1);
    EXPECT_EQ(fit.ellipsoid.centre(), glm::dvec3(40, 50, 60));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(fit.ellipsoid.sigma2()[k], kQuantisationVariance);
    EXPECT_EQ(fit.ellipsoid.scale(), 1.0);
    EXPECT_FALSE(fit.warnings.empty());
    EXPECT_FALSE(fit.ellipsoid.contains(Rgb8{41, 50, 60}));
    EXPECT_FALSE(fit.ellipsoid.contains(Rgb8{40, 50, 59}));
}

TEST(Fit, IdenticalSamples) {
    const std::vector<Rgb8> s(500, Rgb8{0, 255, 7});
    const EllipsoidFit fit = fitEllipsoid(s, 2.0);
    expectValidFit(s, fit);
    EXPECT_EQ(fit.keptCount, 500);
    EXPECT_EQ(fit.medianDistance, 0.0);
    EXPECT_EQ(fit.ellipsoid.centre(), glm::dvec3(0, 255, 7));
    EXPECT_TRUE(fit.ellipsoid.contains(Rgb8{0, 255, 7}));
    EXPECT_FALSE(fit.ellipsoid.contains(Rgb8{1, 255, 7}));
}

TEST(Fit, CollinearSamples) {
    std::vector<Rgb8> s;
    for (int t = 0; t <= 60; ++t)
        s.push_back(Rgb8{uint8_t(10 + t), uint8_t(20 + 2 * t), uint8_t(30 + 3 * t)});
    const EllipsoidFit fit = fitEllipsoid(s, 1e6);
    expectValidFit(s, fit);
    EXPECT_EQ(fit.keptCount, 61);
    EXPECT_EQ(fit.ellipsoid.centre(), glm::dvec3(40, 80, 120));
    // The two small eigenvalues are floored; the large axis is (1, 2, 3) / sqrt 14.
    EXPECT_EQ(fit.ellipsoid.sigma2()[0], kQuantisationVariance);
    EXPECT_EQ(fit.ellipsoid.sigma2()[1], kQuantisationVariance);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(1, 2, 3));
    EXPECT_NEAR(std::fabs(glm::dot(fit.ellipsoid.axes()[2], dir)), 1.0, 1e-12);
    EXPECT_GE(fit.warnings.size(), 2u);
}

TEST(Fit, CoplanarSamples) {
    std::vector<Rgb8> s;
    for (int r = 50; r < 90; r += 3)
        for (int g = 100; g < 130; g += 2) s.push_back(Rgb8{uint8_t(r), uint8_t(g), 77});
    const EllipsoidFit fit = fitEllipsoid(s, 1e6);
    expectValidFit(s, fit);
    EXPECT_EQ(fit.ellipsoid.sigma2()[0], kQuantisationVariance);
    EXPECT_GT(fit.ellipsoid.sigma2()[1], 1.0);
    EXPECT_NEAR(std::fabs(fit.ellipsoid.axes()[0][2]), 1.0, 1e-12);  // the blue axis
    EXPECT_EQ(fit.ellipsoid.centre()[2], 77.0);
}

TEST(Fit, SamplesAtZeroAnd255ReachPastTheCube) {
    // Half at black, half at white: an even count, so every median is 127.5.
    std::vector<Rgb8> s(10, Rgb8{0, 0, 0});
    s.resize(20, Rgb8{255, 255, 255});
    EllipsoidFit fit = fitEllipsoid(s, 3.0);
    expectValidFit(s, fit);
    EXPECT_EQ(fit.median, glm::dvec3(127.5));
    EXPECT_EQ(fit.ellipsoid.centre(), glm::dvec3(127.5));
    EXPECT_EQ(fit.keptCount, 20);
    // The corners of the cube: an ellipsoid that reaches past it on every side.
    std::vector<Rgb8> corners;
    for (int i = 0; i < 8; ++i)
        corners.push_back(
            Rgb8{uint8_t(i & 1 ? 255 : 0), uint8_t(i & 2 ? 255 : 0), uint8_t(i & 4 ? 255 : 0)});
    fit = fitEllipsoid(corners, 3.0);
    expectValidFit(corners, fit);
    EXPECT_EQ(fit.keptCount, 8);
    const LatticeForm& f = fit.ellipsoid.lattice();
    EXPECT_EQ(f.lo, (std::array<int32_t, 3>{0, 0, 0}));
    EXPECT_EQ(f.hi, (std::array<int32_t, 3>{255, 255, 255}));
    EXPECT_TRUE(fit.ellipsoid.contains(Rgb8{128, 128, 128}));
}

TEST(Fit, EvenCountsAndTiesInTheMedians) {
    // r: 10 10 20 20 -> 15; g: 0 0 0 100 -> 0; b: 5 6 7 8 -> 6.5.
    const std::vector<Rgb8> s{{10, 0, 5}, {10, 0, 8}, {20, 100, 6}, {20, 0, 7}};
    const EllipsoidFit fit = fitEllipsoid(s, 1e9);
    EXPECT_EQ(fit.median, glm::dvec3(15, 0, 6.5));
    std::vector<double> d;
    for (const Rgb8& c : s) d.push_back(glm::length(vec(c) - glm::dvec3(15, 0, 6.5)));
    EXPECT_EQ(fit.medianDistance, sortedMedian(d));
    EXPECT_EQ(fit.keptCount, 4);
    EXPECT_EQ(fit.ellipsoid.centre(), glm::dvec3(15, 0, 6.5));
    expectValidFit(s, fit);
}

TEST(Fit, KeepsExactlyThePointsWithinFTimesMedianDistance) {
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_int_distribution<int> any(0, 255);
    for (double f : {0.5, 1.0, 1.5, 2.0, 3.0, 4.0}) {
        std::vector<Rgb8> s;
        auto clampByte = [](double v) { return uint8_t(std::clamp(std::lround(v), 0l, 255l)); };
        for (int i = 0; i < 801; ++i)
            s.push_back(Rgb8{clampByte(150 + 12 * n(rng)), clampByte(80 + 6 * n(rng) + 3 * n(rng)),
                             clampByte(60 + 4 * n(rng))});
        for (int i = 0; i < 60; ++i)  // outliers from a careless outline
            s.push_back(Rgb8{uint8_t(any(rng)), uint8_t(any(rng)), uint8_t(any(rng))});
        const EllipsoidFit fit = fitEllipsoid(s, f);
        // The reference, computed independently.
        glm::dvec3 mu;
        for (int ch = 0; ch < 3; ++ch) {
            std::vector<double> v;
            for (const Rgb8& c : s) v.push_back(vec(c)[ch]);
            mu[ch] = sortedMedian(v);
        }
        EXPECT_EQ(fit.median, mu);
        std::vector<double> d;
        for (const Rgb8& c : s) d.push_back(glm::length(vec(c) - mu));
        const double mud = sortedMedian(d);
        EXPECT_EQ(fit.medianDistance, mud);
        int kept = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            EXPECT_EQ(bool(fit.kept[i]), d[i] <= f * mud) << "f " << f << " sample " << i;
            kept += d[i] <= f * mud;
        }
        EXPECT_EQ(fit.keptCount, kept);
        expectValidFit(s, fit);
        // s is the smallest extent: the farthest kept sample is on (or a hair inside) the surface.
        double q = 0;
        for (size_t i = 0; i < s.size(); ++i)
            if (fit.kept[i]) q = std::max(q, fit.ellipsoid.mahalanobis2(vec(s[i])));
        EXPECT_NEAR(std::sqrt(q), fit.ellipsoid.scale(), 1e-9 * fit.ellipsoid.scale());
        // The centre is the median of the kept samples.
        for (int ch = 0; ch < 3; ++ch) {
            std::vector<double> v;
            for (size_t i = 0; i < s.size(); ++i)
                if (fit.kept[i]) v.push_back(vec(s[i])[ch]);
            EXPECT_EQ(fit.ellipsoid.centre()[ch], sortedMedian(v));
        }
    }
}

TEST(Fit, RecoversAKnownEllipsoid) {
    // Every lattice point inside a rotated ellipsoid about an integer centre: the set is point
    // symmetric, so every median is the centre; the covariance of a solid ellipsoid is r^2 / 5
    // per axis, so s -> sqrt 5.
    const glm::dvec3 c(120, 100, 140);
    const glm::dmat3 R = rotation(0.4, -0.3, 0.9);
    const glm::dvec3 radii(30, 15, 8);
    const Ellipsoid truth(c, R, radii * radii, 1.0);
    std::vector<Rgb8> s;
    for (int r = 80; r <= 160; ++r)
        for (int g = 60; g <= 140; ++g)
            for (int b = 100; b <= 180; ++b)
                if (truth.mahalanobis2({double(r), double(g), double(b)}) <= 1.0)
                    s.push_back(Rgb8{uint8_t(r), uint8_t(g), uint8_t(b)});
    ASSERT_GT(s.size(), 10000u);
    const EllipsoidFit fit = fitEllipsoid(s, 1e9);
    EXPECT_EQ(fit.rejectedCount, 0);
    EXPECT_EQ(fit.ellipsoid.centre(), c);
    // Ascending eigenvalues: axis 0 pairs with radius 8, axis 2 with radius 30.
    EXPECT_NEAR(std::fabs(glm::dot(fit.ellipsoid.axes()[2], R[0])), 1.0, 1e-4);
    EXPECT_NEAR(std::fabs(glm::dot(fit.ellipsoid.axes()[1], R[1])), 1.0, 1e-3);
    EXPECT_NEAR(std::fabs(glm::dot(fit.ellipsoid.axes()[0], R[2])), 1.0, 1e-3);
    const glm::dvec3 semi = fit.ellipsoid.semiAxes();
    EXPECT_NEAR(semi[2], 30.0, 0.6);
    EXPECT_NEAR(semi[1], 15.0, 0.6);
    EXPECT_NEAR(semi[0], 8.0, 0.6);
    EXPECT_NEAR(fit.ellipsoid.scale(), std::sqrt(5.0), 0.1);
    expectValidFit(s, fit);
}

TEST(Fit, FTowardZeroAndHuge) {
    std::vector<Rgb8> s{{10, 10, 10}, {12, 10, 10}, {10, 13, 10}, {10, 10, 20}, {200, 0, 0}};
    // Huge f keeps everything.
    EllipsoidFit fit = fitEllipsoid(s, 1e300);
    EXPECT_EQ(fit.keptCount, 5);
    expectValidFit(s, fit);
    // The median (10, 10, 10) is a sample: a tiny f keeps just it.
    fit = fitEllipsoid(s, 1e-300);
    EXPECT_EQ(fit.keptCount, 1);
    EXPECT_TRUE(fit.kept[0]);
    expectValidFit(s, fit);
    // No sample at the median: a tiny f keeps nothing, which is a clear error naming f.
    const std::vector<Rgb8> t{{10, 10, 10}, {20, 10, 10}};
    try {
        fitEllipsoid(t, 1e-9);
        ADD_FAILURE() << "accepted an f that keeps nothing";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("keeps no sample"), std::string::npos) << e.what();
    }
    EXPECT_EQ(fitEllipsoid(t, 1.0).keptCount, 2);
}

TEST(Fit, MedianDistanceZeroWarns) {
    std::vector<Rgb8> s(5, Rgb8{50, 60, 70});
    s.push_back(Rgb8{51, 60, 70});
    s.push_back(Rgb8{90, 60, 70});
    const EllipsoidFit fit = fitEllipsoid(s, 1e300);
    EXPECT_EQ(fit.medianDistance, 0.0);
    EXPECT_EQ(fit.keptCount, 5);
    EXPECT_FALSE(fit.warnings.empty());
    expectValidFit(s, fit);
}

TEST(Fit, RandomDegenerateSetsStayValid) {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> any(0, 255), small(0, 2), count(1, 40);
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<Rgb8> s;
        const Rgb8 base{uint8_t(any(rng)), uint8_t(any(rng)), uint8_t(any(rng))};
        const int n = count(rng), mode = trial % 4;
        for (int i = 0; i < n; ++i) {
            auto add = [](int v, int d) { return uint8_t(std::clamp(v + d, 0, 255)); };
            const int t = small(rng) * (mode == 3 ? 100 : 1);
            switch (mode) {
                case 0:
                    s.push_back(base);
                    break;  // identical
                case 1:
                    s.push_back(Rgb8{add(base.r, t), base.g, base.b});
                    break;  // a line
                case 2:
                    s.push_back(Rgb8{add(base.r, t), add(base.g, small(rng)), base.b});
                    break;
                default:
                    s.push_back(Rgb8{add(base.r, t), add(base.g, -t), add(base.b, t)});
                    break;
            }
        }
        for (double f : {1e-6, 1.0, 3.0, 1e12}) {
            EllipsoidFit fit;
            try {
                fit = fitEllipsoid(s, f);
            } catch (const InputError& e) {
                // Only a tiny f may refuse, and then it says why.
                EXPECT_LT(f, 1.0);
                EXPECT_NE(std::string(e.what()).find("keeps no sample"), std::string::npos);
                continue;
            }
            expectValidFit(s, fit);
        }
    }
}

TEST(Fit, JsonSummary) {
    const std::vector<Rgb8> s{{10, 10, 10}, {12, 10, 10}, {10, 13, 10}, {200, 0, 0}};
    const EllipsoidFit fit = fitEllipsoid(s, 2.0);
    const nlohmann::json j = toJson(fit);
    EXPECT_EQ(j["kept"], fit.keptCount);
    EXPECT_EQ(j["rejected"], fit.rejectedCount);
    EXPECT_TRUE(ellipsoidFromJson(j["ellipsoid"]) == fit.ellipsoid);
}

}  // namespace
}  // namespace cryoatlas::segment
