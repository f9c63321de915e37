// Deterministic parallel loops on TBB. The range [begin, end) is cut into fixed chunks of `grain`
// items that do not depend on the thread count; chunks run on TBB's pool (or inline when
// threaded = false), and reductions combine the per-chunk results in chunk order. So a result is
// bit-identical with 1, 2 or 64 threads, as replay requires. The thread count itself is set once
// by the CLI (ThreadLimit), never by library code.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_pipeline.h>

namespace cryoatlas {

/// Calls fn(chunkBegin, chunkEnd) for consecutive chunks of at most `grain` items covering
/// [begin, end). Chunks may run concurrently; fn must only write disjoint data.
template <typename Fn>
void parallelChunks(int64_t begin, int64_t end, int64_t grain, Fn&& fn, bool threaded = true) {
    if (end <= begin) return;
    if (grain < 1) grain = 1;
    const int64_t chunks = (end - begin + grain - 1) / grain;
    auto run = [&](int64_t c) {
        const int64_t b = begin + c * grain;
        fn(b, b + grain < end ? b + grain : end);
    };
    if (!threaded || chunks == 1) {
        for (int64_t c = 0; c < chunks; ++c) run(c);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<int64_t>& r) {
                          for (int64_t c = r.begin(); c != r.end(); ++c) run(c);
                      },
                      tbb::simple_partitioner());
}

/// Calls fn(i) for every i in [begin, end), in chunks of `grain`.
template <typename Fn>
void parallelFor(int64_t begin, int64_t end, int64_t grain, Fn&& fn, bool threaded = true) {
    parallelChunks(begin, end, grain, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) fn(i);
    }, threaded);
}

/// Deterministic reduction: chunkFn(b, e) -> T per fixed chunk, then combine(acc, part) in chunk
/// order starting from `init`. Floating-point sums are therefore independent of threads.
template <typename T, typename ChunkFn, typename Combine>
T parallelReduce(int64_t begin, int64_t end, int64_t grain, T init, ChunkFn&& chunkFn,
                 Combine&& combine, bool threaded = true) {
    if (end <= begin) return init;
    if (grain < 1) grain = 1;
    const int64_t chunks = (end - begin + grain - 1) / grain;
    std::vector<T> parts(static_cast<size_t>(chunks), init);
    parallelChunks(0, chunks, 1, [&](int64_t c, int64_t) {
        const int64_t b = begin + c * grain;
        parts[size_t(c)] = chunkFn(b, b + grain < end ? b + grain : end);
    }, threaded);
    T acc = init;
    for (auto& p : parts) acc = combine(std::move(acc), std::move(p));
    return acc;
}

/// Runs a() and b(), concurrently when threaded (for two independent passes over the same data).
template <typename A, typename B>
void parallelInvoke(A&& a, B&& b, bool threaded = true) {
    if (threaded) {
        tbb::parallel_invoke(a, b);
    } else {
        a();
        b();
    }
}

/// Streams items 0 .. count - 1 through two stages, each run serially and in item order:
/// produce(i) -> T, then consume(i, T&). Up to `inFlight` items are alive at a time, so that
/// producing item i + 1 (reading a slab) overlaps consuming item i (writing it), and memory is
/// bounded by inFlight items. An exception in either stage stops the stream and is rethrown.
/// Inline (produce, consume, produce, ...) when not threaded; the results are the same.
template <typename T, typename Produce, typename Consume>
void orderedStream(int64_t count, size_t inFlight, Produce&& produce, Consume&& consume,
                   bool threaded = true) {
    if (!threaded || inFlight < 2) {
        for (int64_t i = 0; i < count; ++i) {
            T item = produce(i);
            consume(i, item);
        }
        return;
    }
    struct Item {
        int64_t index;
        std::shared_ptr<T> value;
    };
    int64_t next = 0;
    tbb::parallel_pipeline(
        inFlight,
        tbb::make_filter<void, Item>(tbb::filter_mode::serial_in_order,
                                     [&](tbb::flow_control& fc) -> Item {
                                         if (next >= count) {
                                             fc.stop();
                                             return {};
                                         }
                                         const int64_t i = next++;
                                         return {i, std::make_shared<T>(produce(i))};
                                     }) &
            tbb::make_filter<Item, void>(tbb::filter_mode::serial_in_order,
                                         [&](Item item) { consume(item.index, *item.value); }));
}

/// Limits TBB to `threads` worker threads for the lifetime of the object (0 = all cores).
class ThreadLimit {
public:
    explicit ThreadLimit(int threads);
    ~ThreadLimit();
    ThreadLimit(const ThreadLimit&) = delete;
    ThreadLimit& operator=(const ThreadLimit&) = delete;
    /// The number of threads TBB will use now.
    static int current();

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace cryoatlas
