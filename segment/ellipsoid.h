// The colour ellipsoid of DESIGN.md section 3 and its robust fit (after Schiemann, Tiede and
// Höhne). An ellipsoid is {x : (x - m)^T Sigma^-1 (x - m) <= s^2} in 8-bit RGB units, stored as
// its centre m, the eigen-decomposition of Sigma (orthonormal axes, eigenvalues sigma2) and the
// uniform extent s.
//
// The fit: mu = component-wise median of all samples, d_i = |c_i - mu| (Euclidean), mu_d =
// median of the d_i, R = {c_i : d_i <= f mu_d}; the centre m is the component-wise median of R,
// Sigma the covariance of R about m (divided by |R|, which only rescales s), eigenvalues floored
// (below), and s the largest Mahalanobis distance of a point of R (at least 1). Medians of an
// even count are the mean of the two middle values. Medians and the floors were chosen because a
// curator's outline always catches a few wrong voxels (medians ignore them) and because outlines
// on flat colours give degenerate sets (floors keep the ellipsoid a real, finite ellipsoid).
//
// Eigenvalue floors: first 1/12, the variance of the uniform rounding error of an 8-bit value
// (so one sample, or identical samples, give a small sphere of radius sqrt(1/12) ~ 0.29 about
// the sample); then 1e-8 times the largest eigenvalue, which bounds the condition number of Sigma
// at 1e8 (for fitted sets the first floor always dominates, since no 8-bit variance exceeds
// 127.5^2).
//
// Membership of 8-bit triples ("the lattice form"): classification needs a membership that two
// different code paths (the 256^3 bit table and direct SIMD evaluation) compute identically. So
// membership of an integer triple is defined once, exactly, in integers: inside an integer box
// (the ellipsoid's bounding box clipped to [0,255]^3) and P(x - o) <= T, where P is the quadratic
// form scaled by a power of two and rounded to integers with every partial sum below 2^52. Any
// evaluation order, in int64 or in double (with or without FMA), then gives the same answer bit
// for bit. The rounding is relative 2^-49 of the form's range (none at all for dyadic forms,
// such as a sphere of integer radius about an integer centre), so it moves the boundary far
// less than the 8-bit quantisation; the fit nudges s up until every kept sample is a member.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "atlas/core/volume.h"

namespace cryoatlas::segment {

/// The exact integer membership form of an ellipsoid on the 8-bit lattice (see the file
/// comment). With u = x - origin: P(u) = c00 u0^2 + c11 u1^2 + c22 u2^2 + c01 u0 u1 + c02 u0 u2
/// + c12 u1 u2 + b0 u0 + b1 u1 + b2 u2, and x is a member iff lo <= x <= hi (per channel) and
/// P(u) <= threshold. |every partial sum| < 2^52 for x in the box, so doubles evaluate it exactly.
struct LatticeForm {
    std::array<int32_t, 3> lo{1, 1, 1};  ///< inclusive box, in [0,255]; empty when lo > hi
    std::array<int32_t, 3> hi{0, 0, 0};
    std::array<int32_t, 3> origin{0, 0, 0};
    int64_t c00 = 0, c11 = 0, c22 = 0, c01 = 0, c02 = 0, c12 = 0;
    int64_t b0 = 0, b1 = 0, b2 = 0;
    int64_t threshold = -1;

    bool empty() const { return lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]; }
    /// P(u) in exact int64 arithmetic (u relative to origin, x inside the box).
    int64_t evaluate(int64_t u0, int64_t u1, int64_t u2) const {
        return u0 * (c00 * u0 + c01 * u1 + c02 * u2 + b0) + u1 * (c11 * u1 + c12 * u2 + b1) +
               u2 * (c22 * u2 + b2);
    }
    /// Membership of the integer triple (r, g, b), each in [0, 255]. Pure, thread-safe.
    bool contains(int r, int g, int b) const {
        if (r < lo[0] || r > hi[0] || g < lo[1] || g > hi[1] || b < lo[2] || b > hi[2])
            return false;
        return evaluate(r - origin[0], g - origin[1], b - origin[2]) <= threshold;
    }
};

/// The eigenvalue floor from 8-bit quantisation: 1/12, units squared.
inline constexpr double kQuantisationVariance = 1.0 / 12.0;
/// The relative eigenvalue floor: 1e-8 times the largest eigenvalue (condition number <= 1e8).
inline constexpr double kRelativeEigenFloor = 1e-8;

