// floorInt and floorReal (atlas/core/fast_floor.h) against std::floor: integers, values just
// below and above them, negatives, tiny and large magnitudes, and random values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "atlas/core/fast_floor.h"

namespace cryoatlas {
namespace {

TEST(FastFloor, MatchesStdFloor) {
    std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 7.999999999999999, -7.999999999999999,
                              1e-300, -1e-300, 4503599627370495.5, -4503599627370495.5,
                              9007199254740993.0, -9007199254740993.0, 4.0e18, -4.0e18};
    for (double base : {0.0, 1.0, -1.0, 8.0, -8.0, 1e6, -1e6, 123456789.0})
        for (double d : {0.0, 1e-9, -1e-9}) {
            xs.push_back(base + d);
            xs.push_back(std::nextafter(base, -INFINITY));
            xs.push_back(std::nextafter(base, INFINITY));
        }
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-1e9, 1e9), small(-20.0, 20.0);
    for (int i = 0; i < 100000; ++i) {
        xs.push_back(u(rng));
        xs.push_back(small(rng));
    }
    int wrong = 0;
    for (double x : xs) {
        wrong += double(floorInt(x)) != std::floor(x);
        wrong += floorReal(x) != std::floor(x);  // -0.0 == +0.0: the one allowed difference
    }
    EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace cryoatlas
