#include "atlas/app/execution.h"

#include <thread>

#include "atlas/core/error.h"

namespace cryoatlas::app {

Execution::Execution(int threads, Progress* progress, LogSink log)
    : mProgress(progress), mLog(std::move(log)) {
    if (threads < 0)
        throw UsageError("threads must be >= 0 (0 = all cores), got " + std::to_string(threads),
                         "threads");
    mThreads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
    mArena = std::make_unique<tbb::task_arena>(mThreads);
}

Execution::~Execution() = default;

void Execution::info(const std::string& message) const {
    if (mLog) mLog(message);
}

void Execution::runInArena(const std::function<void()>& fn) const { mArena->execute(fn); }

}  // namespace cryoatlas::app
