// The benchmarks' command lines: --help (or -h) prints the usage line and exits 0; an unknown
// argument, an option without its value, or a value that is not a number in range prints one
// error line and exits 2, before anything is measured or written. Options are asked for first,
// then positionals, then finish() rejects whatever was not asked for.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cryoatlas::bench {

class Arguments {
public:
    /// `usage`: the synopsis after the program's name, such as "[--runs R] [--size N]".
    Arguments(int argc, char** argv, std::string usage)
        : mProgram(argc > 0 ? baseName(argv[0]) : "bench"), mUsage(std::move(usage)) {
        for (int i = 1; i < argc; ++i) mTokens.push_back(argv[i]);
        mUsed.assign(mTokens.size(), false);
        for (const std::string& t : mTokens)
            if (t == "--help" || t == "-h") {
                std::printf("usage: %s %s\n", mProgram.c_str(), mUsage.c_str());
                std::exit(0);
            }
    }

    /// True when `name` (such as "--keep") was given.
    bool flag(std::string_view name) {
        bool given = false;
        for (size_t i = 0; i < mTokens.size(); ++i)
            if (!mUsed[i] && mTokens[i] == name) mUsed[i] = given = true;
        return given;
    }

    /// The value after `name`, if given (the last one when given twice).
    std::optional<std::string> text(std::string_view name) {
        std::optional<std::string> value;
        for (size_t i = 0; i < mTokens.size(); ++i) {
            if (mUsed[i] || mTokens[i] != name) continue;
            if (i + 1 >= mTokens.size()) fail(std::string(name) + " needs a value");
            mUsed[i] = mUsed[i + 1] = true;
            value = mTokens[++i];
        }
        return value;
    }

    /// The whole number after `name`, in [lo, hi]; `fallback` when not given.
    int64_t integer(std::string_view name, int64_t fallback, int64_t lo,
                    int64_t hi = std::numeric_limits<int64_t>::max()) {
        const std::optional<std::string> v = text(name);
        return v ? integerFrom(std::string(name), *v, lo, hi) : fallback;
    }

    /// The number after `name`, in [lo, hi]; `fallback` when not given.
    double number(std::string_view name, double fallback, double lo, double hi) {
        const std::optional<std::string> v = text(name);
        if (!v) return fallback;
        char* end = nullptr;
        errno = 0;
        const double d = std::strtod(v->c_str(), &end);
        if (v->empty() || *end || errno || !(d >= lo && d <= hi))
            fail(std::string(name) + " " + *v + ": expected a number from " + format(lo) +
                 " to " + format(hi));
        return d;
    }

    /// The next argument that no option took and no earlier call returned (ask for the options
    /// first).
    std::optional<std::string> positional() {
        for (size_t i = 0; i < mTokens.size(); ++i)
            if (!mUsed[i] && mTokens[i].rfind("-", 0) != 0) {
                mUsed[i] = true;
                return mTokens[i];
            }
        return std::nullopt;
    }

    /// The whole number `text` (named `what` in the error), in [lo, hi].
    int64_t integerFrom(const std::string& what, const std::string& text, int64_t lo,
                        int64_t hi) const {
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || *end || errno || v < lo || v > hi)
            fail(what + (text.empty() ? "" : " " + text) + ": expected a whole number from " +
                 std::to_string(lo) +
                 (hi == std::numeric_limits<int64_t>::max() ? " up" : " to " + std::to_string(hi)));
        return int64_t(v);
    }

    /// Fails on the first argument that was not asked for.
    void finish() const {
        for (size_t i = 0; i < mTokens.size(); ++i)
            if (!mUsed[i]) fail("unknown argument '" + mTokens[i] + "'");
    }

    /// One line on stderr, with the usage, and exit status 2.
    [[noreturn]] void fail(const std::string& message) const {
        std::fprintf(stderr, "%s: %s (usage: %s %s)\n", mProgram.c_str(), message.c_str(),
                     mProgram.c_str(), mUsage.c_str());
        std::exit(2);
    }

private:
    static std::string baseName(const char* path) {
        const std::string p = path;
        const size_t slash = p.find_last_of('/');
        return slash == std::string::npos ? p : p.substr(slash + 1);
    }
    static std::string format(double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%g", v);
        return b;
    }

    std::string mProgram, mUsage;
    std::vector<std::string> mTokens;
    std::vector<bool> mUsed;
};

}  // namespace cryoatlas::bench
