// Analytic phantom shapes: membership, distance, normals, ray hits and JSON round trips. See
// phantom_shapes.h for the shape definitions and why the gauge function drives the queries.
#include "ingest/phantom_shapes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "atlas/core/error.h"

namespace cryoatlas::ingest {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kMinExponent = 0.1;
constexpr double kMaxExponent = 1.0;
// Ray root finding stops when the bracket is this narrow (mm, for a unit direction).
constexpr double kRayTolerance = 1e-10;
// Sphere tracing on the torus never steps less than this (mm): a hit whose chord is shorter
// (penetration below ~1e-9 mm for tubes thicker than 1 mm) may be missed.
constexpr double kTorusMinStep = 1e-4;

std::string num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

void requirePositive(double v, const std::string& what) {
    if (!std::isfinite(v) || v <= 0.0)
        throw InputError("phantom shape: " + what + " must be finite and > 0 mm, got " + num(v));
}

void requireFinite(const glm::dvec3& v, const std::string& what) {
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(v[a]))
            throw InputError("phantom shape: " + what + " must be finite on every axis");
}

void requireRotation(const glm::dmat3& r, const std::string& what) {
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(r[c][k]))
                throw InputError("phantom shape: " + what + " must be finite");
    const glm::dmat3 e = glm::transpose(r) * r;
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k)
            if (std::abs(e[c][k] - (c == k ? 1.0 : 0.0)) > 1e-9)
                throw InputError("phantom shape: " + what +
                                 " must be orthonormal (R^T R = I within 1e-9)");
    if (glm::determinant(r) <= 0.0)
        throw InputError("phantom shape: " + what + " must be a rotation (determinant +1)");
}

glm::dmat3 unitMap(const glm::dvec3& radii, const glm::dmat3& rotation) {
    glm::dmat3 m = glm::transpose(rotation);  // world -> local
    // Row i of the local map is scaled by 1/radii[i] (glm stores columns: m[col][row]).
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) m[c][r] /= radii[r];
    return m;
}

double minComponent(const glm::dvec3& v) { return std::min(v.x, std::min(v.y, v.z)); }

