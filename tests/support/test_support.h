// Shared test helpers: a self-deleting temporary directory, the real-data location (which tests
// skip without), running the cryoatlas binary as a user would, and snapshots of an atlas's files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "atlas/core/hash.h"

namespace cryoatlas::test {

namespace fs = std::filesystem;

/// A fresh directory under the system temp dir, removed with its contents on destruction.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        mPath = fs::temp_directory_path() /
                ("cryoatlas-test-" + std::to_string(rd()) + "-" + std::to_string(rd()));
        fs::create_directories(mPath);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(mPath, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const fs::path& path() const { return mPath; }
    fs::path operator/(const std::string& name) const { return mPath / name; }

private:
    fs::path mPath;
};

/// The real data directory: $CRYOATLAS_DATA, else ../shared/data beside the repository.
inline std::optional<fs::path> realDataDir() {
    if (const char* env = std::getenv("CRYOATLAS_DATA"); env && *env) {
        if (fs::is_directory(env)) return fs::path(env);
        return std::nullopt;
    }
    const fs::path p = fs::path(CRYOATLAS_SOURCE_DIR).parent_path() / "shared" / "data";
    if (fs::is_directory(p)) return p;
    return std::nullopt;
}

/// Skips the current test unless the real data (and the named subfolder) exist.
#define CRYOATLAS_REQUIRE_REAL_DATA(sub)                                                    \
    auto realData = ::cryoatlas::test::realDataDir();                                       \
    if (!realData || !std::filesystem::exists(*realData / (sub)))                           \
        GTEST_SKIP() << "skipped: no real data (" << (sub)                                  \
                     << "; set CRYOATLAS_DATA or place it at ../shared/data)";              \
    const std::filesystem::path dataDir = *realData / (sub)

inline void writeFile(const fs::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

inline std::string readFile(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct RunResult {
    int status = -1;
    std::string out;
    std::string err;
};

/// Runs `program` (a shell command line, such as a quoted executable) with `args` (a
/// shell-quoted string), capturing stdout and stderr.
inline RunResult runProgram(const std::string& program, const std::string& args,
                            const fs::path& scratch) {
    const fs::path out = scratch / ".cli-stdout", err = scratch / ".cli-stderr";
    const std::string cmd = program + " " + args + " >'" + out.string() + "' 2>'" + err.string() +
                            "' </dev/null";
    const int raw = std::system(cmd.c_str());
    RunResult r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    r.out = readFile(out);
    r.err = readFile(err);
    return r;
}

/// Runs the built cryoatlas with `args` (a shell-quoted string), capturing stdout and stderr.
inline RunResult runCli(const std::string& args, const fs::path& scratch) {
    return runProgram(std::string("'") + CRYOATLAS_BINARY + "'", args, scratch);
}

/// A refused command's stderr: one line, "cryoatlas: error: ...", that mentions `mentions`.
inline void expectOneErrorLine(const RunResult& r, const std::string& mentions) {
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("cryoatlas: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(mentions), std::string::npos) << r.err;
}

/// Every file of the atlas with its hash, SQLite's shared-memory index aside (a cache of the log)
/// and an empty log (the same as none): equal snapshots mean a command changed nothing.
inline std::map<std::string, std::string> snapshot(const fs::path& atlas) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(atlas)) {
        if (!e.is_regular_file() || e.path().filename() == "atlas.db-shm") continue;
        if (e.path().filename() == "atlas.db-wal" && e.file_size() == 0) continue;
        files[fs::relative(e.path(), atlas).string()] = hashFile(e.path());
    }
    return files;
}

}  // namespace cryoatlas::test
