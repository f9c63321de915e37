// Analytic shapes of the synthetic phantom, in world millimetres, and the painting order that
// turns a list of them into a label field. The generator rasterises these shapes, and tests and
// benchmarks use the same functions for exact ground truth (which object owns a point, where a
// ray first meets a surface), so everything here is a pure function of its inputs.
//
// Shapes:
//   ellipsoid       |u| <= 1 with u = diag(1/r) R^T (p - c); R maps local axes to world.
//   superellipsoid  Barr's inside-outside function in the same local frame,
//                   F(u) = (|ux|^(2/e2) + |uy|^(2/e2))^(e2/e1) + |uz|^(2/e1) <= 1, with
//                   0.1 <= e1, e2 <= 1 (rounded boxes to ellipsoids). In that range the shape is
//                   convex and contains the local unit ball, which culling and ray bracketing
//                   rely on.
//   torus_segment   the points within minorRadius of a circular arc (radius majorRadius, in the
//                   local x-y plane, angles angleStart .. angleStart + angleSpan from local x
//                   toward local y): a curved tube with round end caps. Its distance is exact.
//   shell           outer ellipsoid minus inner ellipsoid (the skin).
//
// Most queries go through the gauge G of a convex shape (G = 1 on the surface, homogeneous of
// degree 1 in u). Because the shape contains the local unit ball, G is 1/rMin-Lipschitz in world
// mm, which gives conservative inside/outside tests for whole balls (classifyBall) and the
// bracketing that ray queries need. Ray hits on ellipsoids solve the quadratic exactly (in the
// numerically careful form that starts from the point of closest approach); superellipsoids use
// the convexity of G along the ray (minimise, then bisect); tori use sphere tracing on the exact
// distance and then bisection. Every function here is pure and thread-safe.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace cryoatlas::ingest {

enum class ShapeType { Ellipsoid, Superellipsoid, TorusSegment, Shell };

/// One analytic shape. Build it with the make* functions below, which validate the parameters
/// and precompute the world-to-local maps; the fields are public so that code can read them.
struct Shape {
    ShapeType type = ShapeType::Ellipsoid;
    glm::dvec3 centre{0.0};       ///< mm; for a torus segment the centre of its circle
    glm::dmat3 rotation{1.0};     ///< local to world (columns are the local axes)
    glm::dvec3 radii{1.0};        ///< mm, semi-axes (ellipsoid, superellipsoid, shell outer)
    double e1 = 1.0, e2 = 1.0;    ///< superellipsoid exponents (e1 along local z, e2 in x-y)
    double majorRadius = 0.0;     ///< torus segment: arc radius, mm
    double minorRadius = 0.0;     ///< torus segment: tube radius, mm
    double angleStart = 0.0;      ///< torus segment: radians from local x toward local y
    double angleSpan = 0.0;       ///< torus segment: radians, in (0, 2 pi)
    glm::dvec3 innerCentre{0.0};  ///< shell: inner ellipsoid
    glm::dmat3 innerRotation{1.0};
    glm::dvec3 innerRadii{1.0};

    // Precomputed by the make* functions.
    glm::dmat3 unitFromWorld{1.0};       ///< diag(1/radii) R^T (torus: R^T)
    glm::dmat3 innerUnitFromWorld{1.0};  ///< shell inner ellipsoid
    double lipschitz = 1.0;              ///< 1 / smallest radius: bound on |grad G| in 1/mm
    double innerLipschitz = 1.0;
    glm::dvec3 arcStartLocal{0.0};  ///< torus segment: arc end points, local frame
    glm::dvec3 arcEndLocal{0.0};
};

/// Ellipsoid with semi-axes `radiiMm` along the columns of `rotation`. Throws InputError unless
/// the radii are finite and > 0 and the rotation is orthonormal with determinant +1.
Shape makeEllipsoid(const glm::dvec3& centreMm, const glm::dvec3& radiiMm,
                    const glm::dmat3& rotation = glm::dmat3(1.0));
/// Superellipsoid; e1 (local z) and e2 (local x-y) must lie in [0.1, 1]. Throws InputError.
Shape makeSuperellipsoid(const glm::dvec3& centreMm, const glm::dvec3& radiiMm, double e1,
                         double e2, const glm::dmat3& rotation = glm::dmat3(1.0));
