// Processes of one run played by threads (core/ranks.h), so that runs shared by processes are
// tested without MPI: runOnThreadRanks(n, fn) calls fn(ranks) on n threads, rank r on thread r,
// and rethrows the first exception (by rank) once all have returned. allGather is a barrier with
// a generation count; send and receive go through one queue per (from, to) pair.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "atlas/core/ranks.h"

namespace cryoatlas::test {

class ThreadRanksHub {
public:
    explicit ThreadRanksHub(int n)
        : mSize(n), mGathered(size_t(n)), mQueues(size_t(n) * size_t(n)) {}

    std::vector<std::string> allGather(int rank, const std::string& bytes) {
        std::unique_lock<std::mutex> lock(mMutex);
        const uint64_t generation = mGeneration;
        mGathered[size_t(rank)] = bytes;
        if (++mArrived == mSize) {
            mResult = mGathered;
            mArrived = 0;
            ++mGeneration;
            mChanged.notify_all();
        } else {
            mChanged.wait(lock, [&] { return mGeneration != generation; });
        }
        return mResult;
    }
    void send(int from, int to, const std::string& bytes) {
        std::lock_guard<std::mutex> lock(mMutex);
        mQueues[size_t(from * mSize + to)].push_back(bytes);
        mChanged.notify_all();
    }
    std::string receive(int from, int to) {
        std::unique_lock<std::mutex> lock(mMutex);
        auto& q = mQueues[size_t(from * mSize + to)];
        mChanged.wait(lock, [&] { return !q.empty(); });
        std::string out = std::move(q.front());
        q.pop_front();
        return out;
    }
    int size() const { return mSize; }

private:
    const int mSize;
    std::mutex mMutex;
    std::condition_variable mChanged;
    int mArrived = 0;
    uint64_t mGeneration = 0;
    std::vector<std::string> mGathered, mResult;
    std::vector<std::deque<std::string>> mQueues;
};

class ThreadRank final : public Ranks {
public:
    ThreadRank(ThreadRanksHub& hub, int rank) : mHub(hub), mRank(rank) {}
    int rank() const override { return mRank; }
    int size() const override { return mHub.size(); }
    std::vector<std::string> allGather(const std::string& bytes) override {
        return mHub.allGather(mRank, bytes);
    }
    void send(int to, const std::string& bytes) override { mHub.send(mRank, to, bytes); }
    std::string receive(int from) override { return mHub.receive(from, mRank); }

private:
    ThreadRanksHub& mHub;
    int mRank;
};

inline void runOnThreadRanks(int n, const std::function<void(Ranks&)>& fn) {
    ThreadRanksHub hub(n);
    std::vector<std::exception_ptr> failures(static_cast<size_t>(n));
    std::vector<std::thread> threads;
    for (int r = 0; r < n; ++r)
        threads.emplace_back([&, r] {
            ThreadRank ranks(hub, r);
            try {
                fn(ranks);
            } catch (...) {
                failures[size_t(r)] = std::current_exception();
            }
        });
    for (std::thread& t : threads) t.join();
    for (const std::exception_ptr& f : failures)
        if (f) std::rethrow_exception(f);
}

}  // namespace cryoatlas::test
