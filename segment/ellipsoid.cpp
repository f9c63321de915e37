// The ellipsoid, its exact lattice form and the robust fit; see ellipsoid.h for the method.
#include "segment/ellipsoid.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Eigenvalues>

#include "atlas/core/error.h"
#include "atlas/core/text.h"

namespace cryoatlas::segment {

namespace {

std::string vecText(const glm::dvec3& v) {
    std::string s = "[";
    s += text::formatNumber(v[0]);
    s += ", ";
    s += text::formatNumber(v[1]);
    s += ", ";
    s += text::formatNumber(v[2]);
    s += "]";
    return s;
}

bool finite3(const glm::dvec3& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// The exact integer form (ellipsoid.h). Every quantity is a function of the defining doubles
// only, so a JSON round trip rebuilds the same form bit for bit.
LatticeForm makeLattice(const glm::dvec3& m, const glm::dmat3& axes, const glm::dvec3& sigma2,
                        double s, const glm::dmat3& inverse) {
    LatticeForm form;
    std::array<int32_t, 3> lo{}, hi{};
    for (int i = 0; i < 3; ++i) {
        double var = 0.0;  // Sigma_ii
        for (int k = 0; k < 3; ++k) var += axes[k][i] * axes[k][i] * sigma2[k];
        const double semi = s * std::sqrt(var);
        // A generous margin: the box only has to contain the rounded form's members, which lie
        // within a relative 2^-50 of the real ellipsoid.
        const double margin = 1e-7 * (semi + std::fabs(m[i])) + 1e-7;
        const double l = std::clamp(std::ceil(m[i] - semi - margin), -1.0, 256.0);
        const double h = std::clamp(std::floor(m[i] + semi + margin), -1.0, 256.0);
        lo[i] = std::max(0, int32_t(l));
        hi[i] = std::min(255, int32_t(h));
        if (lo[i] > hi[i]) return form;  // no 8-bit triple: the default form is empty
    }
    form.lo = lo;
    form.hi = hi;
    glm::dvec3 d;  // centre relative to the integer origin
    double extent[3];
    for (int i = 0; i < 3; ++i) {
        form.origin[i] =
            std::clamp(int32_t(std::lround(std::clamp(m[i], -1.0, 256.0))), lo[i], hi[i]);
        d[i] = m[i] - form.origin[i];
        extent[i] = std::max(1.0, double(std::max(form.origin[i] - lo[i], hi[i] - form.origin[i])));
    }
    // Q(u) = u^T A u - 2 (A d)^T u + (d^T A d - s^2) <= 0.
    const glm::dmat3& a = inverse;
    const glm::dvec3 ad = a * d;
    const double quad[6] = {a[0][0], a[1][1], a[2][2], 2.0 * a[0][1], 2.0 * a[0][2], 2.0 * a[1][2]};
    const double lin[3] = {-2.0 * ad[0], -2.0 * ad[1], -2.0 * ad[2]};
    double dAd = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double p = glm::dot(axes[k], d);
        dAd += p * p / sigma2[k];
    }
    const double konst = dAd - s * s;
    const double bound =
        std::fabs(quad[0]) * extent[0] * extent[0] + std::fabs(quad[1]) * extent[1] * extent[1] +
        std::fabs(quad[2]) * extent[2] * extent[2] + std::fabs(quad[3]) * extent[0] * extent[1] +
        std::fabs(quad[4]) * extent[0] * extent[2] + std::fabs(quad[5]) * extent[1] * extent[2] +
        std::fabs(lin[0]) * extent[0] + std::fabs(lin[1]) * extent[1] +
        std::fabs(lin[2]) * extent[2];
    // 0.99 leaves room for the rounding of each coefficient (at most 0.5 * 6 * 255^2 + ...). A
    // power of two, so forms with dyadic coefficients (a sphere of radius 10) are not rounded
    // at all and their boundary points stay members exactly.
    int exponent = 0;
    std::frexp(0.99 * std::ldexp(1.0, 52) / bound, &exponent);
    const double scale = std::ldexp(1.0, exponent - 1);
    auto q = [&](double v) { return int64_t(std::llround(v * scale)); };
    form.c00 = q(quad[0]);
    form.c11 = q(quad[1]);
    form.c22 = q(quad[2]);
    form.c01 = q(quad[3]);
    form.c02 = q(quad[4]);
    form.c12 = q(quad[5]);
    form.b0 = q(lin[0]);
    form.b1 = q(lin[1]);
    form.b2 = q(lin[2]);
    // P <= -scale * konst; a threshold beyond +-2^53 is equivalent to +-2^53 since |P| < 2^52.
    const double t =
        std::clamp(std::floor(-konst * scale), -std::ldexp(1.0, 53), std::ldexp(1.0, 53));
    form.threshold = int64_t(t);
    return form;
}

}  // namespace

Ellipsoid::Ellipsoid() { mLattice = makeLattice(mCentre, mAxes, mSigma2, mScale, mInverse); }

Ellipsoid::Ellipsoid(const glm::dvec3& centre, const glm::dmat3& axes, const glm::dvec3& sigma2,
                     double scale)
    : mCentre(centre), mAxes(axes), mSigma2(sigma2), mScale(scale) {
    if (!finite3(centre) || std::fabs(centre[0]) > 1e6 || std::fabs(centre[1]) > 1e6 ||
        std::fabs(centre[2]) > 1e6)
        throw InputError(
            "ellipsoid: centre must be finite with |component| <= 1e6 (8-bit units), got " +
            vecText(centre));
    for (int k = 0; k < 3; ++k)
        if (!finite3(axes[k]))
            throw InputError("ellipsoid: axes must be finite, got axis " + std::to_string(k) +
                             " = " + vecText(axes[k]));
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
            if (std::fabs(glm::dot(axes[i], axes[k]) - (i == k ? 1.0 : 0.0)) > 1e-6)
                throw InputError(
                    "ellipsoid: axes must be orthonormal columns (within 1e-6); axes " +
                    std::to_string(i) + " and " + std::to_string(k) + " have dot " +
                    text::formatNumber(glm::dot(axes[i], axes[k])));
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(sigma2[k]) || sigma2[k] < 1e-12 || sigma2[k] > 1e12)
            throw InputError("ellipsoid: sigma2[" + std::to_string(k) +
                             "] must be finite and in [1e-12, 1e12] (8-bit units squared), got " +
                             text::formatNumber(sigma2[k]));
    const double mx = std::max({sigma2[0], sigma2[1], sigma2[2]});
    const double mn = std::min({sigma2[0], sigma2[1], sigma2[2]});
    if (mn < kRelativeEigenFloor * mx)
        throw InputError("ellipsoid: sigma2 " + vecText(sigma2) +
                         " has a condition number above 1e8 (min must be >= 1e-8 * max)");
    if (!std::isfinite(scale) || scale <= 0.0 || scale > 1e6)
        throw InputError("ellipsoid: scale must be finite and in (0, 1e6], got " + text::formatNumber(scale));
    mInverse = glm::dmat3(0.0);
    for (int k = 0; k < 3; ++k) mInverse += glm::outerProduct(axes[k], axes[k]) * (1.0 / sigma2[k]);
    // Exactly symmetric, whatever the rounding of the outer products.
    for (int i = 0; i < 3; ++i)
        for (int k = i + 1; k < 3; ++k) mInverse[i][k] = mInverse[k][i];
    mLattice = makeLattice(mCentre, mAxes, mSigma2, mScale, mInverse);
}

