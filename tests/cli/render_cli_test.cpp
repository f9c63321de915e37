// `cryoatlas render` as a teacher uses it, on the demo's atlas: the example scenes render (small),
// their files and --json report are complete, flags override a scene, an entry left out of a
// scene leaves no pixel, bad input gives one error line and changes nothing, and rendering one
// entry reads only that entry's grid (<= 10% of the atlas's grid bytes); a fly-through (--path)
// writes numbered frames that differ, reads the grids once, and bad paths write nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "atlas/core/image_file.h"
#include "support/demo_atlas.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

std::vector<uint16_t> readIds(const fs::path& file, int& w, int& h) {
    ImageFileReader r(file);
    w = r.spec().width;
    h = r.spec().height;
    EXPECT_EQ(r.spec().channels, 1) << file;
    EXPECT_EQ(r.spec().bits, 16) << file;
    std::vector<uint16_t> ids(size_t(w) * size_t(h));
    r.read(1, 16, ids.data());
    return ids;
}

std::vector<float> readFloats(const fs::path& file, int channels) {
    ImageFileReader r(file);
    EXPECT_EQ(r.spec().channels, channels) << file;
    std::vector<float> v(size_t(r.spec().width) * size_t(r.spec().height) * size_t(channels));
    r.readFloat(channels, v.data());
    return v;
}

/// Every file under a directory with its size and, for small files, its bytes: what "the atlas
/// is unchanged" compares.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        const std::string rel = fs::relative(e.path(), dir).string();
        if (rel.ends_with("-shm") || rel.ends_with("-wal")) continue;  // SQLite's own
        out[rel] = readFile(e.path());
    }
    return out;
}

class RenderCli : public DemoAtlasSuite {
protected:
    static std::string q(const fs::path& p) { return "'" + p.string() + "'"; }
    static fs::path scene(const std::string& name) {
        return fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / (name + ".scene.json");
    }
    static bool hasEntry(const std::string& name) {
        return cli("show " + atlas() + " " + name).status == 0;
    }
};

void expectReport(const nlohmann::json& j, int width, int height, const std::string& what) {
    SCOPED_TRACE(what);
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j["image"]["width"], width);
    EXPECT_EQ(j["image"]["height"], height);
    ASSERT_FALSE(j["entries"].empty());
    int id = 1;
    for (const auto& e : j["entries"]) {
        EXPECT_TRUE(e["name"].is_string());
        EXPECT_GE(e["version"].get<int>(), 1);
        EXPECT_EQ(e["id"], id++);
        EXPECT_TRUE(e["source"].is_string());
        for (const char* k : {"surface", "normal"}) {
            const std::string v = e[k].get<std::string>();
            EXPECT_NE(v, "auto") << k;  // resolved
        }
    }
    EXPECT_GE(j["rays"].get<int64_t>(), int64_t(width) * height);
    EXPECT_GT(j["samples"].get<int64_t>() + j["voxelsVisited"].get<int64_t>(), 0);
    EXPECT_GT(j["bricksVisited"].get<int64_t>(), 0);
    EXPECT_GT(j["hits"].get<int64_t>(), 0);
    EXPECT_GT(j["gridBytesRead"].get<int64_t>(), 0);
    EXPECT_LE(j["gridBytesRead"].get<int64_t>(), j["atlasGridBytes"].get<int64_t>());
    EXPECT_NEAR(j["gridBytesFraction"].get<double>(),
                j["gridBytesRead"].get<double>() / j["atlasGridBytes"].get<double>(), 1e-12);
    EXPECT_GT(j["sourceBytes"].get<int64_t>(), 0);
    EXPECT_GT(j["sourceBytesTouched"].get<int64_t>(), 0);
    EXPECT_LE(j["sourceBytesTouched"].get<int64_t>(), j["sourceBytes"].get<int64_t>());
    double sum = 0;
    for (const char* s : {"open", "loadGrids", "prepare", "trace", "write"}) {
        EXPECT_GE(j["seconds"][s].get<double>(), 0.0) << s;
        sum += j["seconds"][s].get<double>();
    }
    EXPECT_NEAR(j["seconds"]["total"].get<double>(), sum, 1e-9);
}