/// An ellipsoid in RGB space, {x : (x - m)^T Sigma^-1 (x - m) <= s^2}, 8-bit units. Immutable
/// once built; the constructor validates and precomputes the quadratic form and the lattice form.
class Ellipsoid {
public:
    /// A sphere of radius 1 at the origin (a valid placeholder).
    Ellipsoid();
    /// centre m (each |m_i| <= 1e6), axes (orthonormal columns, within 1e-6), sigma2 (eigenvalues
    /// of Sigma along those axes, each finite in [1e-12, 1e12], min >=
    /// kRelativeEigenFloor * max, i.e. condition number <= 1e8),
    /// scale s (finite, in (0, 1e6]). Throws InputError naming the bad parameter otherwise.
    Ellipsoid(const glm::dvec3& centre, const glm::dmat3& axes, const glm::dvec3& sigma2,
              double scale);

    const glm::dvec3& centre() const { return mCentre; }
    /// Orthonormal eigenvectors of Sigma, as columns.
    const glm::dmat3& axes() const { return mAxes; }
    /// Eigenvalues of Sigma along axes(), 8-bit units squared.
    const glm::dvec3& sigma2() const { return mSigma2; }
    /// The uniform extent s (dimensionless, in Mahalanobis units).
    double scale() const { return mScale; }
    /// Sigma^-1 (symmetric), 1 / (8-bit units squared).
    const glm::dmat3& inverseCovariance() const { return mInverse; }
    /// Sigma (symmetric), 8-bit units squared.
    glm::dmat3 covariance() const;
    /// Semi-axis lengths s * sqrt(sigma2), 8-bit units.
    glm::dvec3 semiAxes() const;

    /// (x - m)^T Sigma^-1 (x - m) for any point, in double (sum over the axes of
    /// (axis . (x - m))^2 / sigma2). Pure, thread-safe.
    double mahalanobis2(const glm::dvec3& x) const;
    /// Continuous membership: mahalanobis2(x) <= s^2.
    bool contains(const glm::dvec3& x) const { return mahalanobis2(x) <= mScale * mScale; }
    /// Membership of an 8-bit triple, by the exact lattice form (what classification uses).
    bool contains(const Rgb8& c) const { return mLattice.contains(c.r, c.g, c.b); }
    /// The exact integer form behind contains(Rgb8).
    const LatticeForm& lattice() const { return mLattice; }

    /// Bitwise equality of the defining parameters.
    friend bool operator==(const Ellipsoid& a, const Ellipsoid& b) {
        return a.mCentre == b.mCentre && a.mAxes == b.mAxes && a.mSigma2 == b.mSigma2 &&
               a.mScale == b.mScale;
    }

private:
    glm::dvec3 mCentre{0.0};
    glm::dmat3 mAxes{1.0};
    glm::dvec3 mSigma2{1.0};
    double mScale = 1.0;
    glm::dmat3 mInverse{1.0};
    LatticeForm mLattice;
};

/// {"centre": [r,g,b], "axes": [[axis 0], [axis 1], [axis 2]], "sigma2": [..3], "scale": s}.
/// Doubles round-trip exactly.
nlohmann::json toJson(const Ellipsoid& e);
/// Inverse of toJson. Throws InputError naming the missing or bad field (NaN, Inf, negative,
/// wrong length, non-orthonormal axes).
Ellipsoid ellipsoidFromJson(const nlohmann::json& j);

/// The result of fitEllipsoid, with what a curator needs to judge f.
struct EllipsoidFit {
    Ellipsoid ellipsoid;
    std::vector<bool> kept;       ///< per input sample, in input order: in R
    glm::dvec3 median{0.0};       ///< mu, the component-wise median of all samples
    double medianDistance = 0.0;  ///< mu_d, the median of |c_i - mu|
    double f = 0.0;               ///< the f used
    double limit = 0.0;           ///< f * mu_d: samples with d_i <= limit are kept
    int keptCount = 0;
    int rejectedCount = 0;
    /// Degenerate cases that the fit repaired, e.g. "degenerate: eigenvalue 0 floored ...".
    std::vector<std::string> warnings;
};

/// The robust fit of DESIGN.md section 3 (see the file comment). samples: 8-bit triples, at
/// least one; f: finite and > 0 (2 to 4 works well; a huge f keeps every sample unless mu_d is 0).
/// Throws InputError on an empty sample set or a bad f. Deterministic; single-threaded, O(n).
/// Every kept sample satisfies both ellipsoid.contains(Rgb8) and contains(dvec3).
EllipsoidFit fitEllipsoid(const std::vector<Rgb8>& samples, double f);

/// The median of `values` (mean of the two middle values for an even count). Reorders values.
/// Throws UsageError when empty.
double median(std::vector<double>& values);

/// A summary for `fit --out`: {"ellipsoid", "median", "median_distance", "f", "limit",
/// "kept", "rejected", "warnings"}.
nlohmann::json toJson(const EllipsoidFit& fit);

}  // namespace cryoatlas::segment