// m * v and m^T * v written out: these run per sub-voxel sample, and glm's operator* is not
// always inlined.
inline glm::dvec3 mul(const glm::dmat3& m, const glm::dvec3& v) {
    return {m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z,
            m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
            m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z};
}
inline glm::dvec3 mulTransposed(const glm::dmat3& m, const glm::dvec3& v) {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}
inline double dot3(const glm::dvec3& a, const glm::dvec3& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// Gauge of Barr's superellipsoid at local unit coordinates u (1 on the surface), computed on
// u / max|u_i| so that no power overflows.
double superGauge(const glm::dvec3& u, double e1, double e2) {
    const double ax = std::abs(u.x), ay = std::abs(u.y), az = std::abs(u.z);
    const double m = std::max(ax, std::max(ay, az));
    if (m == 0.0) return 0.0;
    const double vx = ax / m, vy = ay / m, vz = az / m;
    const double a = std::pow(vx, 2.0 / e2) + std::pow(vy, 2.0 / e2);
    const double f = std::pow(a, e2 / e1) + std::pow(vz, 2.0 / e1);
    return m * std::pow(f, 0.5 * e1);
}

// Gradient of the superellipsoid gauge with respect to u (homogeneous of degree 0).
glm::dvec3 superGaugeGradient(const glm::dvec3& u, double e1, double e2) {
    const double ax = std::abs(u.x), ay = std::abs(u.y), az = std::abs(u.z);
    const double m = std::max(ax, std::max(ay, az));
    if (m == 0.0) return glm::dvec3(0.0, 0.0, 1.0);
    const double vx = ax / m, vy = ay / m, vz = az / m;
    const double a = std::pow(vx, 2.0 / e2) + std::pow(vy, 2.0 / e2);
    const double f = std::pow(a, e2 / e1) + std::pow(vz, 2.0 / e1);
    const double fPart = std::pow(f, 0.5 * e1 - 1.0);
    const double aPart = a > 0.0 ? std::pow(a, e2 / e1 - 1.0) : 0.0;
    const auto sgn = [](double x) { return x < 0.0 ? -1.0 : 1.0; };
    glm::dvec3 g;
    g.x = vx > 0.0 ? fPart * aPart * std::pow(vx, 2.0 / e2 - 1.0) * sgn(u.x) : 0.0;
    g.y = vy > 0.0 ? fPart * aPart * std::pow(vy, 2.0 / e2 - 1.0) * sgn(u.y) : 0.0;
    g.z = vz > 0.0 ? fPart * std::pow(vz, 2.0 / e1 - 1.0) * sgn(u.z) : 0.0;
    return g;
}

// World-space gradient of the gauge: d/dp G(M (p - c)) = M^T grad_u G.
glm::dvec3 convexGaugeGradient(const glm::dmat3& unitFromWorld, const glm::dvec3& u, bool super,
                               double e1, double e2) {
    glm::dvec3 gu;
    if (super) {
        gu = superGaugeGradient(u, e1, e2);
    } else {
        const double len = glm::length(u);
        gu = len > 0.0 ? u / len : glm::dvec3(0.0, 0.0, 1.0);
    }
    return mulTransposed(unitFromWorld, gu);
}

double convexSignedDistance(const glm::dvec3& centre, const glm::dmat3& unitFromWorld,
                            const glm::dvec3& radii, bool super, double e1, double e2,
                            const glm::dvec3& p) {
    const glm::dvec3 u = unitFromWorld * (p - centre);
    const double g = super ? superGauge(u, e1, e2) : glm::length(u);
    if (g == 0.0) return -minComponent(radii);
    const double grad = glm::length(convexGaugeGradient(unitFromWorld, u, super, e1, e2));
    return (g - 1.0) / grad;
}

// Distance from p to the arc (mm); optionally the closest arc point in the local frame.
double arcDistance(const Shape& s, const glm::dvec3& p, glm::dvec3* closest = nullptr) {
    const glm::dvec3 q = mul(s.unitFromWorld, p - s.centre);  // local frame (rotation only)
    double rel = std::atan2(q.y, q.x) - s.angleStart;
    rel -= kTwoPi * std::floor(rel / kTwoPi);
    if (rel <= s.angleSpan) {
        if (closest) {
            const double phi = s.angleStart + rel;
            *closest =
                glm::dvec3(s.majorRadius * std::cos(phi), s.majorRadius * std::sin(phi), 0.0);
        }
        return std::hypot(std::hypot(q.x, q.y) - s.majorRadius, q.z);
    }
    const double d0 = glm::length(q - s.arcStartLocal), d1 = glm::length(q - s.arcEndLocal);
    if (closest) *closest = d0 <= d1 ? s.arcStartLocal : s.arcEndLocal;
    return std::min(d0, d1);
}

// Ball of radius rho around p against the ellipsoid |M (p - c)| <= 1. With u = M (p - c) and
// |d| <= rho: |u + M d|^2 = |u|^2 + 2 (M^T u).d + |M d|^2, so the exact bounds
// |u|^2 - 2 |M^T u| rho  <=  |u + M d|^2  <=  |u|^2 + 2 |M^T u| rho + (rho L)^2
// use the local gradient and stay tight for elongated ellipsoids.
BallClass classifyEllipsoidBall(const glm::dvec3& centre, const glm::dmat3& unitFromWorld,
                                double lipschitz, const glm::dvec3& p, double rho) {
    const glm::dvec3 u = mul(unitFromWorld, p - centre);
    const double uu = dot3(u, u);
    const glm::dvec3 g = mulTransposed(unitFromWorld, u);
    const double lin = 2.0 * std::sqrt(dot3(g, g)) * rho * (1.0 + 1e-9);
    const double quad = rho * lipschitz * rho * lipschitz * (1.0 + 1e-9);
    if (uu - lin > 1.0 + 1e-9) return BallClass::Outside;
    if (uu + lin + quad < 1.0 - 1e-9) return BallClass::Inside;
    return BallClass::Straddles;
}

// Superellipsoid: G is convex, so G(p + d) >= G(p) - |grad G(p)| rho (outside test), and
// 1/rMin-Lipschitz, so G(p + d) <= G(p) + rho / rMin (inside test).
BallClass classifySuperBall(const Shape& s, const glm::dvec3& p, double rho) {
    const glm::dvec3 u = mul(s.unitFromWorld, p - s.centre);
    const double slackIn = rho * s.lipschitz * (1.0 + 1e-9) + 1e-9;
    // The shape lies between the unit ball and the unit cube of u, and the ball maps into a
    // ball of radius rho / rMin: decide without powers where that is enough.
    const double maxAbs = std::max(std::abs(u.x), std::max(std::abs(u.y), std::abs(u.z)));
    if (maxAbs - slackIn > 1.0) return BallClass::Outside;
    if (std::sqrt(dot3(u, u)) + slackIn < 1.0) return BallClass::Inside;
    const double g = superGauge(u, s.e1, s.e2);
    if (g + slackIn < 1.0) return BallClass::Inside;
    if (g - slackIn > 1.0) return BallClass::Outside;  // |grad G| <= 1 / rMin
    if (g > 1.0) {
        const double grad = glm::length(convexGaugeGradient(s.unitFromWorld, u, true, s.e1, s.e2));
        if (g - grad * rho * (1.0 + 1e-9) > 1.0 + 1e-9) return BallClass::Outside;
    }
    return BallClass::Straddles;
}

// Parameter interval where |U0 + t D|^2 <= r2, from the point of closest approach (accurate
// for far origins and near-tangent rays).
std::optional<std::array<double, 2>> quadraticInterval(const glm::dvec3& u0, const glm::dvec3& d,
                                                       double r2) {
    const double a = glm::dot(d, d);
    if (!(a > 0.0)) return std::nullopt;
    const double tc = -glm::dot(u0, d) / a;
    const glm::dvec3 uc = u0 + tc * d;
    const double h = r2 - glm::dot(uc, uc);
    if (h < 0.0) return std::nullopt;
    const double s = std::sqrt(h / a);
    return std::array<double, 2>{tc - s, tc + s};
}

std::optional<std::array<double, 2>> ellipsoidInterval(const glm::dvec3& centre,
                                                       const glm::dmat3& unitFromWorld,
                                                       const glm::dvec3& o, const glm::dvec3& d) {
    return quadraticInterval(unitFromWorld * (o - centre), unitFromWorld * d, 1.0);
}

std::optional<double> firstInRange(const std::array<double, 2>& iv, double tMin, double tMax) {
    if (iv[0] >= tMin && iv[0] <= tMax) return iv[0];
    if (iv[1] >= tMin && iv[1] <= tMax) return iv[1];
    return std::nullopt;
}

// Bisection on a bracket where f(inside end) <= 0 < f(outside end) (or the reverse for exits).
template <typename F>
double bisectSign(F&& f, double a, double b, bool aPositive) {
    for (int it = 0; it < 200; ++it) {
        if (std::abs(b - a) <= kRayTolerance * std::max(1.0, 1e-6 * std::abs(a))) break;
        const double m = 0.5 * (a + b);
        if (m == a || m == b) break;
        const bool positive = f(m) > 0.0;
        if (positive == aPositive)
            a = m;
        else
            b = m;
    }
    return 0.5 * (a + b);
}

std::optional<double> superFirstHit(const Shape& s, const glm::dvec3& o, const glm::dvec3& dir,
                                    double tMin, double tMax) {
    const glm::dvec3 u0 = s.unitFromWorld * (o - s.centre);
    const glm::dvec3 du = s.unitFromWorld * dir;
    // The superellipsoid lies inside the unit cube, hence inside the ball of radius sqrt(3).
    const auto bound = quadraticInterval(u0, du, 3.0 * (1.0 + 1e-9));
    if (!bound) return std::nullopt;
    const double lo = std::max(tMin, (*bound)[0]), hi = std::min(tMax, (*bound)[1]);
    if (!(lo <= hi)) return std::nullopt;
    const auto h = [&](double t) { return superGauge(u0 + t * du, s.e1, s.e2) - 1.0; };
    const auto slope = [&](double t) {
        return glm::dot(superGaugeGradient(u0 + t * du, s.e1, s.e2), du);
    };
    const double hLo = h(lo);
    if (hLo == 0.0) return lo;
    if (hLo < 0.0) {  // inside: the first crossing is the exit
        const double hHi = h(hi);
        if (hHi < 0.0) return std::nullopt;
        return bisectSign(h, lo, hi, false);
    }
    // Outside: h is convex along the ray, so look for an inside point while bisecting on the
    // sign of h' towards the minimiser; none there means the ray misses (or only grazes).
    if (slope(lo) >= 0.0) return std::nullopt;
    double a = lo, b = hi;
    std::optional<double> inside;
    if (h(hi) <= 0.0) inside = hi;
    for (int it = 0; it < 200 && !inside; ++it) {
        const double m = 0.5 * (a + b);
        if (m == a || m == b) break;
        if (h(m) <= 0.0) {
            inside = m;
            break;
        }
        if (slope(m) < 0.0)
            a = m;
        else
            b = m;
        if (b - a <= 1e-15 * std::max(1.0, std::abs(a))) break;
    }
    if (!inside) return std::nullopt;
    return bisectSign(h, lo, *inside, true);
}

std::optional<double> torusFirstHit(const Shape& s, const glm::dvec3& o, const glm::dvec3& dir,
                                    double tMin, double tMax) {
    const double dirLen = glm::length(dir);
    if (!(dirLen > 0.0)) return std::nullopt;
    const double boundR = (s.majorRadius + s.minorRadius) * (1.0 + 1e-9) + 1e-9;
    const auto bound = quadraticInterval(o - s.centre, dir, boundR * boundR);
    if (!bound) return std::nullopt;
    const double lo = std::max(tMin, (*bound)[0]), hi = std::min(tMax, (*bound)[1]);
    if (!(lo <= hi)) return std::nullopt;
    const auto sd = [&](double t) { return arcDistance(s, o + t * dir) - s.minorRadius; };
    double t = lo, d = sd(t);
    if (d == 0.0) return t;
    const bool startPositive = d > 0.0;
    // |sd| never exceeds the true distance to the surface (exact outside, a lower bound inside),
    // so a step of |sd| cannot jump over a crossing.
    for (int it = 0; it < 10'000'000; ++it) {
        double tn = t + std::max(std::abs(d), kTorusMinStep) / dirLen;
        if (tn > hi) tn = hi;
        const double dn = sd(tn);
        if (dn == 0.0) return tn;
        if ((dn > 0.0) != startPositive) return bisectSign(sd, t, tn, startPositive);
        if (tn >= hi) return std::nullopt;
        t = tn;
        d = dn;
    }
    return std::nullopt;
}

glm::dvec3 toVec3(const nlohmann::json& v, const std::string& what) {
    if (!v.is_array() || v.size() != 3)
        throw InputError("phantom.json: " + what + " must be an array of 3 numbers");
    glm::dvec3 r;
    for (int i = 0; i < 3; ++i) {
        if (!v[size_t(i)].is_number())
            throw InputError("phantom.json: " + what + " must be an array of 3 numbers");
        r[i] = v[size_t(i)].get<double>();
        if (!std::isfinite(r[i])) throw InputError("phantom.json: " + what + " must be finite");
    }
    return r;
}

nlohmann::json vecJson(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

nlohmann::json rotationJson(const glm::dmat3& r) {
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) rows.push_back({r[0][i], r[1][i], r[2][i]});
    return rows;
}

glm::dmat3 rotationFromJson(const nlohmann::json& entry, const std::string& what) {
    if (!entry.contains("rotation")) return glm::dmat3(1.0);
    const auto& rows = entry["rotation"];
    if (!rows.is_array() || rows.size() != 3)
        throw InputError("phantom.json: " + what + ".rotation must be 3 rows of 3 numbers");
    glm::dmat3 r;
    for (int i = 0; i < 3; ++i) {
        const glm::dvec3 row = toVec3(rows[size_t(i)], what + ".rotation row");
        for (int j = 0; j < 3; ++j) r[j][i] = row[j];
    }
    return r;
}

double numberField(const nlohmann::json& entry, const char* key, const std::string& what) {
    if (!entry.contains(key) || !entry[key].is_number())
        throw InputError("phantom.json: " + what + " needs a number '" + key + "'");
    return entry[key].get<double>();
}

const nlohmann::json& field(const nlohmann::json& entry, const char* key, const std::string& what) {
    if (!entry.is_object() || !entry.contains(key))
        throw InputError("phantom.json: " + what + " needs a field '" + key + "'");
    return entry[key];
}

Shape ellipsoidFromJson(const nlohmann::json& e, const std::string& what) {
    return makeEllipsoid(toVec3(field(e, "centre", what), what + ".centre"),
                         toVec3(field(e, "radii", what), what + ".radii"),
                         rotationFromJson(e, what));
}

nlohmann::json ellipsoidJson(const glm::dvec3& c, const glm::dvec3& r, const glm::dmat3& rot) {
    return {{"centre", vecJson(c)}, {"radii", vecJson(r)}, {"rotation", rotationJson(rot)}};
}

}  // namespace

