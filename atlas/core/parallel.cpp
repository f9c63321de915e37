#include "atlas/core/parallel.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include "atlas/core/error.h"

namespace cryoatlas {

struct ThreadLimit::Impl {
    std::unique_ptr<tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : mImpl(std::make_unique<Impl>()) {
    if (threads < 0)
        throw UsageError("threads must be >= 0 (0 = all cores), got " + std::to_string(threads),
                         "threads");
    if (threads > 0)
        mImpl->control = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(threads));
}

ThreadLimit::~ThreadLimit() = default;

int ThreadLimit::current() {
    return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

}  // namespace cryoatlas
