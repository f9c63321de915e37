#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <random>

#include "atlas/core/error.h"
#include "ingest/registration.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

std::vector<LandmarkPair> pairsThrough(const glm::dmat4& t, const std::vector<glm::dvec3>& pts,
                                       double noise = 0.0, uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);
    std::vector<LandmarkPair> out;
    for (size_t i = 0; i < pts.size(); ++i) {
        glm::dvec3 f = glm::dvec3(t * glm::dvec4(pts[i], 1.0));
        if (noise > 0) f += glm::dvec3(n(rng), n(rng), n(rng));
        out.push_back({std::to_string(i), pts[i], f});
    }
    return out;
}

const std::vector<glm::dvec3> kPoints = {{10, 20, 5},  {150, 30, 12},  {80, 140, 40},
                                         {30, 90, 90}, {120, 110, 70}, {60, 60, 20}};

void expectMatrixNear(const glm::dmat4& a, const glm::dmat4& b, double tol) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_NEAR(a[c][r], b[c][r], tol) << "at [" << c << "][" << r << "]";
}

TEST(Registration, RecoversTranslationScaleExactly) {
    glm::dmat4 t(1.0);
    t[0][0] = t[1][1] = 1.0417;  // the VH CT's in-plane scale, say
    t[3] = glm::dvec4(-12.5, 7.25, 3.0, 1.0);
    const auto r = fitLandmarks(pairsThrough(t, kPoints), TransformModel::TranslationScale);
    expectMatrixNear(r.fixedFromMoving, t, 1e-9);
    EXPECT_LT(r.rmsMm, 1e-9);
}

TEST(Registration, RecoversSimilarityExactly) {
    glm::dmat4 t = glm::translate(glm::dmat4(1.0), glm::dvec3(5, -3, 200));
    t = glm::rotate(t, 0.7, glm::normalize(glm::dvec3(1, 2, 3)));
    t = glm::scale(t, glm::dvec3(0.66));
    const auto r = fitLandmarks(pairsThrough(t, kPoints), TransformModel::Similarity);
    expectMatrixNear(r.fixedFromMoving, t, 1e-9);
    EXPECT_LT(r.rmsMm, 1e-9);
}

TEST(Registration, RecoversAffineExactly) {
    glm::dmat4 t(1.0);
    t[0] = {1.1, 0.05, -0.02, 0};
    t[1] = {0.03, 0.95, 0.01, 0};
    t[2] = {0.0, 0.1, 1.5, 0};
    t[3] = {1e3, -2e3, 17, 1};
    const auto r = fitLandmarks(pairsThrough(t, kPoints), TransformModel::Affine);
    expectMatrixNear(r.fixedFromMoving, t, 1e-9);
    EXPECT_LT(r.rmsMm, 1e-9);
}

TEST(Registration, ReportsResidualsAndRmsWithNoise) {
    glm::dmat4 t = glm::translate(glm::dmat4(1.0), glm::dvec3(3, 4, 5));
    const auto r = fitLandmarks(pairsThrough(t, kPoints, 0.5), TransformModel::Similarity);
    ASSERT_EQ(r.residualsMm.size(), kPoints.size());
    double sum = 0;
    for (double e : r.residualsMm) sum += e * e;
    EXPECT_NEAR(r.rmsMm, std::sqrt(sum / double(kPoints.size())), 1e-12);
    // 0.5 mm per axis noise, 7 of 18 dof used: RMS of order 0.5 * sqrt(3 * 11 / 18).
    EXPECT_GT(r.rmsMm, 0.2);
    EXPECT_LT(r.rmsMm, 1.5);
}

TEST(Registration, RefusesTooFewOrDegenerateLandmarks) {
    const glm::dmat4 id(1.0);
    EXPECT_THROW(fitLandmarks(pairsThrough(id, {{1, 2, 3}}), TransformModel::TranslationScale),
                 InputError);
    EXPECT_THROW(
        fitLandmarks(pairsThrough(id, {{1, 2, 3}, {1, 2, 9}}), TransformModel::TranslationScale),
        InputError);  // coincide in x-y
    EXPECT_THROW(fitLandmarks(pairsThrough(id, {{0, 0, 0}, {1, 1, 1}}), TransformModel::Similarity),
                 InputError);
    EXPECT_THROW(fitLandmarks(pairsThrough(id, {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {5, 5, 5}}),
                              TransformModel::Similarity),
                 InputError);  // collinear
    EXPECT_THROW(
        fitLandmarks(pairsThrough(id, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {3, 2, 0}}),
                     TransformModel::Affine),
        InputError);  // coplanar
    std::vector<LandmarkPair> bad = pairsThrough(id, kPoints);
    bad[2].fixed.x = std::nan("");
    EXPECT_THROW(fitLandmarks(bad, TransformModel::Affine), InputError);
}

TEST(Registration, ReadsLandmarkFilesAndRejectsBadOnes) {
    test::TempDir dir;
    test::writeFile(
        dir / "ok.json",
        R"({"units": "mm", "pairs": [{"name": "a", "moving": [1,2,3], "fixed": [4,5,6]}]})");
    const LandmarkSet s = readLandmarkFile(dir / "ok.json");
    EXPECT_EQ(s.units, LandmarkUnits::Millimetre);
    ASSERT_EQ(s.pairs.size(), 1u);
    EXPECT_EQ(s.pairs[0].name, "a");
    EXPECT_DOUBLE_EQ(s.pairs[0].fixed.z, 6.0);
    test::writeFile(dir / "bad1.json", R"({"pairs": [{"moving": [1,2], "fixed": [4,5,6]}]})");
    test::writeFile(dir / "bad2.json", R"({"units": "inch", "pairs": []})");
    test::writeFile(dir / "bad3.json", R"({"pairs": [)");
    test::writeFile(dir / "bad4.json", R"({"pairs": [{"moving": [1,2,"x"], "fixed": [4,5,6]}]})");
    for (const char* f : {"bad1.json", "bad2.json", "bad3.json", "bad4.json", "missing.json"})
        EXPECT_THROW(readLandmarkFile(dir / f), InputError) << f;
    EXPECT_EQ(parseTransformModel("translation-scale"), TransformModel::TranslationScale);
    EXPECT_THROW(parseTransformModel("rigid"), InputError);
}

}  // namespace
}  // namespace cryoatlas::ingest
