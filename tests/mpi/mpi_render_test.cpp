// `mpirun -np N cryoatlas-mpi render` as a user runs it, for N = 1 .. 4 (oversubscribed): the
// image and its AOVs (depth, id, normal) equal those of `cryoatlas render` value for value, for
// a perspective view with 4 rays per pixel, an orthographic view along x (rays that never cross
// the parts' planes) with a cut, and a semi-transparent view down z (every ray crosses every
// plane); and bad input gives one error line from rank 0, a non-zero status and no image.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "atlas/core/image_file.h"
#include "mpi_fixture.h"
#include "support/test_support.h"

using namespace cryoatlas;
using namespace cryoatlas::test;

namespace {

namespace fs = std::filesystem;

class MpiRender : public MpiRun {
protected:
    void SetUp() override {
        MpiRun::SetUp();
        if (IsSkipped() || HasFatalFailure()) return;
        for (const char* name : {"liver", "kidney_left", "vertebra"}) {
            auto r = runCli("commit " + a() + recipe(name) + "--name " + name + " --quiet", dir.path());
            ASSERT_EQ(r.status, 0) << r.err;
        }
    }
};

std::vector<float> floats(const fs::path& file, int channels) {
    ImageFileReader reader(file);
    std::vector<float> v(size_t(reader.spec().width) * reader.spec().height * channels);
    reader.readFloat(channels, v.data());
    return v;
}

std::vector<uint16_t> ids(const fs::path& file) {
    ImageFileReader reader(file);
    std::vector<uint16_t> v(size_t(reader.spec().width) * reader.spec().height);
    reader.read(1, 16, v.data());
    return v;
}

size_t differing(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) return a.size() + b.size();
    size_t n = 0;
    for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
    return n;
}

}  // namespace

TEST_F(MpiRender, EveryProcessCountGivesTheOneProcessImage) {
    const std::string three = "--entries liver,kidney_left,vertebra ";
    const std::vector<std::pair<std::string, std::vector<int>>> views = {
        {three + "--view anterior --size 96x80 --rays 4", {1, 2, 3, 4}},
        {three + "--view left --projection orthographic --cut 'z>70' --size 80x80", {2, 3}},
        {"--entries liver,vertebra --opacity 0.5 --view superior --size 80x72", {2, 4}}};
    int v = 0;
    for (const auto& [flags, counts] : views) {
        SCOPED_TRACE(flags);
        const fs::path one = dir / ("one" + std::to_string(v) + ".exr");
        auto r = runCli("render " + a() + flags + " --aov depth,id,normal --out '" + one.string() + "'", dir.path());
        ASSERT_EQ(r.status, 0) << r.err;
        const auto beside = [&](const fs::path& image, const std::string& aov) {
            return image.parent_path() / (image.stem().string() + "." + aov);
        };
        const std::vector<float> rgb = floats(one, 3), depth = floats(beside(one, "depth.exr"), 1),
                                 normal = floats(beside(one, "normal.exr"), 3);
        const std::vector<uint16_t> id = ids(beside(one, "id.png"));
        size_t seen = 0;
        for (uint16_t i : id) seen += i != 0;
        EXPECT_GT(seen, 500u) << "the view should show the entries";
        for (int n : counts) {
            SCOPED_TRACE(std::to_string(n) + " processes");
            const fs::path out = dir / ("np" + std::to_string(n) + "_" + std::to_string(v) + ".exr");
            auto m = mpi(n, "render " + a() + flags + " --aov depth,id,normal --out '" + out.string() + "' --json");
            ASSERT_EQ(m.status, 0) << m.err;
            const nlohmann::json printed = nlohmann::json::parse(m.out);  // rank 0's alone
            EXPECT_EQ(printed["processes"], n);
            EXPECT_EQ(differing(rgb, floats(out, 3)), 0u);
            EXPECT_EQ(differing(depth, floats(beside(out, "depth.exr"), 1)), 0u);
            EXPECT_EQ(differing(normal, floats(beside(out, "normal.exr"), 3)), 0u);
            EXPECT_EQ(id, ids(beside(out, "id.png")));
        }
        ++v;
    }
}

TEST_F(MpiRender, BadInputGivesOneErrorLineAndNoImage) {
    const fs::path path = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / "endoscopy.path.json";
    const std::string out = "--out '" + (dir / "x.png").string() + "' ";
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"render " + a() + out + "--entries liver --blocky", "blocky"},
        {"render " + a() + out + "--entries nosuch", "nosuch"},
        {"render " + a() + out + "--entries liver --rays 3", "rays"},
        {"render " + a() + "--out /no/such/dir/x.png --entries liver", "/no/such/dir"},  // rank 0's check
        {"render " + a() + "--out '" + (dir / "x.bmp").string() + "' --entries liver", ".bmp"},
        {"render " + a() + "--out '" + (dir / "frames").string() + "/' --entries liver --path '" +
             path.string() + "'", "--path"}};
    for (int n : {2, 3})
        for (const auto& [args, mentions] : bad) {
            SCOPED_TRACE(std::to_string(n) + " processes: " + args);
            auto r = mpi(n, args);
            EXPECT_NE(r.status, 0);
            expectOneErrorLine(r, mentions);
            EXPECT_FALSE(fs::exists(dir / "x.png"));
            EXPECT_FALSE(fs::exists(dir / "frames" / "frame_0000.png"));
        }
}
