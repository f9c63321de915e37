// std::floor without a call: the default x86-64 target has no rounding instruction (ROUNDSD is
// SSE4.1), so GCC compiles std::floor and std::ceil to calls into libm through the PLT, and the
// ray caster takes several per sample and per brick. These give the same values as std::floor
// for finite |x| < 2^63 (where the conversion to int64_t is defined; index-space positions lie
// far inside that), except that floorReal(-0.0) is +0.0.
#pragma once

#include <cstdint>

namespace cryoatlas {

/// floor(x) as an integer: truncation, then one down for a negative x with a fraction.
inline int64_t floorInt(double x) {
    const int64_t i = int64_t(x);
    return i - int64_t(double(i) > x);
}

/// floor(x) as a double.
inline double floorReal(double x) { return double(floorInt(x)); }

}  // namespace cryoatlas