glm::dmat3 Ellipsoid::covariance() const {
    glm::dmat3 c(0.0);
    for (int k = 0; k < 3; ++k) c += glm::outerProduct(mAxes[k], mAxes[k]) * mSigma2[k];
    for (int i = 0; i < 3; ++i)
        for (int k = i + 1; k < 3; ++k) c[i][k] = c[k][i];
    return c;
}

glm::dvec3 Ellipsoid::semiAxes() const {
    return {mScale * std::sqrt(mSigma2[0]), mScale * std::sqrt(mSigma2[1]),
            mScale * std::sqrt(mSigma2[2])};
}

double Ellipsoid::mahalanobis2(const glm::dvec3& x) const {
    const glm::dvec3 d = x - mCentre;
    double q = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double p = glm::dot(mAxes[k], d);
        q += p * p / mSigma2[k];
    }
    return q;
}

// ---- JSON ----

nlohmann::json toJson(const Ellipsoid& e) {
    auto arr = [](const glm::dvec3& v) { return nlohmann::json::array({v[0], v[1], v[2]}); };
    return {{"centre", arr(e.centre())},
            {"axes", nlohmann::json::array({arr(e.axes()[0]), arr(e.axes()[1]), arr(e.axes()[2])})},
            {"sigma2", arr(e.sigma2())},
            {"scale", e.scale()}};
}