Shape makeEllipsoid(const glm::dvec3& centreMm, const glm::dvec3& radiiMm,
                    const glm::dmat3& rotation) {
    requireFinite(centreMm, "ellipsoid centre");
    for (int a = 0; a < 3; ++a) requirePositive(radiiMm[a], "ellipsoid radius");
    requireRotation(rotation, "ellipsoid rotation");
    Shape s;
    s.type = ShapeType::Ellipsoid;
    s.centre = centreMm;
    s.radii = radiiMm;
    s.rotation = rotation;
    s.unitFromWorld = unitMap(radiiMm, rotation);
    s.lipschitz = 1.0 / minComponent(radiiMm);
    return s;
}

Shape makeSuperellipsoid(const glm::dvec3& centreMm, const glm::dvec3& radiiMm, double e1,
                         double e2, const glm::dmat3& rotation) {
    for (double e : {e1, e2})
        if (!std::isfinite(e) || e < kMinExponent || e > kMaxExponent)
            throw InputError("phantom shape: superellipsoid exponents must lie in [0.1, 1], got " +
                             num(e));
    Shape s = makeEllipsoid(centreMm, radiiMm, rotation);
    s.type = ShapeType::Superellipsoid;
    s.e1 = e1;
    s.e2 = e2;
    return s;
}

