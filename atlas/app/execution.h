// Execution: what one request carries through the workflows, in place of process-wide state.
//   - Its own TBB arena, so a request's thread count applies to that request only (the CLI's
//     --threads, an API request's "threads"), and two requests of a server each get theirs.
//     Every algorithm runs through atlas/core/parallel.h, whose results do not depend on the
//     thread count, so the arena changes time, never bits.
//   - Its progress, which a front end watches (a terminal bar, a job's server-sent events) and
//     may cancel: workflows call checkCancelled() where stopping leaves nothing half-done.
//   - Its log sink: the workflow's messages ("committed liver@2") go to the requester, not to a
//     global logger.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>

#include <tbb/task_arena.h>

#include "atlas/core/progress.h"

namespace cryoatlas::app {

class Execution {
public:
    using LogSink = std::function<void(const std::string&)>;

    /// `threads` 0 = all cores. `progress` (not owned, may be null: none) must outlive this.
    /// Throws UsageError (field "threads") for a negative count.
    explicit Execution(int threads = 0, Progress* progress = nullptr, LogSink log = {});
    ~Execution();
    Execution(const Execution&) = delete;
    Execution& operator=(const Execution&) = delete;

    /// The number of threads this request's parallel work uses.
    int threads() const { return mThreads; }
    Progress& progress() const { return mProgress ? *mProgress : Progress::none(); }
    /// Throws CancelledError when the requester cancelled.
    void checkCancelled() const { progress().checkCancelled(); }
    /// A message for the requester (dropped when there is no sink).
    void info(const std::string& message) const;

    /// Runs fn inside this request's arena and returns what it returns; exceptions pass through.
    template <typename Fn>
    auto run(Fn&& fn) const -> decltype(fn()) {
        using R = decltype(fn());
        if constexpr (std::is_void_v<R>) {
            runInArena([&] { fn(); });
        } else {
            std::optional<R> out;
            runInArena([&] { out.emplace(fn()); });
            return std::move(*out);
        }
    }

private:
    void runInArena(const std::function<void()>& fn) const;

    int mThreads = 0;
    Progress* mProgress = nullptr;
    LogSink mLog;
    std::unique_ptr<tbb::task_arena> mArena;
};

}  // namespace cryoatlas::app