TEST_F(RenderCli, ExampleScenesRenderWithTheirAovs) {
    const int w = 96, h = 80;
    for (const std::string name : {"composition", "cut", "ct_bone", "endoscopy"}) {
        SCOPED_TRACE(name);
        if (name == "ct_bone" && !hasEntry("vertebra_ct")) {
            // The demo's CT entry comes with the CT recipes; until then the scene names an
            // entry the atlas lacks, which must be a clean error.
            const RunResult r = cli("render " + atlas() + " --scene " + q(scene(name)) + " --out " +
                                    q(dir->path() / "ct_bone.png"));
            EXPECT_EQ(r.status, 1) << r.err;
            EXPECT_NE(r.err.find("vertebra_ct"), std::string::npos) << r.err;
            continue;
        }
        const fs::path out = dir->path() / (name + ".png");
        const nlohmann::json j = json("render " + atlas() + " --scene " + q(scene(name)) +
                                      " --out " + q(out) + " --size " + std::to_string(w) + "x" +
                                      std::to_string(h) + " --aov depth,id,normal");
        expectReport(j, w, h, name);
        const fs::path depth = dir->path() / (name + ".depth.exr"),
                       idFile = dir->path() / (name + ".id.png"),
                       normal = dir->path() / (name + ".normal.exr");
        EXPECT_EQ(j["files"], (std::vector<std::string>{out.string(), depth.string(),
                                                        idFile.string(), normal.string()}));
        for (const auto& f : {out, depth, idFile, normal}) ASSERT_TRUE(fs::exists(f)) << f;

        int iw = 0, ih = 0;
        const auto ids = readIds(idFile, iw, ih);
        ASSERT_EQ(iw, w);
        ASSERT_EQ(ih, h);
        const auto z = readFloats(depth, 1);
        const auto n = readFloats(normal, 3);
        ASSERT_EQ(z.size(), ids.size());
        ASSERT_EQ(n.size(), 3 * ids.size());
        const int entries = int(j["entries"].size());
        int64_t covered = 0;
        for (size_t i = 0; i < ids.size(); ++i) {
            ASSERT_LE(int(ids[i]), entries);
            ASSERT_TRUE(std::isfinite(z[i]) && std::isfinite(n[3 * i]) &&
                        std::isfinite(n[3 * i + 1]) && std::isfinite(n[3 * i + 2]))
                << "pixel " << i;
            if (ids[i] == 0) {
                EXPECT_EQ(z[i], 0.0f) << "pixel " << i;
                continue;
            }
            ++covered;
            EXPECT_GT(z[i], 0.0f) << "pixel " << i;
            const double len = std::hypot(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
            EXPECT_NEAR(len, 1.0, 1e-3) << "pixel " << i;
        }
        EXPECT_GT(covered, 0);
        if (name == "composition") {
            std::set<std::string> names;
            for (const auto& e : j["entries"]) names.insert(e["name"].get<std::string>());
            EXPECT_EQ(names.count("fat"), 0u);  // left out: it would hide everything
            EXPECT_EQ(names.count("skin"), 1u);
            EXPECT_EQ(names.count("liver"), 1u);
            EXPECT_EQ(names.count("vertebra"), 1u);
            for (const auto& e : j["entries"])
                if (e["name"] == "skin") {
                    EXPECT_LT(e["opacity"].get<double>(), 1.0);
                }
        }
        if (name == "cut") {
            EXPECT_GT(j["cutFaceHits"].get<int64_t>(), 0);
        }
        if (name == "endoscopy") {  // inside a closed cavity every ray meets the wall
            EXPECT_GE(double(covered), 0.99 * double(ids.size()));
        }
        if (name == "ct_bone") {
            EXPECT_EQ(j["entries"][0]["surface"], "threshold");
            EXPECT_EQ(j["entries"][0]["normal"], "scalar");
            EXPECT_EQ(j["entries"][0]["textureSource"], "rgb");
        }
    }
}

std::vector<uint8_t> readRgb(const fs::path& file, int& width, int& height) {
    ImageFileReader r(file);
    width = r.spec().width;
    height = r.spec().height;
    std::vector<uint8_t> px(size_t(width) * size_t(height) * 3);
    r.read(3, 8, px.data());
    return px;
}

TEST_F(RenderCli, TheDemoGalleryIsEveryExampleSceneAsRenderWouldDrawIt) {
    int scenes = 0;
    for (const auto& e : fs::directory_iterator(scene("x").parent_path())) {
        const std::string file = e.path().filename().string();
        if (!file.ends_with(".scene.json")) continue;
        const std::string name = file.substr(0, file.size() - std::string(".scene.json").size());
        SCOPED_TRACE(name);
        ++scenes;
        const fs::path shown = dir->path() / "d" / "gallery" / (name + ".png");
        ASSERT_TRUE(fs::exists(shown));
        const fs::path again = dir->path() / ("gallery_" + name + ".png");
        const auto r = cli("render " + atlas() + " --scene " + q(scene(name)) + " --out " + q(again));
        ASSERT_EQ(r.status, 0) << r.err;
        int w = 0, h = 0, w2 = 0, h2 = 0;
        const auto a = readRgb(shown, w, h), b = readRgb(again, w2, h2);
        const auto doc = nlohmann::json::parse(std::ifstream(scene(name)));
        EXPECT_EQ(w, doc["image"]["width"].get<int>());
        EXPECT_EQ(h, doc["image"]["height"].get<int>());
        EXPECT_EQ(w, w2);
        EXPECT_EQ(h, h2);
        EXPECT_TRUE(a == b) << "the gallery image differs from `render --scene`";
        std::set<uint8_t> values(a.begin(), a.end());
        EXPECT_GT(values.size(), 16u) << "a flat image";
    }
    EXPECT_EQ(scenes, 4);
}

TEST_F(RenderCli, AnExcludedEntryLeavesNoPixel) {
    // One fixed camera for both frames, so pixels correspond.
    const std::string common = " --eye 0,-300,0 --look-at 0,0,-15 --fov 40 --size 120x90 --aov id";
    const fs::path a = dir->path() / "with.png", b = dir->path() / "without.png";
    const nlohmann::json ja = json(
        "render " + atlas() + " --entries liver,kidney_left,kidney_right --out " + q(a) + common);
    const nlohmann::json jb =
        json("render " + atlas() + " --entries liver,kidney_right --out " + q(b) + common);
    ASSERT_EQ(ja["entries"].size(), 3u);
    ASSERT_EQ(jb["entries"].size(), 2u);
    EXPECT_EQ(jb["entries"][1]["name"], "kidney_right");
    int w = 0, h = 0;
    const auto ia = readIds(dir->path() / "with.id.png", w, h);
    const auto ib = readIds(dir->path() / "without.id.png", w, h);
    ASSERT_EQ(ia.size(), ib.size());
    // ids: with = {1 liver, 2 kidney_left, 3 kidney_right}; without = {1 liver, 2 kidney_right}.
    const std::map<int, int> remap = {{0, 0}, {1, 1}, {3, 2}};
    int64_t kidneyLeft = 0, others = 0;
    for (size_t i = 0; i < ia.size(); ++i) {
        if (ia[i] == 2) {
            ++kidneyLeft;
            EXPECT_EQ(ib[i], 0) << "pixel " << i << " still shows something where kidney_left was";
            continue;
        }
        others += ia[i] != 0;
        ASSERT_TRUE(remap.count(ia[i]));
        EXPECT_EQ(ib[i], remap.at(ia[i])) << "pixel " << i;
    }
    EXPECT_GT(kidneyLeft, 50);
    EXPECT_GT(others, 100);
    for (uint16_t id : ib) ASSERT_LE(id, 2);
}

TEST_F(RenderCli, FlagsOverrideTheScene) {
    const fs::path out = dir->path() / "override.png";
    const nlohmann::json j =
        json("render " + atlas() + " --scene " + q(scene("cut")) + " --out " + q(out) +
             " --entries liver,kidney_left@1 --view left --size 64x48 --no-cuts --rays 4 "
             "--steps 3 --colour 1,0,0.5");
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j["image"]["width"], 64);
    EXPECT_EQ(j["image"]["height"], 48);
    ASSERT_EQ(j["entries"].size(), 2u);
    EXPECT_EQ(j["entries"][0]["name"], "liver");
    EXPECT_EQ(j["entries"][1]["name"], "kidney_left");
    EXPECT_EQ(j["entries"][1]["version"], 1);
    EXPECT_EQ(j["entries"][0]["colour"], (std::vector<double>{1, 0, 0.5}));
    EXPECT_EQ(j["camera"]["view"], "left");
    EXPECT_EQ(j["cuts"], 0);
    EXPECT_EQ(j["quality"]["raysPerPixel"], 4);
    EXPECT_EQ(j["quality"]["stepsPerVoxel"], 3.0);
    EXPECT_EQ(j["rays"].get<int64_t>(), 4 * 64 * 48);

    // Without --json: a short summary naming the file and the time.
    const RunResult r = cli("render " + atlas() +
                            " --entries stomach --query-tag organ --query-tag paired --cut "
                            "'z>-15' --size 40x30 --blocky --out " +
                            q(dir->path() / "q.exr"));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("wrote " + (dir->path() / "q.exr").string()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("3 entries"), std::string::npos) << r.out;  // stomach + both kidneys
    EXPECT_NE(r.out.find(" s"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir->path() / "q.exr"));
}