Shape makeTorusSegment(const glm::dvec3& centreMm, const glm::dmat3& rotation, double majorRadiusMm,
                       double minorRadiusMm, double angleStartRad, double angleSpanRad) {
    requireFinite(centreMm, "torus segment centre");
    requireRotation(rotation, "torus segment rotation");
    requirePositive(majorRadiusMm, "torus segment majorRadius");
    requirePositive(minorRadiusMm, "torus segment minorRadius");
    if (minorRadiusMm >= majorRadiusMm)
        throw InputError("phantom shape: torus segment minorRadius (" + num(minorRadiusMm) +
                         ") must be smaller than majorRadius (" + num(majorRadiusMm) + ")");
    if (!std::isfinite(angleStartRad))
        throw InputError("phantom shape: torus segment angleStartRad must be finite");
    if (!std::isfinite(angleSpanRad) || angleSpanRad <= 0.0 || angleSpanRad >= kTwoPi)
        throw InputError("phantom shape: torus segment angleSpanRad must lie in (0, 2 pi), got " +
                         num(angleSpanRad));
    Shape s;
    s.type = ShapeType::TorusSegment;
    s.centre = centreMm;
    s.rotation = rotation;
    s.majorRadius = majorRadiusMm;
    s.minorRadius = minorRadiusMm;
    s.angleStart = angleStartRad;
    s.angleSpan = angleSpanRad;
    s.radii =
        glm::dvec3(majorRadiusMm + minorRadiusMm, majorRadiusMm + minorRadiusMm, minorRadiusMm);
    s.unitFromWorld = glm::transpose(rotation);
    s.lipschitz = 1.0;
    const double a1 = angleStartRad + angleSpanRad;
    s.arcStartLocal = glm::dvec3(majorRadiusMm * std::cos(angleStartRad),
                                 majorRadiusMm * std::sin(angleStartRad), 0.0);
    s.arcEndLocal = glm::dvec3(majorRadiusMm * std::cos(a1), majorRadiusMm * std::sin(a1), 0.0);
    return s;
}

