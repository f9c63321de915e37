#include "render/shading.h"

#include <algorithm>
#include <cmath>

namespace cryoatlas::render {

namespace {

/// x^e; integral exponents (the usual shininess) by repeated squaring, which costs a few
/// multiplications instead of std::pow's log and exp.
double power(double x, double e) {
    if (e >= 1.0 && e <= 4096.0 && e == std::floor(e)) {
        auto n = static_cast<unsigned>(e);
        double result = 1.0;
        for (double base = x; n; n >>= 1, base *= base)
            if (n & 1u) result *= base;
        return result;
    }
    return std::pow(x, e);
}

}  // namespace

glm::dvec3 shadePhong(const Light& light, const glm::dvec3& albedo, const glm::dvec3& n,
                      const glm::dvec3& dir, double distanceMm) {
    const glm::dvec3 l = glm::length(light.direction) > 0.0 ? -glm::normalize(light.direction) : -dir;
    const glm::dvec3 v = -dir;
    const double nl = glm::dot(n, l);
    const double diffuse = std::max(0.0, nl);
    double specular = 0.0;
    if (nl > 0.0) {
        const glm::dvec3 r = 2.0 * nl * n - l;
        specular = power(std::max(0.0, glm::dot(r, v)), light.shininess);
    }
    double falloff = 1.0;
    if (light.attenuationMm > 0.0) {
        const double r = distanceMm / light.attenuationMm;
        falloff = 1.0 / (1.0 + r * r);
    }
    return glm::clamp(albedo * (light.ambient + falloff * light.diffuse * diffuse) +
                          glm::dvec3(falloff * light.specular * specular),
                      0.0, 1.0);
}

}  // namespace cryoatlas::render
