#include "atlas/core/progress.h"

#include "atlas/core/error.h"

namespace cryoatlas {

Progress& Progress::none() {
    thread_local Progress silent;
    return silent;
}

void Progress::checkCancelled() const {
    if (cancelled()) throw CancelledError("cancelled by its requester");
}

}  // namespace cryoatlas
