// Whole processes for the benchmarks that time commands (bench_scale, bench_mpi): a child run
// with its wall time and its peak memory sampled from /proc every 20 ms, and the CPU's name for
// the figures' machine line.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace cryoatlas::bench {

struct Run {
    int status = -1;
    double seconds = 0;
    int64_t peakAnonKiB = 0;  // the largest RssAnon sampled (every 20 ms)
    int64_t peakRssKiB = 0;   // VmHWM at the last sample
};

inline int64_t statusField(pid_t pid, const char* field) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    const size_t n = std::strlen(field);
    while (std::getline(f, line))
        if (line.compare(0, n, field) == 0) return std::atoll(line.c_str() + n + 1);
    return -1;
}

/// Runs argv as a child process, its stdout to `out` (results; errors still reach stderr),
/// sampling its memory until it exits.
inline Run runChild(const std::vector<std::string>& args, const std::string& out = "/dev/null") {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, STDOUT_FILENO);
        execv(argv[0], argv.data());
        std::perror("execv");
        _exit(127);
    }
    Run r;
    for (;;) {
        int status = 0;
        const pid_t done = waitpid(pid, &status, WNOHANG);
        if (done == pid) {
            r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            break;
        }
        r.peakAnonKiB = std::max(r.peakAnonKiB, statusField(pid, "RssAnon:"));
        r.peakRssKiB = std::max(r.peakRssKiB, statusField(pid, "VmHWM:"));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

inline std::string cpuModel() {
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown CPU";
}

}  // namespace cryoatlas::bench
