#include "atlas/server/jobs.h"


#include "atlas/core/error.h"
#include "atlas/core/stopwatch.h"

namespace cryoatlas::server {

std::string jobStateName(JobState s) {
    switch (s) {
        case JobState::Queued: return "queued";
        case JobState::Running: return "running";
        case JobState::Done: return "done";
        case JobState::Failed: return "failed";
        case JobState::Cancelled: return "cancelled";
    }
    return "unknown";
}

void JobProgress::begin(const std::string& label, int64_t total, const std::string& unit) {
    {
        std::lock_guard lock(mMutex);
        mLabel = label;
        mUnit = unit;
    }
    Progress::begin(label, total, unit);
    if (onChange) onChange();
}

void JobProgress::onAdvance(int64_t) {
    if (onChange) onChange();
}

nlohmann::json JobProgress::snapshot() const {
    std::lock_guard lock(mMutex);
    return {{"stage", mLabel}, {"unit", mUnit}, {"done", done()}, {"total", total()}};
}

JobTable::JobTable(ErrorOf errorOf) : mErrorOf(std::move(errorOf)) {
    mWorker = std::thread([this] { workerLoop(); });
}

JobTable::~JobTable() {
    {
        std::lock_guard lock(mMutex);
        mStopping = true;
        for (auto& [id, job] : mJobs)
            if (job->state == JobState::Running) job->progress.cancel();
    }
    mQueued.notify_all();
    if (mWorker.joinable()) mWorker.join();
}

std::string JobTable::submit(const std::string& kind, nlohmann::json request, Work work) {
    auto job = std::make_shared<Job>();
    std::lock_guard lock(mMutex);
    job->id = "job-" + std::to_string(mNext++);
    job->kind = kind;
    job->request = std::move(request);
    job->progress.onChange = [this, raw = job.get()] {
        std::lock_guard l(mMutex);
        ++raw->version;
        mChanged.notify_all();
    };
    mJobs[job->id] = job;
    mQueue.emplace_back(job, std::move(work));
    mQueued.notify_one();
    return job->id;
}

nlohmann::json JobTable::describeLocked(const Job& job) const {
    nlohmann::json j = {{"id", job.id},
                        {"kind", job.kind},
                        {"state", jobStateName(job.state)},
                        {"progress", job.progress.snapshot()},
                        {"seconds", job.seconds}};
    if (job.state == JobState::Done) j["result"] = job.result;
    if (job.state == JobState::Failed) j["error"] = job.error;
    if (!job.download.empty() && job.state == JobState::Done)
        j["download"] = "/api/jobs/" + job.id + "/download";
    return j;
}

nlohmann::json JobTable::describe(const std::string& id) const {
    std::lock_guard lock(mMutex);
    const auto it = mJobs.find(id);
    return it == mJobs.end() ? nlohmann::json() : describeLocked(*it->second);
}

bool JobTable::cancel(const std::string& id) {
    std::lock_guard lock(mMutex);
    const auto it = mJobs.find(id);
    if (it == mJobs.end()) return false;
    Job& job = *it->second;
    job.progress.cancel();
    if (job.state == JobState::Queued) {
        job.state = JobState::Cancelled;
        ++job.version;
        mChanged.notify_all();
    }
    return true;
}

std::string JobTable::download(const std::string& id) const {
    std::lock_guard lock(mMutex);
    const auto it = mJobs.find(id);
    return it == mJobs.end() || it->second->state != JobState::Done ? std::string()
                                                                    : it->second->download;
}

nlohmann::json JobTable::waitForChange(const std::string& id, uint64_t& seen,
                                       std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mMutex);
    const auto it = mJobs.find(id);
    if (it == mJobs.end()) return nullptr;
    const std::shared_ptr<Job> job = it->second;
    mChanged.wait_for(lock, timeout, [&] { return job->version != seen; });
    seen = job->version;
    return describeLocked(*job);
}

void JobTable::workerLoop() {
    for (;;) {
        std::shared_ptr<Job> job;
        Work work;
        {
            std::unique_lock lock(mMutex);
            mQueued.wait(lock, [&] { return mStopping || !mQueue.empty(); });
            if (mStopping) return;
            std::tie(job, work) = std::move(mQueue.front());
            mQueue.pop_front();
            if (job->state == JobState::Cancelled) continue;
            job->state = JobState::Running;
            ++job->version;
            mChanged.notify_all();
        }
        const Stopwatch t0;
        JobState end = JobState::Done;
        nlohmann::json error;
        try {
            job->progress.checkCancelled();
            work(*job);
        } catch (const CancelledError&) {
            end = JobState::Cancelled;
        } catch (...) {
            end = JobState::Failed;
            error = mErrorOf(std::current_exception());
        }
        std::lock_guard lock(mMutex);
        job->seconds = t0.seconds();
        job->state = end;
        job->error = error;
        ++job->version;
        mChanged.notify_all();
    }
}

}  // namespace cryoatlas::server
