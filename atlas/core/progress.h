// Progress reporting and cancellation for long work (ingest, phantom, recipe runs, renders).
// Library code receives a Progress& and calls advance() from any thread, and checkCancelled() at
// points where stopping leaves nothing half-done (between recipe steps, between render tiles);
// the CLI backs it with a terminal bar (rate and ETA) when stderr is a terminal, the HTTP server
// with a job's progress events and its cancel. Progress::none() reports nowhere and is never
// cancelled.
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

    /// Asks the work to stop at its next checkpoint. Thread-safe.
    void cancel() { mCancelled.store(true, std::memory_order_relaxed); }
    bool cancelled() const { return mCancelled.load(std::memory_order_relaxed); }
    /// Throws CancelledError when cancel() was called. Thread-safe; cheap enough for inner loops.
    void checkCancelled() const;

    /// A shared reporter that shows nothing.
    static Progress& none();

protected:
    virtual void onAdvance(int64_t done) { (void)done; }
    int64_t mTotal = 0;
    std::atomic<int64_t> mDone{0};
    std::atomic<bool> mCancelled{false};
};

}  // namespace cryoatlas