/// Round-capped tube around an arc in the local x-y plane. Needs 0 < minorRadius < majorRadius
/// and 0 < angleSpan < 2 pi (radians). Throws InputError.
Shape makeTorusSegment(const glm::dvec3& centreMm, const glm::dmat3& rotation, double majorRadiusMm,
                       double minorRadiusMm, double angleStartRad, double angleSpanRad);
/// Outer ellipsoid minus inner ellipsoid; both must be ellipsoids (InputError otherwise).
Shape makeShell(const Shape& outer, const Shape& inner);

/// Rotation (local to world) from angles in degrees applied about world x, then y, then z.
glm::dmat3 rotationFromEulerDeg(double xDeg, double yDeg, double zDeg);

/// True when p (mm) is inside or on the surface. Pure, thread-safe.
bool contains(const Shape& shape, const glm::dvec3& pMm);

/// Approximate signed distance in mm, negative inside. Pure, thread-safe. Exact for spheres and
/// torus segments; for ellipsoids and superellipsoids the first-order estimate (G - 1) / |grad G|
/// (exact on the surface, accurate near it, same sign as the true distance everywhere); for a shell
/// max(d_outer, -d_inner). Its sign always agrees with contains() away from the surface.
double signedDistance(const Shape& shape, const glm::dvec3& pMm);

/// Outward unit normal of the implicit function's gradient at p (mm); meaningful near the
/// surface. Pure, thread-safe. For a shell, the normal of whichever surface is nearer (pointing out
/// of the shell).
glm::dvec3 normal(const Shape& shape, const glm::dvec3& pMm);

/// Where a ball relative to a shape lies, conservatively: Inside and Outside are certain, and
/// Straddles means "could be either".
enum class BallClass { Outside, Inside, Straddles };
/// Classifies the ball of `radiusMm` around `centreMm`. Conservative by a relative margin of
/// 1e-9, so contains() agrees with an Inside/Outside answer at every point of the ball.
BallClass classifyBall(const Shape& shape, const glm::dvec3& centreMm, double radiusMm);

/// The smallest t in [tMin, tMax] at which origin + t dir lies on the surface, or nothing. `dir`
/// must be a unit vector, so t is in mm. From outside this is the entry point; from inside it is
/// the exit. A tangent touch counts as a hit. Accurate to about 1e-9 mm (ellipsoids: to rounding).
/// Torus segments may miss a grazing contact less than about 1e-9 mm deep. Pure, thread-safe.
std::optional<double> firstHit(const Shape& shape, const glm::dvec3& originMm,
                               const glm::dvec3& dir, double tMin, double tMax);

/// Analytic volume in mm^3 (shell: outer minus inner, assuming inner lies inside outer; torus
/// segment: pi r^2 R span + 4/3 pi r^3, exact for r < R and a span that keeps the caps apart).
double shapeVolume(const Shape& shape);

/// Axis-aligned bounding box in world mm (conservative, usually tight). Pure, thread-safe.
struct BoundsMm {
    glm::dvec3 lo{0.0}, hi{0.0};
};
BoundsMm shapeBounds(const Shape& shape);

/// "ellipsoid", "superellipsoid", "torus_segment", "shell" (the phantom.json "type").
const char* shapeTypeName(ShapeType type);

/// One painted object of the phantom: label = index in the list + 1.
struct PhantomObject {
    int label = 0;
    std::string name;
    std::string tissue;
    Shape shape;
    bool thin = false;  ///< thinner than 5 voxels somewhere at the default size
};

/// The label of the last object (in list order) that contains p, or 0 (background). This is the
/// painting order of the phantom. Pure, thread-safe.
int labelAt(const std::vector<PhantomObject>& objects, const glm::dvec3& pMm);

/// The phantom.json entry of an object: label, name, tissue, type, parameters in mm (rotation as
/// a row-major 3x3 matrix, local to world), thin and volumeMm3.
nlohmann::json objectToJson(const PhantomObject& object);
/// Shape from one phantom.json object entry. Throws InputError naming the field.
Shape shapeFromJson(const nlohmann::json& entry);
/// Objects from a phantom.json document (its "objects") or from the array itself. Labels must be
/// 1, 2, ... in order. Round-trips objectToJson exactly. Throws InputError naming the entry.
std::vector<PhantomObject> objectsFromJson(const nlohmann::json& json);

}  // namespace cryoatlas::ingest