namespace {

double readNumber(const nlohmann::json& v, const std::string& what) {
    if (!v.is_number())
        throw InputError("ellipsoid JSON: " + what + " must be a finite number, got " + v.dump());
    const double d = v.get<double>();
    if (!std::isfinite(d))
        throw InputError("ellipsoid JSON: " + what + " must be a finite number, got " + v.dump());
    return d;
}

glm::dvec3 readVec3(const nlohmann::json& v, const std::string& what) {
    if (!v.is_array() || v.size() != 3)
        throw InputError("ellipsoid JSON: " + what + " must be an array of 3 finite numbers, got " +
                         v.dump());
    return {readNumber(v[0], what + "[0]"), readNumber(v[1], what + "[1]"),
            readNumber(v[2], what + "[2]")};
}

const nlohmann::json& field(const nlohmann::json& j, const char* key, const char* expected) {
    auto it = j.find(key);
    if (it == j.end())
        throw InputError(std::string("ellipsoid JSON: missing \"") + key + "\" (" + expected + ")");
    return *it;
}

}  // namespace

Ellipsoid ellipsoidFromJson(const nlohmann::json& j) {
    if (!j.is_object())
        throw InputError("ellipsoid JSON: expected an object with centre, axes, sigma2 and scale");
    const glm::dvec3 centre = readVec3(field(j, "centre", "3 numbers"), "centre");
    const auto& ax = field(j, "axes", "3 arrays of 3 numbers, the unit axes");
    if (!ax.is_array() || ax.size() != 3)
        throw InputError("ellipsoid JSON: axes must be an array of 3 axes of 3 numbers, got " +
                         ax.dump());
    glm::dmat3 axes;
    for (int k = 0; k < 3; ++k)
        axes[k] = readVec3(ax[size_t(k)], "axes[" + std::to_string(k) + "]");
    const glm::dvec3 sigma2 = readVec3(field(j, "sigma2", "3 positive numbers"), "sigma2");
    const double scale = readNumber(field(j, "scale", "a positive number"), "scale");
    return Ellipsoid(centre, axes, sigma2, scale);
}

// ---- The fit ----

double median(std::vector<double>& values) {
    if (values.empty()) throw UsageError("median: no values");
    const size_t n = values.size();
    auto mid = values.begin() + std::ptrdiff_t(n / 2);
    std::nth_element(values.begin(), mid, values.end());
    const double upper = *mid;
    if (n % 2) return upper;
    const double lower = *std::max_element(values.begin(), mid);
    return 0.5 * lower + 0.5 * upper;  // the mean of the two middle values, without overflow
}

namespace {

glm::dvec3 channelMedian(const std::vector<Rgb8>& samples, const std::vector<bool>* keep) {
    glm::dvec3 m;
    std::vector<double> v;
    v.reserve(samples.size());
    for (int ch = 0; ch < 3; ++ch) {
        v.clear();
        for (size_t i = 0; i < samples.size(); ++i) {
            if (keep && !(*keep)[i]) continue;
            const Rgb8& c = samples[i];
            v.push_back(ch == 0 ? c.r : ch == 1 ? c.g : c.b);
        }
        m[ch] = median(v);
    }
    return m;
}

glm::dvec3 toVec(const Rgb8& c) { return {double(c.r), double(c.g), double(c.b)}; }

}  // namespace

