// The fixture of the tests that run cryoatlas-mpi under mpirun as a user runs it: an atlas
// with the default phantom as source rgb, mpirun -q --oversubscribe -np N, and a skip that says
// why when the build has no MPI or mpirun is not installed. Open MPI refuses root unless told
// twice, and CI runs as root: the fixture tells it.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace cryoatlas::test {

namespace fs = std::filesystem;

inline std::string mpirun() {
    for (const char* p : {"/usr/bin/mpirun", "/usr/local/bin/mpirun"})
        if (fs::exists(p)) return p;
    return {};
}

class MpiRun : public ::testing::Test {
protected:
    void SetUp() override {
        if (std::string(CRYOATLAS_MPI_BINARY).empty())
            GTEST_SKIP() << "built without MPI (CRYOATLAS_WITH_MPI off, or libopenmpi-dev not "
                            "found; scripts/install-deps.sh installs it): skipped";
        if (mpirun().empty()) GTEST_SKIP() << "mpirun not found (Debian's openmpi-bin): skipped";
        ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
        ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
        atlas = dir / "atlas";
        ASSERT_EQ(runCli("init '" + atlas.string() + "'", dir.path()).status, 0);
        // The example recipes pin the default phantom, which phantom --into writes as source rgb.
        ASSERT_EQ(runCli("phantom --into '" + atlas.string() + "' --quiet", dir.path()).status, 0);
    }

    /// `mpirun -q --oversubscribe -np N cryoatlas-mpi ARGS`, stdout and stderr captured.
    RunResult mpi(int n, const std::string& args) {
        return runProgram(mpirun() + " -q --oversubscribe -np " + std::to_string(n) + " '" +
                              CRYOATLAS_MPI_BINARY + "'",
                          args, dir.path());
    }
    std::string a() const { return "'" + atlas.string() + "' "; }
    static std::string recipe(const std::string& name) {
        return "--recipe '" +
               (fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / (name + ".recipe.json"))
                   .string() +
               "' ";
    }
    nlohmann::json show(const std::string& ref) {
        auto r = runCli("show " + a() + ref + " --json", dir.path());
        EXPECT_EQ(r.status, 0) << r.err;
        return nlohmann::json::parse(r.out);
    }

    TempDir dir;
    fs::path atlas;
};

}  // namespace cryoatlas::test
