// Camera paths (render/camera_path.h): frames evenly spaced by arc length however unevenly the
// points lie, each looking along its segment with an up square to it (also where the tangent is
// parallel to the scene's up), the document's checks, and a clear InputError for every
// degenerate input. Also the near plane and the attenuated headlight of the camera and shading
// that a fly-through relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "atlas/core/error.h"
#include "render/camera.h"
#include "render/camera_path.h"
#include "render/shading.h"

namespace cryoatlas::render {
namespace {

using nlohmann::json;

constexpr double kTol = 1e-12;

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double tol = kTol) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

std::string errorOf(const auto& fn) {
    try {
        fn();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
        return {};
    }
    ADD_FAILURE() << "accepted";
    return {};
}

TEST(CameraPath, FramesAreEvenlySpacedByArcLength) {
    // An L: 10 mm along x, then 30 mm along y, points placed unevenly (a repeated one too).
    const std::vector<glm::dvec3> pts = {
        {0, 0, 0}, {2, 0, 0}, {10, 0, 0}, {10, 0, 0}, {10, 30, 0}};
    EXPECT_NEAR(pathLength(pts), 40.0, kTol);
    const auto poses = samplePath(pts, 5, {0, 0, 1});
    ASSERT_EQ(poses.size(), 5u);
    const glm::dvec3 eyes[] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {10, 20, 0}, {10, 30, 0}};
    for (size_t i = 0; i < 5; ++i) {
        SCOPED_TRACE(i);
        EXPECT_NEAR(poses[i].arcMm, 10.0 * double(i), kTol);
        expectNear(poses[i].eye, eyes[i], 1e-9);
        EXPECT_NEAR(glm::length(poses[i].forward), 1.0, kTol);
        EXPECT_NEAR(glm::length(poses[i].up), 1.0, kTol);
        EXPECT_NEAR(glm::dot(poses[i].up, poses[i].forward), 0.0, kTol);
        expectNear(poses[i].up, {0, 0, 1});
    }
    expectNear(poses[0].forward, {1, 0, 0});
    // On the corner the camera looks where it goes next; after it, along the second leg.
    for (size_t i = 1; i < 5; ++i) expectNear(poses[i].forward, {0, 1, 0});
    // Consecutive eyes are equally far apart (along the path).
    const auto many = samplePath(pts, 81, {0, 0, 1});
    for (size_t i = 1; i < many.size(); ++i)
        EXPECT_NEAR(many[i].arcMm - many[i - 1].arcMm, 0.5, 1e-12);
    expectNear(many.back().eye, pts.back());
}

TEST(CameraPath, OneFrameIsTheFirstPointLookingAlongTheFirstSegment) {
    const auto poses = samplePath({{1, 2, 3}, {1, 2, 3}, {1, 5, 3}}, 1, {0, 0, 1});
    ASSERT_EQ(poses.size(), 1u);
    expectNear(poses[0].eye, {1, 2, 3});
    expectNear(poses[0].forward, {0, 1, 0});
}

TEST(CameraPath, UpIsMadeSquareToTheTangent) {
    // Climbing at 45 degrees: up [0, 0, 1] tilts back to stay square to the path.
    const auto poses = samplePath({{0, 0, 0}, {0, 10, 10}}, 3, {0, 0, 1});
    const double h = std::sqrt(0.5);
    for (const auto& p : poses) {
        expectNear(p.forward, {0, h, h});
        expectNear(p.up, {0, -h, h});
    }
}

