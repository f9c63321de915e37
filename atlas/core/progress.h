// Progress reporting for long work (ingest, phantom, later segment and render). Library code
// receives a Progress& and calls advance() from any thread; the CLI backs it with a terminal bar
// (rate and ETA) when stderr is a terminal. Progress::none() reports nowhere.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace cryoatlas {

class Progress {
public:
    virtual ~Progress() = default;
    /// Starts a stage of `total` units (e.g. slices), labelled for the user.
    virtual void begin(const std::string& label, int64_t total, const std::string& unit) {
        (void)label; (void)unit;
        mTotal = total;
        mDone = 0;
    }
    /// Thread-safe; adds `n` finished units.
    void advance(int64_t n = 1) { onAdvance(mDone.fetch_add(n, std::memory_order_relaxed) + n); }
    /// Ends the current stage.
    virtual void end() {}
    int64_t done() const { return mDone.load(std::memory_order_relaxed); }
    int64_t total() const { return mTotal; }

    /// A shared reporter that shows nothing.
    static Progress& none();

protected:
    virtual void onAdvance(int64_t done) { (void)done; }
    int64_t mTotal = 0;
    std::atomic<int64_t> mDone{0};
};

}  // namespace cryoatlas
