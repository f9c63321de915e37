// The streaming helper: produce and consume each run in item order, items overlap (producing
// item i + 1 while item i is consumed) but never more than allowed, an exception in either stage
// stops the stream and comes out, and the unthreaded run consumes the same items.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "atlas/core/parallel.h"

namespace cryoatlas {
namespace {

TEST(OrderedStream, ProducesAndConsumesInOrderWithBoundedItemsInFlight) {
    for (const bool threaded : {true, false}) {
        std::vector<int64_t> produced, consumed;
        std::atomic<int> alive{0};
        int most = 0;
        orderedStream<std::vector<int64_t>>(
            50, 2,
            [&](int64_t i) {
                produced.push_back(i);
                most = std::max(most, ++alive);
                return std::vector<int64_t>(3, i * i);
            },
            [&](int64_t i, std::vector<int64_t>& v) {
                EXPECT_EQ(v[2], i * i);
                consumed.push_back(i);
                --alive;
            },
            threaded);
        std::vector<int64_t> all(50);
        for (int64_t i = 0; i < 50; ++i) all[size_t(i)] = i;
        EXPECT_EQ(produced, all);
        EXPECT_EQ(consumed, all);
        EXPECT_LE(most, 2);
    }
}

TEST(OrderedStream, AnExceptionInEitherStageStopsTheStream) {
    int consumed = 0;
    EXPECT_THROW(orderedStream<int>(
                     100, 2,
                     [&](int64_t i) -> int {
                         if (i == 7) throw std::runtime_error("bad slab");
                         return int(i);
                     },
                     [&](int64_t, int&) { ++consumed; }),
                 std::runtime_error);
    EXPECT_LE(consumed, 7);
    EXPECT_THROW(orderedStream<int>(
                     100, 2, [](int64_t i) { return int(i); },
                     [](int64_t i, int&) {
                         if (i == 3) throw std::runtime_error("disk full");
                     }),
                 std::runtime_error);
}

}  // namespace
}  // namespace cryoatlas