Shape makeShell(const Shape& outer, const Shape& inner) {
    if (outer.type != ShapeType::Ellipsoid || inner.type != ShapeType::Ellipsoid)
        throw InputError("phantom shape: a shell is the difference of two ellipsoids");
    Shape s = outer;
    s.type = ShapeType::Shell;
    s.innerCentre = inner.centre;
    s.innerRotation = inner.rotation;
    s.innerRadii = inner.radii;
    s.innerUnitFromWorld = inner.unitFromWorld;
    s.innerLipschitz = inner.lipschitz;
    return s;
}

glm::dmat3 rotationFromEulerDeg(double xDeg, double yDeg, double zDeg) {
    const double k = kPi / 180.0;
    const double cx = std::cos(xDeg * k), sx = std::sin(xDeg * k);
    const double cy = std::cos(yDeg * k), sy = std::sin(yDeg * k);
    const double cz = std::cos(zDeg * k), sz = std::sin(zDeg * k);
    // glm matrices are column-major: m[col][row].
    glm::dmat3 rx(1.0), ry(1.0), rz(1.0);
    rx[1][1] = cx;
    rx[2][1] = -sx;
    rx[1][2] = sx;
    rx[2][2] = cx;
    ry[0][0] = cy;
    ry[2][0] = sy;
    ry[0][2] = -sy;
    ry[2][2] = cy;
    rz[0][0] = cz;
    rz[1][0] = -sz;
    rz[0][1] = sz;
    rz[1][1] = cz;
    return rz * ry * rx;
}

bool contains(const Shape& s, const glm::dvec3& p) {
    switch (s.type) {
        case ShapeType::Ellipsoid: {
            const glm::dvec3 u = mul(s.unitFromWorld, p - s.centre);
            return dot3(u, u) <= 1.0;
        }
        case ShapeType::Superellipsoid: {
            // The shape lies between the unit ball and the unit cube of u; only the points in
            // between need the powers.
            const glm::dvec3 u = mul(s.unitFromWorld, p - s.centre);
            const double ax = std::abs(u.x), ay = std::abs(u.y), az = std::abs(u.z);
            if (ax > 1.0 || ay > 1.0 || az > 1.0) return false;
            if (dot3(u, u) <= 1.0) return true;
            const double a = std::pow(ax, 2.0 / s.e2) + std::pow(ay, 2.0 / s.e2);
            return std::pow(a, s.e2 / s.e1) + std::pow(az, 2.0 / s.e1) <= 1.0;
        }
        case ShapeType::TorusSegment:
            return arcDistance(s, p) <= s.minorRadius;
        case ShapeType::Shell: {
            const glm::dvec3 u = mul(s.unitFromWorld, p - s.centre);
            if (dot3(u, u) > 1.0) return false;
            const glm::dvec3 v = mul(s.innerUnitFromWorld, p - s.innerCentre);
            return dot3(v, v) > 1.0;
        }
    }
    return false;
}

