#include "atlas/core/progress.h"

namespace cryoatlas {

Progress& Progress::none() {
    thread_local Progress silent;
    return silent;
}

}  // namespace cryoatlas
