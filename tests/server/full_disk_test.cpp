// A full disk: the demo's atlas on a small tmpfs, filled to the last byte. Commands and endpoints
// that only read keep working (with a server running, whose catalog connections exist, and with
// none, when a reader must open the catalog by itself); writes fail with "no space left on
// device" and change nothing; once space is freed the atlas verifies and takes commits again.
// Mounting needs root (CI and the development machines run as root); otherwise it skips.
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <optional>

#include <nlohmann/json.hpp>

#include "atlas/app/demo.h"
#include "server/served.h"

namespace cryoatlas::test {
namespace {

using nlohmann::json;

/// A tmpfs of `bytes` mounted at `dir` for the object's lifetime.
class SmallDisk {
public:
    SmallDisk(const fs::path& dir, uintmax_t bytes) : mDir(dir) {
        fs::create_directories(dir);
        const std::string options = "size=" + std::to_string(bytes);
        mMounted = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) == 0;
    }
    ~SmallDisk() {
        if (mMounted) ::umount2(mDir.c_str(), MNT_DETACH);
    }
    bool mounted() const { return mMounted; }

    /// Writes a filler file until the disk refuses a single byte more.
    void fill() const {
        std::FILE* f = std::fopen((mDir / "filler").c_str(), "wb");
        ASSERT_NE(f, nullptr);
        std::setvbuf(f, nullptr, _IONBF, 0);
        std::vector<char> block(1 << 16, 'x');
        for (size_t n = block.size(); n > 0; n /= 2)
            while (std::fwrite(block.data(), 1, n, f) == n) {
            }
        std::fclose(f);
    }
    void free() const { fs::remove(mDir / "filler"); }

private:
    fs::path mDir;
    bool mMounted = false;
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

uintmax_t treeBytes(const fs::path& dir) {
    uintmax_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) n += e.file_size();
    return n;
}

TEST(FullDisk, ReadsKeepWorkingAndWritesFailWithoutChangingTheAtlas) {
    if (::geteuid() != 0) GTEST_SKIP() << "skipped: mounting a small tmpfs needs root";
    TempDir dir;
    app::Execution exec;
    const app::DemoResult demo = app::runDemo({(dir / "d").string(), {}, false}, exec);
    SmallDisk disk(dir / "disk", treeBytes(demo.atlas) + (8u << 20));
    if (!disk.mounted()) GTEST_SKIP() << "skipped: this machine does not allow a tmpfs mount";
    const fs::path atlas = dir / "disk" / "atlas";
    fs::copy(demo.atlas, atlas, fs::copy_options::recursive);
    const std::string a = "'" + atlas.string() + "'";
    const std::string recipe = "'" + (fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom/liver.recipe.json").string() + "'";
    auto cli = [&](const std::string& args) { return runCli(args, dir.path()); };

    const auto readsWork = [&](const std::string& when) {
        SCOPED_TRACE(when);
        for (const std::string& args : {"ls " + a, "info " + a, "show " + a + " liver", "log " + a + " liver",
                                        "verify " + a, "diff " + a + " liver@1 liver@1",
                                        "render " + a + " --entries liver --size 64x64 --out '" + (dir / "r.png").string() + "'"}) {
            const RunResult r = cli(args + " --quiet");
            EXPECT_EQ(r.status, 0) << args << ": " << r.err;
        }
    };
    const auto writeFails = [&](const std::string& when) {
        SCOPED_TRACE(when);
        const RunResult r = cli("commit " + a + " --recipe " + recipe + " --name liver_copy --quiet");
        EXPECT_EQ(r.status, 1) << r.err;
        EXPECT_NE(lower(r.err).find("no space left on device"), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    };

    {
        Served served(atlas);
        disk.fill();
        const auto before = snapshot(atlas);
        readsWork("a server running");
        writeFails("a server running");
        auto c = served.client();
        const auto ls = c.Get("/api/entries?name=kidney*");
        ASSERT_TRUE(ls);
        EXPECT_EQ(ls->status, 200) << ls->body;
        const auto slice = c.Get("/api/sources/rgb/slice?axis=y&slice=80");
        ASSERT_TRUE(slice);
        EXPECT_EQ(slice->status, 200) << slice->body;
        const json body = {{"recipe", json::parse(readFile(fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom/liver.recipe.json"))}};
        const auto commit = c.Post("/api/entries/liver_copy/versions", body.dump(), "application/json");
        ASSERT_TRUE(commit);
        EXPECT_EQ(commit->status, 507) << commit->body;
        EXPECT_NE(lower(commit->body).find("no space left on device"), std::string::npos) << commit->body;
        EXPECT_EQ(snapshot(atlas), before);
    }
    // No connection open now: readers open the catalog on the full disk by themselves.
    const auto before = snapshot(atlas);
    readsWork("no server");
    writeFails("no server");
    EXPECT_EQ(snapshot(atlas), before);

    disk.free();
    EXPECT_EQ(cli("verify " + a + " --quiet").status, 0);
    const RunResult r = cli("commit " + a + " --recipe " + recipe + " --name liver_copy --quiet");
    EXPECT_EQ(r.status, 0) << r.err;
}

}  // namespace
}  // namespace cryoatlas::test
