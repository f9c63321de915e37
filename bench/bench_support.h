// Shared benchmark helpers: a wall clock, medians over repeated runs, the real data directory.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <vector>

namespace cryoatlas::bench {

/// The median (mean of the two middle values for an even count; 0 when empty).
inline double median(std::vector<double> t) {
    if (t.empty()) return 0.0;
    std::sort(t.begin(), t.end());
    return t.size() % 2 ? t[t.size() / 2] : 0.5 * (t[t.size() / 2 - 1] + t[t.size() / 2]);
}

/// Runs fn `runs` times and returns the median wall time in seconds.
inline double medianSeconds(int runs, const std::function<void()>& fn) {
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        const auto a = std::chrono::steady_clock::now();
        fn();
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    return median(std::move(t));
}

/// $CRYOATLAS_DATA, else ../shared/data beside the repository, when it exists.
inline std::optional<std::filesystem::path> realDataDir() {
    if (const char* env = std::getenv("CRYOATLAS_DATA"); env && *env)
        return std::filesystem::is_directory(env) ? std::optional(std::filesystem::path(env))
                                                  : std::nullopt;
    const auto p = std::filesystem::path(CRYOATLAS_SOURCE_DIR).parent_path() / "shared" / "data";
    return std::filesystem::is_directory(p) ? std::optional(p) : std::nullopt;
}

}  // namespace cryoatlas::bench