TEST(CameraPath, ATangentParallelToUpKeepsTheLastUpOrTakesAnAxisAcross) {
    // Straight up from the start: no earlier frame, so the axis least aligned with +z stands in.
    auto poses = samplePath({{0, 0, 0}, {0, 0, 10}}, 3, {0, 0, 1});
    for (const auto& p : poses) {
        EXPECT_NEAR(glm::length(p.up), 1.0, kTol);
        EXPECT_NEAR(glm::dot(p.up, p.forward), 0.0, kTol);
        expectNear(p.up, {1, 0, 0});
    }
    // Along y, then straight up (along the scene's up): the camera pitches up, so its up turns
    // to where it came from, -y, and the picture does not spin.
    poses = samplePath({{0, 0, 0}, {0, 10, 0}, {0, 10, 10}}, 5, {0, 0, 1});
    ASSERT_EQ(poses.size(), 5u);
    expectNear(poses[0].up, {0, 0, 1});
    for (size_t i = 2; i < 5; ++i) {
        expectNear(poses[i].forward, {0, 0, 1});
        expectNear(poses[i].up, {0, -1, 0});
    }
    // Along x, then along x + z, then straight up: the last up, square to the new tangent.
    poses = samplePath({{0, 0, 0}, {10, 0, 0}, {20, 0, 10}, {20, 0, 30}}, 31, {0, 0, 1});
    const glm::dvec3 last = poses.back().up;
    EXPECT_NEAR(glm::dot(last, poses.back().forward), 0.0, kTol);
    EXPECT_NEAR(glm::length(last), 1.0, kTol);
    EXPECT_LT(last.x, -0.99);  // tilted back, never flipped to +x
    // Every pose makes a valid camera.
    for (const auto& p : poses) EXPECT_NO_THROW(Camera(cameraAt(CameraSpec{}, p), Box{}, 8, 8));
}

TEST(CameraPath, CameraAtKeepsTheSceneCamerasOtherSettings) {
    CameraSpec base;
    base.fovYDeg = 95.0;
    base.nearMm = 2.5;
    base.view = View::Left;
    const auto poses = samplePath({{0, 0, 0}, {10, 0, 0}}, 2, {0, 0, 1});
    const CameraSpec c = cameraAt(base, poses[1]);
    EXPECT_EQ(c.view, View::None);
    EXPECT_EQ(c.fovYDeg, 95.0);
    EXPECT_EQ(c.nearMm, 2.5);
    expectNear(c.eye, {10, 0, 0});
    expectNear(c.lookAt - c.eye, {1, 0, 0});
    const Camera cam(c, Box{}, 16, 16);
    expectNear(cam.forward(), {1, 0, 0});
    expectNear(cam.up(), {0, 0, 1});
}

TEST(CameraPath, DegenerateInputsAreRefused) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(errorOf([] { samplePath({{0, 0, 0}}, 3, {0, 0, 1}); }).find("at least 2 points"),
              std::string::npos);
    EXPECT_NE(errorOf([] { samplePath({}, 3, {0, 0, 1}); }).find("at least 2 points"),
              std::string::npos);
    EXPECT_NE(errorOf([] { samplePath({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, 3, {0, 0, 1}); })
                  .find("length is zero"),
              std::string::npos);
    EXPECT_NE(errorOf([] { samplePath({{0, 0, 0}, {1, 0, 0}}, 0, {0, 0, 1}); }).find("frames"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { samplePath({{0, 0, 0}, {nan, 0, 0}}, 2, {0, 0, 1}); })
                  .find("points[1]"),
              std::string::npos);
    EXPECT_NE(errorOf([] { samplePath({{0, 0, 0}, {1, 0, 0}}, 2, {0, 0, 0}); }).find("up"),
              std::string::npos);
}

json pathDoc() {
    return {{"format", "cryoatlas-path-1"},
            {"points", {{0, 0, 0}, {0, 10, 0}}},
            {"frames", 3}};
}