double signedDistance(const Shape& s, const glm::dvec3& p) {
    switch (s.type) {
        case ShapeType::Ellipsoid:
        case ShapeType::Superellipsoid:
            return convexSignedDistance(s.centre, s.unitFromWorld, s.radii,
                                        s.type == ShapeType::Superellipsoid, s.e1, s.e2, p);
        case ShapeType::TorusSegment:
            return arcDistance(s, p) - s.minorRadius;
        case ShapeType::Shell: {
            const double outer =
                convexSignedDistance(s.centre, s.unitFromWorld, s.radii, false, 1, 1, p);
            const double inner = convexSignedDistance(s.innerCentre, s.innerUnitFromWorld,
                                                      s.innerRadii, false, 1, 1, p);
            return std::max(outer, -inner);
        }
    }
    return 0.0;
}

glm::dvec3 normal(const Shape& s, const glm::dvec3& p) {
    const auto unit = [](const glm::dvec3& v) {
        const double len = glm::length(v);
        return len > 0.0 ? v / len : glm::dvec3(0.0, 0.0, 1.0);
    };
    switch (s.type) {
        case ShapeType::Ellipsoid:
        case ShapeType::Superellipsoid: {
            const glm::dvec3 u = s.unitFromWorld * (p - s.centre);
            return unit(convexGaugeGradient(s.unitFromWorld, u, s.type == ShapeType::Superellipsoid,
                                            s.e1, s.e2));
        }
        case ShapeType::TorusSegment: {
            glm::dvec3 closest;
            arcDistance(s, p, &closest);
            const glm::dvec3 q = s.unitFromWorld * (p - s.centre);
            return unit(s.rotation * (q - closest));
        }
        case ShapeType::Shell: {
            const double outer =
                convexSignedDistance(s.centre, s.unitFromWorld, s.radii, false, 1, 1, p);
            const double inner = convexSignedDistance(s.innerCentre, s.innerUnitFromWorld,
                                                      s.innerRadii, false, 1, 1, p);
            if (std::abs(outer) <= std::abs(inner)) {
                const glm::dvec3 u = s.unitFromWorld * (p - s.centre);
                return unit(convexGaugeGradient(s.unitFromWorld, u, false, 1, 1));
            }
            const glm::dvec3 v = s.innerUnitFromWorld * (p - s.innerCentre);
            return -unit(convexGaugeGradient(s.innerUnitFromWorld, v, false, 1, 1));
        }
    }
    return glm::dvec3(0.0, 0.0, 1.0);
}

BallClass classifyBall(const Shape& s, const glm::dvec3& c, double radius) {
    switch (s.type) {
        case ShapeType::Ellipsoid:
            return classifyEllipsoidBall(s.centre, s.unitFromWorld, s.lipschitz, c, radius);
        case ShapeType::Superellipsoid:
            return classifySuperBall(s, c, radius);
        case ShapeType::TorusSegment: {
            const double sd = arcDistance(s, c) - s.minorRadius;
            const double slack = radius * (1.0 + 1e-9) + 1e-9 * (s.majorRadius + s.minorRadius);
            if (sd > slack) return BallClass::Outside;
            if (sd < -slack) return BallClass::Inside;
            return BallClass::Straddles;
        }
        case ShapeType::Shell: {
            const BallClass outer =
                classifyEllipsoidBall(s.centre, s.unitFromWorld, s.lipschitz, c, radius);
            if (outer == BallClass::Outside) return BallClass::Outside;
            const BallClass inner = classifyEllipsoidBall(s.innerCentre, s.innerUnitFromWorld,
                                                          s.innerLipschitz, c, radius);
            if (inner == BallClass::Inside) return BallClass::Outside;
            if (outer == BallClass::Inside && inner == BallClass::Outside) return BallClass::Inside;
            return BallClass::Straddles;
        }
    }
    return BallClass::Straddles;
}

std::optional<double> firstHit(const Shape& s, const glm::dvec3& origin, const glm::dvec3& dir,
                               double tMin, double tMax) {
    if (!(tMin <= tMax)) return std::nullopt;
    switch (s.type) {
        case ShapeType::Ellipsoid: {
            const auto iv = ellipsoidInterval(s.centre, s.unitFromWorld, origin, dir);
            if (!iv) return std::nullopt;
            return firstInRange(*iv, tMin, tMax);
        }
        case ShapeType::Superellipsoid:
            return superFirstHit(s, origin, dir, tMin, tMax);
        case ShapeType::TorusSegment:
            return torusFirstHit(s, origin, dir, tMin, tMax);
        case ShapeType::Shell: {
            const auto outer = ellipsoidInterval(s.centre, s.unitFromWorld, origin, dir);
            if (!outer) return std::nullopt;
            const auto inner = ellipsoidInterval(s.innerCentre, s.innerUnitFromWorld, origin, dir);
            // A crossing of the outer surface counts where it is not inside the inner ellipsoid;
            // a crossing of the inner surface counts where it is inside the outer one.
            std::optional<double> best;
            const auto consider = [&](double t, bool valid) {
                if (valid && t >= tMin && t <= tMax && (!best || t < *best)) best = t;
            };
            for (double t : *outer) consider(t, !inner || !(t > (*inner)[0] && t < (*inner)[1]));
            if (inner)
                for (double t : *inner) consider(t, t >= (*outer)[0] && t <= (*outer)[1]);
            return best;
        }
    }
    return std::nullopt;
}