EllipsoidFit fitEllipsoid(const std::vector<Rgb8>& samples, double f) {
    if (samples.empty())
        throw InputError("ellipsoid fit: the sample set is empty (outline at least one voxel)");
    if (!std::isfinite(f) || f <= 0.0)
        throw InputError("ellipsoid fit: f must be finite and > 0 (2 to 4 works well), got " +
                         text::formatNumber(f));
    if (samples.size() > size_t(std::numeric_limits<int>::max()))
        throw InputError("ellipsoid fit: too many samples (at most 2^31 - 1)");
    EllipsoidFit fit;
    fit.f = f;
    const size_t n = samples.size();

    // 1. mu and mu_d.
    fit.median = channelMedian(samples, nullptr);
    std::vector<double> dist(n);
    for (size_t i = 0; i < n; ++i) dist[i] = glm::length(toVec(samples[i]) - fit.median);
    {
        std::vector<double> tmp = dist;
        fit.medianDistance = median(tmp);
    }
    // 2. R = {d_i <= f mu_d}.
    fit.limit = f * fit.medianDistance;
    fit.kept.assign(n, false);
    for (size_t i = 0; i < n; ++i) {
        fit.kept[i] = dist[i] <= fit.limit;
        fit.keptCount += fit.kept[i] ? 1 : 0;
    }
    fit.rejectedCount = int(n) - fit.keptCount;
    if (fit.keptCount == 0) {
        const double dmin = *std::min_element(dist.begin(), dist.end());
        throw InputError(
            "ellipsoid fit: f = " + text::formatNumber(f) +
            " keeps no sample (no distance to the median is <= f * mu_d = " + text::formatNumber(fit.limit) +
            "); f must be >= " + text::formatNumber(dmin / fit.medianDistance) + " for these samples");
    }
    if (fit.medianDistance == 0.0 && fit.rejectedCount > 0)
        fit.warnings.push_back(
            "degenerate: the median distance is 0 (at least half the samples equal the median), "
            "so only samples equal to the median are kept, whatever f");

    // 3. Centre, covariance about the centre, axes.
    const glm::dvec3 m = channelMedian(samples, &fit.kept);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < n; ++i) {
        if (!fit.kept[i]) continue;
        const glm::dvec3 d = toVec(samples[i]) - m;
        const Eigen::Vector3d e(d[0], d[1], d[2]);
        cov += e * e.transpose();
    }
    cov /= double(fit.keptCount);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    if (solver.info() != Eigen::Success)
        throw InputError("ellipsoid fit: the eigen-decomposition of the covariance failed");
    glm::dmat3 axes;
    glm::dvec3 lambda;
    for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d v = solver.eigenvectors().col(k);
        // A fixed sign (largest component positive), so the output does not depend on the
        // solver's arbitrary choice.
        int big = 0;
        for (int i = 1; i < 3; ++i)
            if (std::fabs(v[i]) > std::fabs(v[big])) big = i;
        if (v[big] < 0) v = -v;
        axes[k] = glm::dvec3(v[0], v[1], v[2]);
        lambda[k] = solver.eigenvalues()[k];
    }
    // Floors: quantisation variance, then relative (condition number <= 1e8).
    for (int k = 0; k < 3; ++k)
        if (!(lambda[k] >= kQuantisationVariance)) {
            fit.warnings.push_back("degenerate: eigenvalue " + std::to_string(k) + " (axis " +
                                   vecText(axes[k]) + ") floored from " + text::formatNumber(lambda[k]) +
                                   " to 1/12, the 8-bit quantisation variance");
            lambda[k] = kQuantisationVariance;
        }
    const double lmax = std::max({lambda[0], lambda[1], lambda[2]});
    for (int k = 0; k < 3; ++k)
        if (lambda[k] < kRelativeEigenFloor * lmax) {
            fit.warnings.push_back("degenerate: eigenvalue " + std::to_string(k) +
                                   " floored to 1e-8 * the largest (condition number 1e8)");
            lambda[k] = kRelativeEigenFloor * lmax;
        }

    // The extent: the largest Mahalanobis distance of R, at least 1.
    const Ellipsoid unit(m, axes, lambda, 1.0);
    double q = 0.0;
    for (size_t i = 0; i < n; ++i)
        if (fit.kept[i]) q = std::max(q, unit.mahalanobis2(toVec(samples[i])));
    double s = std::sqrt(q);
    if (s < 1.0) {
        fit.warnings.push_back(
            "degenerate: the kept samples span less than the quantisation "
            "ellipsoid; extent floored at 1");
        s = 1.0;
    }
    // Nudge s up until every kept sample is inside both by the double form and by the lattice
    // form (rounding may leave the farthest one a hair outside).
    for (int attempt = 0;; ++attempt) {
        Ellipsoid e(m, axes, lambda, s);
        bool all = true;
        for (size_t i = 0; i < n && all; ++i)
            if (fit.kept[i])
                all = e.mahalanobis2(toVec(samples[i])) <= s * s && e.contains(samples[i]);
        if (all) {
            fit.ellipsoid = e;
            break;
        }
        if (attempt >= 60)
            throw InputError("ellipsoid fit: could not find an extent covering every kept sample");
        s *= 1.0 + std::ldexp(1.0, attempt - 52);
    }
    return fit;
}

nlohmann::json toJson(const EllipsoidFit& fit) {
    return {{"ellipsoid", toJson(fit.ellipsoid)},
            {"median", {fit.median[0], fit.median[1], fit.median[2]}},
            {"medianDistance", fit.medianDistance},
            {"f", fit.f},
            {"limit", fit.limit},
            {"kept", fit.keptCount},
            {"rejected", fit.rejectedCount},
            {"warnings", fit.warnings}};
}

}  // namespace cryoatlas::segment
