#include "atlas/core/log.h"

#include <mutex>

namespace cryoatlas::log {

namespace {
std::mutex gMutex;
Sink gSink;
}  // namespace

void setSink(Sink sink) {
    std::lock_guard lock(gMutex);
    gSink = std::move(sink);
}

void write(Level level, const std::string& message) {
    std::lock_guard lock(gMutex);
    if (gSink) gSink(level, message);
}

}  // namespace cryoatlas::log
