// Wall time of a piece of work in seconds, on the steady clock: the timings that commands, jobs
// and the API report (a step's time, a render's stages, a job's duration).
#pragma once

#include <chrono>

namespace cryoatlas {

class Stopwatch {
public:
    Stopwatch() : mStart(std::chrono::steady_clock::now()) {}
    /// Seconds since construction.
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
    }

private:
    std::chrono::steady_clock::time_point mStart;
};

}  // namespace cryoatlas