TEST_F(RenderCli, OneEntryReadsOnlyItsGrid) {
    const nlohmann::json all = json("ls " + atlas());
    int masks = 0;
    for (const auto& e : all["entries"]) masks += e["kind"] == "mask";
    ASSERT_GE(masks, 15);
    const nlohmann::json j =
        json("render " + atlas() + " --entries kidney_left --size 64x64 --out " +
             q(dir->path() / "one.png"));
    ASSERT_EQ(j["entries"].size(), 1u);
    EXPECT_EQ(j["gridBytesRead"], j["entries"][0]["gridBlobBytes"]);
    EXPECT_LE(j["gridBytesFraction"].get<double>(), 0.10) << j.dump(2);
    // Lazy sources: only the bricks near the kidney's surface are sampled.
    EXPECT_LT(j["sourceBytesTouched"].get<double>(), 0.10 * j["sourceBytes"].get<double>());
    ASSERT_EQ(j["sources"].size(), 1u);
    EXPECT_EQ(j["sources"][0]["mapped"], true);
}

TEST_F(RenderCli, APathRendersNumberedFramesThatDiffer) {
    const fs::path path = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / "endoscopy.path.json";
    ASSERT_TRUE(fs::exists(path));
    // The shipped path, shortened to 3 frames of 64x64.
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(path));
    doc["frames"] = 3;
    const fs::path shortPath = dir->path() / "short.path.json";
    writeFile(shortPath, doc.dump());
    const fs::path frames = dir->path() / "frames";  // made by render
    const nlohmann::json j = json("render " + atlas() + " --scene " + q(scene("endoscopy")) +
                                  " --path " + q(shortPath) + " --size 64x64 --out " +
                                  q(frames.string() + "/"));
    ASSERT_TRUE(j.is_object());
    ASSERT_EQ(j["files"].size(), 3u);
    ASSERT_EQ(j["frames"].size(), 3u);
    EXPECT_GT(j["lengthMm"].get<double>(), 10.0);
    EXPECT_EQ(j["rays"].get<int64_t>(), 3 * 64 * 64);
    std::vector<std::vector<uint8_t>> images;
    for (int i = 0; i < 3; ++i) {
        const fs::path f = frames / ("frame_000" + std::to_string(i) + ".png");
        EXPECT_EQ(j["files"][i], f.string());
        ASSERT_TRUE(fs::exists(f)) << f;
        int w = 0, h = 0;
        images.push_back(readRgb(f, w, h));
        EXPECT_EQ(w, 64);
        EXPECT_EQ(h, 64);
    }
    EXPECT_FALSE(images[0] == images[1]);
    EXPECT_FALSE(images[1] == images[2]);
    // Nothing else is left in the directory (no probe, no partial frame).
    int count = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(frames)) ++count;
    EXPECT_EQ(count, 3);
    // The grids are read once for all the frames: as much as one frame reads.
    const nlohmann::json one = json("render " + atlas() + " --scene " + q(scene("endoscopy")) +
                                    " --size 16x16 --out " + q(dir->path() / "one_frame.png"));
    EXPECT_EQ(j["gridBytesRead"], one["gridBytesRead"]);
    // The text form names the frames.
    const RunResult r = cli("render " + atlas() + " --scene " + q(scene("endoscopy")) + " --path " +
                            q(shortPath) + " --size 16x16 --out " + q(frames));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("wrote 3 frames"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame_0002.png"), std::string::npos) << r.out;
}