TEST(CameraPath, DocumentsParseAndBadOnesNameTheirField) {
    const CameraPath p = cameraPathFromJson(pathDoc(), "path.json");
    ASSERT_EQ(p.points.size(), 2u);
    expectNear(p.points[1], {0, 10, 0});
    EXPECT_EQ(p.frames, 3);

    struct Case {
        const char* label;
        json patch;
        const char* says;
    };
    const std::vector<Case> cases = {
        {"format", {{"format", "cryoatlas-path-2"}}, "format"},
        {"one point", {{"points", {{0, 0, 0}}}}, "points"},
        {"no points", {{"points", json::array()}}, "points"},
        {"short point", {{"points", {{0, 0}, {1, 1, 1}}}}, "points"},
        {"zero length", {{"points", {{5, 5, 5}, {5, 5, 5}}}}, "every point is the same"},
        {"frames 0", {{"frames", 0}}, "frames"},
        {"frames 1.5", {{"frames", 1.5}}, "frames"},
        {"unknown key", {{"speed", 3}}, "speed"},
        {"nan", {{"points", {{0, 0, 0}, {0, std::numeric_limits<double>::quiet_NaN(), 0}}}},
         "points[1][1]"},
    };
    for (const Case& c : cases) {
        json doc = pathDoc();
        doc.merge_patch(c.patch);
        const std::string m = errorOf([&] { cameraPathFromJson(doc, "path.json"); });
        EXPECT_EQ(m.rfind("path.json: ", 0), 0u) << c.label << ": " << m;
        EXPECT_NE(m.find(c.says), std::string::npos) << c.label << ": " << m;
    }
    json missing = pathDoc();
    missing.erase("frames");
    EXPECT_NE(errorOf([&] { cameraPathFromJson(missing, "path.json"); }).find("frames"),
              std::string::npos);
}

TEST(NearPlane, RaysStartOnAPlaneInFrontOfTheEye) {
    CameraSpec s;
    s.view = View::None;
    s.eye = {0, 0, 0};
    s.lookAt = {0, 10, 0};
    s.fovYDeg = 90.0;
    s.nearMm = 4.0;
    const Camera c(s, Box{}, 64, 64);
    for (const auto& [px, py] : {std::pair{32.0, 32.0}, {0.0, 0.0}, {64.0, 17.0}, {5.5, 60.0}}) {
        const Ray r = c.ray(px, py);
        expectNear(r.origin, s.eye);  // t still measures from the eye
        // The start lies on the plane y = 4.
        EXPECT_NEAR((r.origin + r.tMin * r.dir).y, 4.0, 1e-12) << px << "," << py;
    }
    s.nearMm = 0.0;
    EXPECT_EQ(Camera(s, Box{}, 8, 8).ray(1, 2).tMin, 0.0);
    s.nearMm = -1.0;
    EXPECT_NE(errorOf([&] { Camera(s, Box{}, 8, 8); }).find("camera.near_mm"), std::string::npos);
    s.nearMm = std::numeric_limits<double>::infinity();
    EXPECT_NE(errorOf([&] { Camera(s, Box{}, 8, 8); }).find("camera.near_mm"), std::string::npos);
    // Orthographic: the plane is near mm in front of the eye plane.
    s.nearMm = 3.0;
    s.projection = Projection::Orthographic;
    s.heightMm = 10.0;
    EXPECT_EQ(Camera(s, Box{}, 8, 8).ray(1, 2).tMin, 3.0);
}

TEST(Headlight, AttenuationFallsWithTheInverseSquareSoftenedAtTheEye) {
    Light l;
    l.ambient = 0.1;
    l.diffuse = 0.6;
    l.specular = 0.2;
    const glm::dvec3 albedo(0.5), n(0, 0, -1), dir(0, 0, 1);
    // Facing the headlight head on: diffuse 1 and specular 1 before attenuation.
    const glm::dvec3 plain = shadePhong(l, albedo, n, dir, 30.0);
    expectNear(plain, glm::dvec3(0.5 * (0.1 + 0.6) + 0.2));
    EXPECT_EQ(plain, shadePhong(l, albedo, n, dir));  // no attenuation: the distance is unused
    l.attenuationMm = 10.0;
    for (double d : {0.0, 5.0, 10.0, 30.0}) {
        const double f = 1.0 / (1.0 + (d / 10.0) * (d / 10.0));
        expectNear(shadePhong(l, albedo, n, dir, d), glm::dvec3(0.5 * (0.1 + f * 0.6) + f * 0.2));
    }
    // Far away only the ambient term is left.
    expectNear(shadePhong(l, albedo, n, dir, 1e9), glm::dvec3(0.05), 1e-9);
}

}  // namespace
}  // namespace cryoatlas::render