double shapeVolume(const Shape& s) {
    switch (s.type) {
        case ShapeType::Ellipsoid:
            return 4.0 / 3.0 * kPi * s.radii.x * s.radii.y * s.radii.z;
        case ShapeType::Superellipsoid:
            // Jaklic et al.: V = 2 a b c e1 e2 B(e1/2 + 1, e1) B(e2/2, e2/2).
            return 2.0 * s.radii.x * s.radii.y * s.radii.z * s.e1 * s.e2 *
                   std::beta(0.5 * s.e1 + 1.0, s.e1) * std::beta(0.5 * s.e2, 0.5 * s.e2);
        case ShapeType::TorusSegment:
            return kPi * s.minorRadius * s.minorRadius * s.majorRadius * s.angleSpan +
                   4.0 / 3.0 * kPi * std::pow(s.minorRadius, 3);
        case ShapeType::Shell:
            return 4.0 / 3.0 * kPi *
                   (s.radii.x * s.radii.y * s.radii.z -
                    s.innerRadii.x * s.innerRadii.y * s.innerRadii.z);
    }
    return 0.0;
}

BoundsMm shapeBounds(const Shape& s) {
    const auto box = [](const glm::dvec3& c, const glm::dmat3& r, const glm::dvec3& half,
                        bool ellipsoid) {
        glm::dvec3 h;
        for (int i = 0; i < 3; ++i) {
            double sum = 0.0, sq = 0.0;
            for (int j = 0; j < 3; ++j) {
                sum += std::abs(r[j][i]) * half[j];
                sq += r[j][i] * r[j][i] * half[j] * half[j];
            }
            h[i] = ellipsoid ? std::sqrt(sq) : sum;
        }
        return BoundsMm{c - h, c + h};
    };
    switch (s.type) {
        case ShapeType::Ellipsoid:
        case ShapeType::Shell:
            return box(s.centre, s.rotation, s.radii, true);
        case ShapeType::Superellipsoid:
            return box(s.centre, s.rotation, s.radii, false);
        case ShapeType::TorusSegment: {
            // Bounds of the arc in its plane: its end points and any axis crossings it spans.
            glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-lo);
            const auto add = [&](double a) {
                const glm::dvec2 q(s.majorRadius * std::cos(a), s.majorRadius * std::sin(a));
                lo = glm::min(lo, q);
                hi = glm::max(hi, q);
            };
            add(s.angleStart);
            add(s.angleStart + s.angleSpan);
            for (int k = 0; k < 4; ++k) {
                double rel = k * 0.5 * kPi - s.angleStart;
                rel -= kTwoPi * std::floor(rel / kTwoPi);
                if (rel <= s.angleSpan) add(s.angleStart + rel);
            }
            const double r = s.minorRadius;
            const glm::dvec3 localCentre(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), 0.0);
            const glm::dvec3 half(0.5 * (hi.x - lo.x) + r, 0.5 * (hi.y - lo.y) + r, r);
            return box(s.centre + s.rotation * localCentre, s.rotation, half, false);
        }
    }
    return {};
}

const char* shapeTypeName(ShapeType type) {
    switch (type) {
        case ShapeType::Ellipsoid:
            return "ellipsoid";
        case ShapeType::Superellipsoid:
            return "superellipsoid";
        case ShapeType::TorusSegment:
            return "torus_segment";
        case ShapeType::Shell:
            return "shell";
    }
    return "unknown";
}

int labelAt(const std::vector<PhantomObject>& objects, const glm::dvec3& p) {
    for (size_t i = objects.size(); i-- > 0;)
        if (contains(objects[i].shape, p)) return objects[i].label;
    return 0;
}