TEST_F(RenderCli, BadPathsGiveOneErrorLineAndWriteNothing) {
    const auto write = [&](const std::string& name, const std::string& text) {
        writeFile(dir->path() / name, text);
        return q(dir->path() / name);
    };
    const std::string onePoint =
        write("one.path.json", R"({"format": "cryoatlas-path-1", "points": [[1, 2, 3]], "frames": 3})");
    const std::string still = write(
        "still.path.json",
        R"({"format": "cryoatlas-path-1", "points": [[1, 2, 3], [1, 2, 3]], "frames": 3})");
    const std::string noFrames = write(
        "none.path.json",
        R"({"format": "cryoatlas-path-1", "points": [[1, 2, 3], [4, 5, 6]], "frames": 0})");
    const std::string good = write(
        "good.path.json",
        R"({"format": "cryoatlas-path-1", "points": [[12, -24, -17], [20, -26, -17]], "frames": 2})");
    const std::string broken = write("broken.path.json", "{\"format\": ");
    writeFile(dir->path() / "a_file", "x");
    const fs::path out = dir->path() / "bad_frames";
    const std::string base = "render " + atlas() + " --scene " + q(scene("endoscopy")) +
                             " --size 16x16 --path ";
    struct Case {
        std::string args;
        int status;
        std::string says;
    };
    const std::vector<Case> cases = {
        {onePoint + " --out " + q(out), 1, "points"},
        {still + " --out " + q(out), 1, "every point is the same"},
        {noFrames + " --out " + q(out), 1, "frames"},
        {broken + " --out " + q(out), 1, "not valid JSON"},
        {q(dir->path() / "nothere.path.json") + " --out " + q(out), 1, "nothere.path.json"},
        {good + " --out " + q(dir->path() / "a_file"), 2, "not a directory"},
        {good + " --out " + q(dir->path() / "no" / "such" / "dir"), 2, "does not exist"},
        {good + " --aov depth --out " + q(out), 2, "--aov"},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.args);
        const RunResult r = cli(base + c.args);
        EXPECT_EQ(r.status, c.status) << r.err;
        test::expectOneErrorLine(r, c.says);
        EXPECT_TRUE(r.out.empty()) << r.out;
        EXPECT_FALSE(fs::exists(out));
    }
    // A frame that cannot be rendered (a scene value the renderer refuses) leaves no frame.
    const fs::path keep = dir->path() / "kept_frames";
    fs::create_directory(keep);
    const RunResult r = cli("render " + atlas() + " --entries nosuch --path " + good + " --out " +
                            q(keep));
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_TRUE(fs::is_empty(keep));
}

