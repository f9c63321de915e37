#include "atlas/cli/context.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>

namespace cryoatlas::cli {

namespace {

/// A one-line bar on stderr: label, bar, count, rate and ETA, redrawn at most 10 times a second.
class TerminalProgress : public Progress {
public:
    void begin(const std::string& label, int64_t total, const std::string& unit) override {
        Progress::begin(label, total, unit);
        std::lock_guard lock(mMutex);
        mLabel = label;
        mUnit = unit;
        mStart = Clock::now();
        mLastDraw = mStart - std::chrono::seconds(1);
        draw(0, true);
    }
    void end() override {
        std::lock_guard lock(mMutex);
        draw(done(), true);
        std::fputc('\n', stderr);
        std::fflush(stderr);
    }

protected:
    void onAdvance(int64_t done) override {
        std::unique_lock lock(mMutex, std::try_to_lock);
        if (lock.owns_lock()) draw(done, false);
    }

private:
    using Clock = std::chrono::steady_clock;

    void draw(int64_t done, bool force) {
        const auto now = Clock::now();
        if (!force && now - mLastDraw < std::chrono::milliseconds(100)) return;
        mLastDraw = now;
        const double secs = std::chrono::duration<double>(now - mStart).count();
        const double rate = secs > 0 ? double(done) / secs : 0.0;
        const double frac = mTotal > 0 ? double(done) / double(mTotal) : 0.0;
        const int width = 30, filled = int(frac * width + 0.5);
        std::string bar(size_t(filled), '#');
        bar.resize(size_t(width), ' ');
        char eta[32] = "--";
        if (rate > 0 && done < mTotal) std::snprintf(eta, sizeof eta, "%.1fs", double(mTotal - done) / rate);
        std::fprintf(stderr, "\r%-18s [%s] %lld/%lld %s  %.1f %s/s  ETA %s   ", mLabel.c_str(),
                     bar.c_str(), static_cast<long long>(done), static_cast<long long>(mTotal),
                     mUnit.c_str(), rate, mUnit.c_str(), eta);
        std::fflush(stderr);
    }

    std::mutex mMutex;
    std::string mLabel, mUnit;
    Clock::time_point mStart, mLastDraw;
};

}  // namespace

Progress& Context::progress() {
    if (!mProgress)
        mProgress = (!quiet && speaks() && ::isatty(STDERR_FILENO)) ? std::unique_ptr<Progress>(new TerminalProgress)
                                                        : std::make_unique<Progress>();
    return *mProgress;
}

app::Execution& Context::execution() {
    if (!mExecution)
        mExecution = std::make_unique<app::Execution>(
            threads, &progress(), [this](const std::string& m) { info(m); });
    return *mExecution;
}

void Context::info(const std::string& message) const {
    if (!quiet && speaks()) std::cerr << message << '\n';
}

void Context::result(const nlohmann::json& doc, const std::string& text) const {
    if (!speaks()) return;
    if (json)
        std::cout << doc.dump(2) << '\n';
    else if (!text.empty())
        std::cout << text << (text.back() == '\n' ? "" : "\n");
    std::cout.flush();
}

void addCommonOptions(CLI::App& command, Context& ctx, bool computes, bool json) {
    if (computes)
        command.add_option("--threads", ctx.threads, "worker threads (0 = all cores); results do "
                                                      "not depend on it")
            ->check(CLI::NonNegativeNumber);
    command.add_flag("--quiet,-q", ctx.quiet, "no progress bar or messages on stderr");
    if (json) command.add_flag("--json", ctx.json, "print one JSON document on stdout");
}

std::string flagOfField(const std::string& field) {
    static const std::map<std::string, std::string> flags = {
        {"name", "--name"},       {"expectVersion", "--expect-version"},
        {"overlaps", "--overlaps"}, {"asOf", "--as-of"},
        {"under", "--under"},     {"skip", "--skip"},
        {"threads", "--threads"}, {"modality", "--modality"}, {"names", "--name"}, {"format", "--format"}, {"spacing", "--spacing"}, {"inputs", "PATH"}, {"smoothing", "--smoothing"},
    };
    const auto it = flags.find(field);
    return it == flags.end() ? std::string() : it->second;
}

CLI::Option* listOption(CLI::Option* option) {
    return option->delimiter(',')->allow_extra_args(false);
}

}  // namespace cryoatlas::cli
