// Jobs: the API's long work (a recipe on the whole volume, a commit, a replay, an export) run one
// at a time on a worker thread of their own, in the order submitted, so that the HTTP threads stay
// free for slices and previews. Each job has a Progress its work reports to and checks for
// cancellation; its state, result and progress are read by polling or as server-sent events
// (events(): a progress event whenever a step finishes and at least every 250 ms while it runs,
// then one final event). A cancelled job stops at its next checkpoint and writes nothing: the
// workflows check for cancellation before anything they commit.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "atlas/core/progress.h"

namespace cryoatlas::server {

enum class JobState { Queued, Running, Done, Failed, Cancelled };
std::string jobStateName(JobState s);

/// A job's progress: its current stage and counts, and a change counter that event streams wait
/// on.
class JobProgress : public Progress {
public:
    void begin(const std::string& label, int64_t total, const std::string& unit) override;
    nlohmann::json snapshot() const;
    std::function<void()> onChange;  ///< set by the job table before the job starts

protected:
    void onAdvance(int64_t done) override;

private:
    mutable std::mutex mMutex;
    std::string mLabel, mUnit;
};

struct Job {
    std::string id, kind;
    JobState state = JobState::Queued;
    nlohmann::json request;  ///< what was asked (as received)
    nlohmann::json result;   ///< when Done
    nlohmann::json error;    ///< when Failed: {"status", "error", "field"}
    std::string download;    ///< a file the job made, served once it is Done (export)
    double seconds = 0;      ///< running time
    JobProgress progress;
    uint64_t version = 0;    ///< bumped at every change
};

class JobTable {
public:
    /// What a job runs: it fills `job.result` (and job.download) or throws; the table turns an
    /// exception into Failed (with the status `errorOf` gives) or Cancelled.
    using Work = std::function<void(Job& job)>;
    using ErrorOf = std::function<nlohmann::json(std::exception_ptr)>;

    explicit JobTable(ErrorOf errorOf);
    ~JobTable();  ///< cancels what runs, drops what waits, joins the worker

    /// Queues `work`; returns the job's id.
    std::string submit(const std::string& kind, nlohmann::json request, Work work);
    /// The job's description (state, progress, result or error); nullptr for an unknown id.
    nlohmann::json describe(const std::string& id) const;
    /// Asks the job to stop (a queued job is cancelled at once). False for an unknown id.
    bool cancel(const std::string& id);
    /// The file a Done job made, or empty.
    std::string download(const std::string& id) const;
    /// Waits until the job changed after `seen` (its version), or `timeout` passed; the job's
    /// description and version then. nullptr for an unknown id.
    nlohmann::json waitForChange(const std::string& id, uint64_t& seen,
                                 std::chrono::milliseconds timeout) const;

private:
    void workerLoop();
    nlohmann::json describeLocked(const Job& job) const;

    ErrorOf mErrorOf;
    mutable std::mutex mMutex;
    mutable std::condition_variable mChanged;
    std::condition_variable mQueued;
    std::map<std::string, std::shared_ptr<Job>> mJobs;
    std::deque<std::pair<std::shared_ptr<Job>, Work>> mQueue;
    uint64_t mNext = 1;
    bool mStopping = false;
    std::thread mWorker;
};

}  // namespace cryoatlas::server