TEST_F(RenderCli, BadInputGivesOneErrorLineAndChangesNothing) {
    // A private copy, so that damaging it (a missing blob, a deleted entry) touches no other test.
    const fs::path copy = dir->path() / "copy";
    fs::copy(atlasDir(), copy, fs::copy_options::recursive);
    ASSERT_EQ(cli("rm " + q(copy) + " heart_ventricle -m gone").status, 0);
    const nlohmann::json liver = json("show " + q(copy) + " liver");
    writeFile(dir->path() / "broken.json", "{\"format\": \"cryoatlas-scene-1\", \"entries\": [");
    writeFile(dir->path() / "schema.json",
              R"({"format": "cryoatlas-scene-1", "entries": [{"name": "liver", "opacity": 2}]})");
    writeFile(dir->path() / "empty.json", R"({"format": "cryoatlas-scene-1", "entries": []})");
    const fs::path out = dir->path() / "bad.png";
    const std::string o = " --out " + q(out);

    struct Case {
        std::string args;
        int status;
        std::string says;
    };
    const std::vector<Case> cases = {
        {"--entries nosuch" + o, 1, "nosuch"},
        {"--entries liver@99" + o, 1, "version 99"},
        {"--entries liver@x" + o, 2, "liver@x"},
        {"--entries digestive-system" + o, 1, "group"},
        {"--entries heart_ventricle" + o, 1, "deleted"},
        {"--scene " + q(dir->path() / "broken.json") + o, 1, "not valid JSON"},
        {"--scene " + q(dir->path() / "schema.json") + o, 1, "opacity"},
        {"--scene " + q(dir->path() / "empty.json") + o, 1, "entries"},
        {"--scene " + q(dir->path() / "nothere.json") + o, 1, "nothere.json"},
        {"--entries liver --aov depth,colour" + o, 1, "colour"},
        {"--entries liver --size 100" + o, 2, "--size"},
        {"--entries liver --size 0x10" + o, 2, "--size"},
        {"--entries liver --rays 3" + o, 2, "--rays"},
        {"--entries liver --steps 0" + o, 2, "--steps"},
        {"--entries liver --colour red" + o, 2, "--colour"},
        {"--entries liver --cut 'w>3'" + o, 1, "w>3"},
        {"--entries liver --view sideways" + o, 1, "sideways"},
        {"--entries liver --out " + q(dir->path() / "bad.bmp"), 2, ".bmp"},
        {"--entries liver --out " + q(dir->path() / "no" / "dir.png"), 2, "does not exist"},
        {o, 2, "nothing to render"},
    };
    const auto before = snapshot(copy);
    for (const auto& c : cases) {
        SCOPED_TRACE(c.args);
        const RunResult r = cli("render " + q(copy) + " " + c.args);
        EXPECT_EQ(r.status, c.status) << r.err;
        test::expectOneErrorLine(r, c.says);
        EXPECT_TRUE(r.out.empty()) << r.out;
        EXPECT_FALSE(fs::exists(out));
    }
    EXPECT_TRUE(snapshot(copy) == before) << "a failed render changed the atlas";

    // A missing mask blob is a damaged atlas (exit 3); other entries still render.
    const fs::path blob = copy / "objects" / liver["blob"].get<std::string>().substr(0, 2) /
                          liver["blob"].get<std::string>();
    ASSERT_TRUE(fs::exists(blob)) << blob;
    fs::remove(blob);
    const auto damaged = snapshot(copy);
    const RunResult r = cli("render " + q(copy) + " --entries liver" + o);
    EXPECT_EQ(r.status, 3) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("missing"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_EQ(cli("render " + q(copy) + " --entries stomach" + o).status, 0);
    EXPECT_TRUE(snapshot(copy) == damaged);
}

}  // namespace
}  // namespace cryoatlas::test
