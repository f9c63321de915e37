// Shared benchmark helpers: a wall clock, medians over repeated runs (also of two measurements
// taken alternately), the real data directory.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace cryoatlas::bench {

/// The median (mean of the two middle values for an even count; 0 when empty).
/// Bytes this process has had the kernel fetch from the disk so far (read_bytes of
/// /proc/self/io): what a read past the page cache cost. -1 when unknown.
inline int64_t readBytesSoFar() {
    std::ifstream f("/proc/self/io");
    std::string key;
    int64_t value = 0;
    while (f >> key >> value)
        if (key == "read_bytes:") return value;
    return -1;
}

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

/// Runs a and b alternately, `runs` times each, and returns their median wall times in seconds
/// (first a, then b). Alternating makes both medians see the same machine load, which matters
/// when one is the bound the other is judged against.
inline std::pair<double, double> medianSecondsAlternating(int runs, const std::function<void()>& a,
                                                          const std::function<void()>& b) {
    std::vector<double> ta, tb;
    for (int i = 0; i < runs; ++i) {
        for (int k = 0; k < 2; ++k) {
            const auto t0 = std::chrono::steady_clock::now();
            (k == 0 ? a : b)();
            (k == 0 ? ta : tb)
                .push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
    }
    return {median(std::move(ta)), median(std::move(tb))};
}

/// "X,Y,Z" (a --size option's value) into size; false when it is not three integers.
inline bool parseSize(const char* text, int64_t size[3]) {
    long long x = 0, y = 0, z = 0;
    if (std::sscanf(text, "%lld,%lld,%lld", &x, &y, &z) != 3) return false;
    size[0] = x;
    size[1] = y;
    size[2] = z;
    return true;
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