nlohmann::json objectToJson(const PhantomObject& o) {
    const Shape& s = o.shape;
    nlohmann::json j = {{"label", o.label},
                        {"name", o.name},
                        {"tissue", o.tissue},
                        {"type", shapeTypeName(s.type)}};
    switch (s.type) {
        case ShapeType::Ellipsoid:
            j.update(ellipsoidJson(s.centre, s.radii, s.rotation));
            break;
        case ShapeType::Superellipsoid:
            j.update(ellipsoidJson(s.centre, s.radii, s.rotation));
            j["exponents"] = {s.e1, s.e2};
            break;
        case ShapeType::TorusSegment:
            j["centre"] = vecJson(s.centre);
            j["rotation"] = rotationJson(s.rotation);
            j["majorRadius"] = s.majorRadius;
            j["minorRadius"] = s.minorRadius;
            j["angleStartRad"] = s.angleStart;
            j["angleSpanRad"] = s.angleSpan;
            j["caps"] = "round";
            break;
        case ShapeType::Shell:
            j["outer"] = ellipsoidJson(s.centre, s.radii, s.rotation);
            j["inner"] = ellipsoidJson(s.innerCentre, s.innerRadii, s.innerRotation);
            break;
    }
    j["thin"] = o.thin;
    j["volumeMm3"] = shapeVolume(s);
    return j;
}

Shape shapeFromJson(const nlohmann::json& e) {
    const std::string name = e.is_object() && e.contains("name") && e["name"].is_string()
                                 ? e["name"].get<std::string>()
                                 : std::string("?");
    const std::string what = "object '" + name + "'";
    const auto& typeField = field(e, "type", what);
    if (!typeField.is_string())
        throw InputError("phantom.json: " + what +
                         ".type must be one of ellipsoid, superellipsoid, torus_segment, shell");
    const std::string type = typeField.get<std::string>();
    try {
        if (type == "ellipsoid") return ellipsoidFromJson(e, what);
        if (type == "superellipsoid") {
            const auto& ex = field(e, "exponents", what);
            if (!ex.is_array() || ex.size() != 2 || !ex[0].is_number() || !ex[1].is_number())
                throw InputError("phantom.json: " + what + ".exponents must be [e1, e2]");
            return makeSuperellipsoid(toVec3(field(e, "centre", what), what + ".centre"),
                                      toVec3(field(e, "radii", what), what + ".radii"),
                                      ex[0].get<double>(), ex[1].get<double>(),
                                      rotationFromJson(e, what));
        }
        if (type == "torus_segment")
            return makeTorusSegment(
                toVec3(field(e, "centre", what), what + ".centre"), rotationFromJson(e, what),
                numberField(e, "majorRadius", what), numberField(e, "minorRadius", what),
                numberField(e, "angleStartRad", what), numberField(e, "angleSpanRad", what));
        if (type == "shell")
            return makeShell(ellipsoidFromJson(field(e, "outer", what), what + ".outer"),
                             ellipsoidFromJson(field(e, "inner", what), what + ".inner"));
    } catch (const InputError& err) {
        const std::string msg = err.what();
        if (msg.rfind("phantom.json", 0) == 0) throw;
        throw InputError("phantom.json: " + what + ": " + msg);
    }
    throw InputError("phantom.json: " + what + ".type '" + type +
                     "' is not one of ellipsoid, superellipsoid, torus_segment, shell");
}

std::vector<PhantomObject> objectsFromJson(const nlohmann::json& json) {
    const nlohmann::json* list = &json;
    if (json.is_object()) {
        if (!json.contains("objects")) throw InputError("phantom.json: needs an 'objects' array");
        list = &json["objects"];
    }
    if (!list->is_array()) throw InputError("phantom.json: 'objects' must be an array");
    std::vector<PhantomObject> out;
    out.reserve(list->size());
    for (size_t i = 0; i < list->size(); ++i) {
        const auto& e = (*list)[i];
        const std::string what = "objects[" + std::to_string(i) + "]";
        if (!e.is_object()) throw InputError("phantom.json: " + what + " must be an object");
        PhantomObject o;
        const auto& label = field(e, "label", what);
        if (!label.is_number_integer() || label.get<int64_t>() != int64_t(i + 1))
            throw InputError("phantom.json: " + what + ".label must be " + std::to_string(i + 1) +
                             " (labels are 1, 2, ... in painting order)");
        o.label = int(i + 1);
        const auto& name = field(e, "name", what);
        const auto& tissue = field(e, "tissue", what);
        if (!name.is_string() || !tissue.is_string())
            throw InputError("phantom.json: " + what + ".name and .tissue must be strings");
        o.name = name.get<std::string>();
        o.tissue = tissue.get<std::string>();
        if (e.contains("thin")) {
            if (!e["thin"].is_boolean())
                throw InputError("phantom.json: " + what + ".thin must be true or false");
            o.thin = e["thin"].get<bool>();
        }
        o.shape = shapeFromJson(e);
        out.push_back(std::move(o));
    }
    if (out.size() > 255)
        throw InputError("phantom.json: at most 255 objects fit 8-bit labels, got " +
                         std::to_string(out.size()));
    return out;
}

}  // namespace cryoatlas::ingest
