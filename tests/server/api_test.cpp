// The HTTP API against a real server on 127.0.0.1 (an ephemeral port) over the demo's atlas:
// every endpoint, the same bytes as the command line (mask hashes, images), jobs with their
// events and cancel, the conflict of two commits, and bad input of every kind answered with one
// JSON error object and a 4xx, the atlas unchanged byte for byte.
#include <gtest/gtest.h>

#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <thread>

#include <nlohmann/json.hpp>

#include "atlas/app/demo.h"
#include "atlas/core/hash.h"
#include "atlas/core/image_file.h"
#include "atlas/server/server.h"
#include "server/served.h"
#include "support/test_support.h"

namespace cryoatlas::test {
namespace {

using nlohmann::json;

class ApiTest : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir = new TempDir;
        app::Execution exec;
        app::runDemo({(dir->path() / "d").string(), ingest::PhantomOptions{}, false}, exec);
        served = new Served(atlasDir());
    }
    static void TearDownTestSuite() {
        delete served;
        delete dir;
    }
    static fs::path atlasDir() { return dir->path() / "d" / "atlas"; }
    static json readJson(const fs::path& p) { return json::parse(readFile(p)); }
    static fs::path example(const std::string& name) {
        return fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "phantom" / name;
    }
    static json post(const std::string& path, const json& body, int expect) {
        auto c = served->client();
        const auto r = c.Post(path.c_str(), body.dump(), "application/json");
        EXPECT_TRUE(r) << path;
        if (!r) return json();
        EXPECT_EQ(r->status, expect) << path << ": " << r->body.substr(0, 400);
        return json::parse(r->body, nullptr, false);
    }
    static json get(const std::string& path, int expect = 200) {
        auto c = served->client();
        const auto r = c.Get(path.c_str());
        EXPECT_TRUE(r) << path;
        if (!r) return json();
        EXPECT_EQ(r->status, expect) << path << ": " << r->body.substr(0, 400);
        return json::parse(r->body, nullptr, false);
    }
    /// Waits for a job to end; its last description.
    static json waitJob(const std::string& id) {
        for (int i = 0; i < 600; ++i) {
            const json j = get("/api/jobs/" + id);
            const std::string s = j.value("state", "");
            if (s == "done" || s == "failed" || s == "cancelled") return j;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        ADD_FAILURE() << "job " << id << " did not end";
        return json();
    }
    /// The pixels of a PNG or JPEG body, through the project's reader.
    static std::vector<uint8_t> decode(const std::string& bytes, const std::string& ext, int& w, int& h) {
        const fs::path f = dir->path() / ("decode" + ext);
        writeFile(f, bytes);
        ImageFileReader in(f);
        w = in.spec().width;
        h = in.spec().height;
        std::vector<uint8_t> px(size_t(w) * size_t(h) * size_t(in.spec().channels));
        in.read(in.spec().channels, 8, px.data());
        return px;
    }
    static inline TempDir* dir = nullptr;
    static inline Served* served = nullptr;
};

TEST_F(ApiTest, SourcesSlicesAndVoxels) {
    const json s = get("/api/sources");
    ASSERT_EQ(s["sources"].size(), 2u);
    EXPECT_EQ(s["sources"][0]["name"], "rgb");
    auto c = served->client();
    for (const char* axis : {"x", "y", "z"}) {
        const auto r = c.Get((std::string("/api/sources/rgb/slice?axis=") + axis + "&slice=60").c_str());
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << r->body;
        EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
        int w = 0, h = 0;
        decode(r->body, ".png", w, h);
        const std::string expected = std::string(axis) == "x" ? "192x128" : std::string(axis) == "y" ? "192x128" : "192x192";
        EXPECT_EQ(std::to_string(w) + "x" + std::to_string(h), expected) << axis;
        EXPECT_EQ(r->get_header_value("X-Slice-Size"), expected);
    }
    // The z slice's pixels are the source's voxels, as the CLI's slice writes them.
    const auto r = c.Get("/api/sources/rgb/slice?axis=z&slice=47");
    int w = 0, h = 0;
    const auto px = decode(r->body, ".png", w, h);
    const RunResult cli = runCli("slice '" + atlasDir().string() + "' --source rgb --z 47 --out '" +
                                     (dir->path() / "cli47.png").string() + "'",
                                 dir->path());
    ASSERT_EQ(cli.status, 0) << cli.err;
    int cw = 0, ch = 0;
    EXPECT_EQ(px, decode(readFile(dir->path() / "cli47.png"), ".png", cw, ch));
    // JPEG and a zoom, and a window on the CT.
    const auto j = c.Get("/api/sources/rgb/slice?axis=z&slice=47&format=jpeg&zoom=0.5");
    ASSERT_EQ(j->status, 200);
    EXPECT_EQ(j->get_header_value("Content-Type"), "image/jpeg");
    EXPECT_EQ(j->get_header_value("X-Slice-Size"), "96x96");
    const auto ct = c.Get("/api/sources/ct/slice?axis=y&slice=70&window=824,2224");
    EXPECT_EQ(ct->status, 200) << ct->body;

    const json v = get("/api/sources/rgb/voxel?x=60&y=82&z=40");
    EXPECT_EQ(v["value"].size(), 3u);
    bool liver = false;
    for (const auto& e : v["entries"]) liver = liver || e["entry"] == "liver";
    EXPECT_TRUE(liver) << v.dump();
    EXPECT_EQ(get("/api/sources/rgb/voxel?x=999&y=0&z=0", 400)["field"], "/voxel");
}

TEST_F(ApiTest, TheWorkbenchIsServedFromTheBinaryOrFromAWebRoot) {
    auto c = served->client();
    // Embedded: the checkout's own files, byte for byte, with their content types.
    const fs::path web = fs::path(CRYOATLAS_SOURCE_DIR) / "atlas" / "web";
    const auto page = c.Get("/");
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 200);
    EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
    EXPECT_EQ(page->body, readFile(web / "index.html"));
    const auto js = c.Get("/app/js/main.js");
    ASSERT_TRUE(js);
    EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
    EXPECT_EQ(js->body, readFile(web / "js" / "main.js"));
    EXPECT_EQ(c.Get("/app/js/absent.js")->status, 404);
    EXPECT_EQ(c.Get("/app/js/../../atlas.sqlite")->status, 400);

    // --web-root: read from the directory on each request, so an edit shows without a rebuild.
    const fs::path root = dir->path() / "web";
    fs::create_directories(root / "js");
    writeFile(root / "index.html", "<!doctype html><title>one</title>");
    writeFile(root / "js" / "main.js", "export const a = 1;");
    server::ServerOptions o;
    o.webRoot = root;
    Served own(atlasDir(), o);
    auto d = own.client();
    EXPECT_EQ(d.Get("/")->body, "<!doctype html><title>one</title>");
    writeFile(root / "index.html", "<!doctype html><title>two</title>");
    EXPECT_EQ(d.Get("/")->body, "<!doctype html><title>two</title>");
    const auto mine = d.Get("/app/js/main.js");
    EXPECT_EQ(mine->body, "export const a = 1;");
    EXPECT_EQ(mine->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
    EXPECT_EQ(d.Get("/app/js")->status, 404);  // a directory is no file
    EXPECT_EQ(d.Get("/app/workbench.css")->status, 404);
}

TEST_F(ApiTest, SamplesFitAndPreviewGiveWhatTheCommandLineGives) {
    const json recipe = readJson(example("kidney_left.recipe.json"));
    const json outlines = recipe["steps"][0]["ellipsoids"]["classes"][0]["outlines"];
    const json samples = post("/api/samples", {{"source", "rgb"}, {"outlines", outlines}}, 200);
    EXPECT_EQ(samples["perOutline"].size(), 3u);
    const json fit = post("/api/fit", {{"source", "rgb"}, {"outlines", outlines}, {"f", 2.0}}, 200);
    EXPECT_EQ(fit["kept"].get<int>() + fit["rejected"].get<int>(), int(samples["triples"].size()));
    EXPECT_EQ(fit["shadows"].size(), 3u);
    int kept = 0;
    for (const auto& t : fit["keptTriples"]) kept += t[3].get<int>();
    EXPECT_EQ(kept, fit["kept"].get<int>());

    // The preview's slices equal the CLI's dry run (its --preview-z outline is drawn from the
    // same mask), and the whole-volume job gives the CLI's hash.
    const json p = post("/api/preview",
                        {{"recipe", recipe}, {"planes", {{{"axis", "z"}, {"slice", 47}}, {{"axis", "x"}, {"slice", 148}}}}},
                        200);
    ASSERT_EQ(p["slices"].size(), 2u);
    EXPECT_GT(p["slices"][0]["voxels"].get<int64_t>(), 100);
    const RunResult dry = runCli("segment '" + atlasDir().string() + "' --recipe '" +
                                     example("kidney_left.recipe.json").string() + "' --json",
                                 dir->path());
    ASSERT_EQ(dry.status, 0) << dry.err;
    const json job = post("/api/jobs", {{"kind", "run"}, {"recipe", recipe}}, 202);
    const json done = waitJob(job["id"]);
    EXPECT_EQ(done["state"], "done") << done.dump();
    EXPECT_EQ(done["result"]["hash"], json::parse(dry.out)["hash"]);
    ASSERT_EQ(done["result"]["steps"].size(), recipe["steps"].size());
    EXPECT_GT(done["result"]["steps"][0]["volumeMm3"].get<double>(), 0.0);
}

TEST_F(ApiTest, EntriesLogDiffAndCommitWithExpectVersion) {
    const json ls = get("/api/entries?tag=organ&under=urinary-system");
    ASSERT_EQ(ls["entries"].size(), 2u);
    EXPECT_EQ(ls["entries"][0]["entry"], "kidney_left");
    const json show = get("/api/entries/liver?version=1");
    EXPECT_EQ(show["recipe"]["format"], "cryoatlas-recipe-2");
    EXPECT_EQ(get("/api/entries/liver/log")["versions"].size(), 1u);

    json recipe = show["recipe"];
    recipe["steps"][0]["ellipsoids"]["classes"][0].erase("ellipsoid");
    recipe["steps"][0]["ellipsoids"]["classes"][0]["f"] = 2.0;
    // Two clients commit on top of version 1 at once: one wins, the other gets 409 naming it.
    auto commit = [&] {
        auto c = served->client();
        const json body = {{"recipe", recipe}, {"message", "tighter f"}, {"expectVersion", 1}};
        const auto r = c.Post("/api/entries/liver/versions", body.dump(), "application/json");
        return std::make_pair(r ? r->status : -1, r ? r->body : std::string());
    };
    auto a = std::async(std::launch::async, commit), b = std::async(std::launch::async, commit);
    const auto ra = a.get(), rb = b.get();
    const std::set<int> statuses = {ra.first, rb.first};
    EXPECT_EQ(statuses, (std::set<int>{201, 409})) << ra.second << rb.second;
    const json lost = json::parse(ra.first == 409 ? ra.second : rb.second);
    EXPECT_EQ(lost["version"]["version"], 2) << lost.dump();
    EXPECT_EQ(lost["field"], "/expectVersion");
    EXPECT_EQ(get("/api/entries/liver/log")["versions"].size(), 2u);  // nothing lost, nothing extra

    const json d = get("/api/diff?from=liver@1&to=liver@2&axis=z&slice=40");
    EXPECT_GT(d["voxels"]["removed"].get<int64_t>(), 0);
    EXPECT_TRUE(d["overlay"]["png"].is_string());
}

TEST_F(ApiTest, RenderGivesTheCommandLinesImageAndSupersedes) {
    json scene = readJson(example("cut.scene.json"));
    auto c = served->client();
    const json body = {{"scene", scene}, {"width", 160}, {"height", 120}};
    const auto r = c.Post("/api/render", body.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json stats = json::parse(r->get_header_value("X-Render-Stats"));
    EXPECT_GT(stats["hits"].get<int64_t>(), 0);
    const fs::path out = dir->path() / "cli_cut.png";
    const RunResult cli = runCli("render '" + atlasDir().string() + "' --scene '" +
                                     example("cut.scene.json").string() + "' --size 160x120 --out '" + out.string() + "'",
                                 dir->path());
    ASSERT_EQ(cli.status, 0) << cli.err;
    int w = 0, h = 0, cw = 0, ch = 0;
    EXPECT_EQ(decode(r->body, ".png", w, h), decode(readFile(out), ".png", cw, ch));
    // Again: the grids are kept from the first render (nothing read), the image is the same.
    const auto again = c.Post("/api/render", body.dump(), "application/json");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->body, r->body);
    EXPECT_GT(stats["gridBytesRead"].get<int64_t>(), 0);
    EXPECT_EQ(json::parse(again->get_header_value("X-Render-Stats"))["gridBytesRead"], 0);

    // A render superseded by a newer one from the same client answers 409; the newer one 200.
    const json big = {{"scene", scene}, {"width", 1024}, {"height", 1024}, {"client", "view-1"}};
    auto first = std::async(std::launch::async, [&] {
        auto k = served->client();
        const auto x = k.Post("/api/render", big.dump(), "application/json");
        return x ? x->status : -1;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    const auto t0 = std::chrono::steady_clock::now();
    const json small = {{"scene", scene}, {"width", 64}, {"height", 64}, {"client", "view-1"}};
    const auto second = c.Post("/api/render", small.dump(), "application/json");
    EXPECT_EQ(second->status, 200);
    EXPECT_EQ(first.get(), 409);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
}

TEST_F(ApiTest, ProgressiveFrameIsACoarsePassThenTheRest) {
    const json scene = readJson(example("composition.scene.json"));
    auto c = served->client();
    const auto render = [&](const json& extra) {
        json body = {{"scene", scene}, {"width", 130}, {"height", 98}};
        body.update(extra);
        const auto r = c.Post("/api/render", body.dump(), "application/json");
        EXPECT_TRUE(r);
        return std::pair{r ? r->status : -1, r ? *r : httplib::Response()};
    };
    const auto statsOf = [](const httplib::Response& r) {
        return json::parse(r.get_header_value("X-Render-Stats"));
    };
    const auto [wholeStatus, whole] = render(json::object());
    ASSERT_EQ(wholeStatus, 200) << whole.body;
    const auto [coarseStatus, coarse] = render({{"client", "view-p"}, {"pass", "coarse"}});
    ASSERT_EQ(coarseStatus, 200) << coarse.body;
    int w = 0, h = 0;
    decode(coarse.body, ".png", w, h);
    EXPECT_EQ(w, 33);
    EXPECT_EQ(h, 25);
    EXPECT_EQ(statsOf(coarse)["pass"], "coarse");
    const auto [restStatus, rest] = render({{"client", "view-p"}, {"pass", "rest"}});
    ASSERT_EQ(restStatus, 200) << rest.body;
    EXPECT_EQ(rest.body, whole.body) << "the two passes give the whole frame's bytes";
    EXPECT_EQ(statsOf(rest)["pass"], "rest");
    EXPECT_EQ(statsOf(coarse)["rays"].get<int64_t>() + statsOf(rest)["rays"].get<int64_t>(),
              statsOf(whole)["rays"].get<int64_t>());
    // Another camera is another frame: its rest pass renders the whole frame.
    json moved = scene;
    moved["camera"]["view"] = "left";
    json body = {{"scene", moved}, {"width", 130}, {"height", 98}, {"client", "view-p"}, {"pass", "rest"}};
    const auto other = c.Post("/api/render", body.dump(), "application/json");
    ASSERT_EQ(other->status, 200) << other->body;
    EXPECT_EQ(statsOf(*other)["pass"], "whole");
    EXPECT_EQ(statsOf(*other)["rays"], statsOf(whole)["rays"]);
    // A pass without a client, or an unknown pass, is refused.
    EXPECT_EQ(render({{"pass", "coarse"}}).first, 400);
    EXPECT_EQ(render({{"client", "view-p"}, {"pass", "half"}}).first, 400);
}

TEST_F(ApiTest, JobsReportProgressAndACancelledJobChangesNothing) {
    // Events: progress, then done.
    const json recipe = readJson(example("liver.recipe.json"));
    const json job = post("/api/jobs", {{"kind", "replay"}, {"entries", {"kidney_left"}}}, 202);
    auto c = served->client();
    std::string events;
    c.Get(("/api/jobs/" + job["id"].get<std::string>() + "/events").c_str(),
          [&](const char* data, size_t n) {
              events.append(data, n);
              return true;
          });
    EXPECT_NE(events.find("event: progress"), std::string::npos) << events;
    EXPECT_NE(events.find("event: done"), std::string::npos) << events;
    const json replayed = get("/api/jobs/" + job["id"].get<std::string>());
    EXPECT_EQ(replayed["result"]["matched"], 1);

    // A commit job cancelled before it runs (a long job ahead of it in the queue) writes nothing.
    const auto before = snapshot(atlasDir());
    const json slow = post("/api/jobs", {{"kind", "replay"}}, 202);
    const json commitJob = post("/api/jobs", {{"kind", "commit"}, {"entry", "liver_cancelled"}, {"recipe", recipe}}, 202);
    post("/api/jobs/" + commitJob["id"].get<std::string>() + "/cancel", json::object(), 202);
    EXPECT_EQ(waitJob(commitJob["id"])["state"], "cancelled");
    waitJob(slow["id"]);
    EXPECT_EQ(get("/api/entries/liver_cancelled", 404)["status"], 404);
    // The replay job only read.
    EXPECT_TRUE(snapshot(atlasDir()) == before);

    // An export job, and its download.
    const json ex = post("/api/jobs", {{"kind", "export"}, {"format", "seg.nrrd"}, {"selection", {{"query", {{"under", "urinary-system"}}}}}}, 202);
    const json exDone = waitJob(ex["id"]);
    ASSERT_EQ(exDone["state"], "done") << exDone.dump();
    const auto file = c.Get(exDone["download"].get<std::string>().c_str());
    ASSERT_EQ(file->status, 200);
    EXPECT_EQ(file->body.substr(0, 4), "NRRD");
    const auto direct = c.Get("/api/export?format=stl&entries=kidney_left");
    ASSERT_EQ(direct->status, 200);
    EXPECT_GT(direct->body.size(), 1000u);
}

TEST_F(ApiTest, BadInputIsOneJsonErrorAndChangesNothing) {
    const auto before = snapshot(atlasDir());
    auto c = served->client();
    struct Case {
        std::string method, path, body;
        int status;
        std::string mentions;
    };
    const json recipe = readJson(example("liver.recipe.json"));
    json badRecipe = recipe;
    badRecipe["steps"].push_back({{"op", "open"}, {"radius", -1}});
    json imported = recipe;
    imported["steps"][0] = {{"op", "classify"}, {"imported", {{"file", "/etc/passwd"}, {"hash", std::string(64, 'a')}, {"label", 1}}}};
    const std::vector<Case> cases = {
        {"POST", "/api/fit", "{not json", 400, "not valid JSON"},
        {"POST", "/api/fit", R"({"source": "rgb", "outlines": [], "f": 2})", 400, "outlines"},
        {"POST", "/api/fit", R"({"source": "nope", "outlines": [{"axis": "z", "slice": 1, "polygon": [[0,0],[4,0],[4,4]]}], "f": 2})", 404, "nope"},
        {"GET", "/api/sources/nope/slice?axis=z&slice=1", "", 404, "nope"},
        {"GET", "/api/sources/..%2F..%2Fetc/slice?axis=z&slice=1", "", 400, ".."},
        {"GET", "/api/entries/..", "", 400, "'..'"},
        {"GET", "/api/entries/a%20b", "", 400, "not a name"},
        {"GET", "/api/entries/ghost", "", 404, "ghost"},
        {"GET", "/api/sources/rgb/slice?axis=w&slice=1", "", 400, "axis"},
        {"GET", "/api/sources/rgb/slice?axis=z&slice=9999", "", 400, "outside"},
        {"POST", "/api/preview", json({{"recipe", badRecipe}, {"planes", {{{"axis", "z"}, {"slice", 3}}}}}).dump(), 400, "radius"},
        {"POST", "/api/preview", json({{"recipe", imported}, {"planes", {{{"axis", "z"}, {"slice", 3}}}}}).dump(), 400, "reads no file"},
        {"POST", "/api/entries/liver/versions", json({{"recipe", badRecipe}}).dump(), 400, "radius"},
        {"POST", "/api/entries/bad%20name/versions", json({{"recipe", recipe}}).dump(), 400, "not a name"},
        {"POST", "/api/jobs", R"({"kind": "explode"})", 400, "kind"},
        {"GET", "/api/jobs/job-999", "", 404, "job-999"},
        {"GET", "/api/nowhere", "", 404, "no such endpoint"},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.method + " " + k.path);
        const auto r = k.method == "GET" ? c.Get(k.path.c_str()) : c.Post(k.path.c_str(), k.body, "application/json");
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, k.status) << r->body;
        const json e = json::parse(r->body, nullptr, false);
        ASSERT_TRUE(e.is_object()) << r->body;
        EXPECT_EQ(e["status"], k.status);
        EXPECT_NE(e.value("error", "").find(k.mentions), std::string::npos) << r->body;
        if (k.mentions == "radius") {  // the schema's complaint points into the request
            EXPECT_EQ(e.value("field", ""), "/recipe/steps/" + std::to_string(recipe["steps"].size()) + "/radius");
        }
    }
    // A body over the limit.
    const std::string huge(17u << 20, 'x');
    const auto r = c.Post("/api/fit", huge, "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413);
    EXPECT_TRUE(json::parse(r->body, nullptr, false).is_object()) << r->body;
    // A cross-site write.
    httplib::Headers origin = {{"Origin", "http://evil.example"}};
    const auto cross = c.Post("/api/entries/liver/versions", origin, json({{"recipe", recipe}}).dump(), "application/json");
    EXPECT_EQ(cross->status, 403);
    EXPECT_TRUE(snapshot(atlasDir()) == before) << "a refused request changed the atlas";
}

TEST(ApiSafety, TokensReadOnlyModeAndBindAddresses) {
    TempDir dir;
    app::Execution exec;
    ingest::PhantomOptions small;
    small.size = {48, 48, 32};
    app::runDemo({(dir.path() / "d").string(), small, false}, exec);
    const fs::path atlas = dir.path() / "d" / "atlas";
    // A non-loopback address needs a token or read-only mode.
    server::ServerOptions open;
    open.atlas = atlas;
    open.bind = "0.0.0.0";
    EXPECT_THROW(server::AtlasServer{open}, UsageError);

    server::ServerOptions withToken;
    withToken.token = "0123456789abcdef0123";
    Served s(atlas, withToken);
    auto c = s.client();
    EXPECT_EQ(c.Get("/api/sources")->status, 401);
    c.set_bearer_token_auth(withToken.token.c_str());
    EXPECT_EQ(c.Get("/api/sources")->status, 200);
    c.set_bearer_token_auth("wrong");
    EXPECT_EQ(c.Get("/api/sources")->status, 401);

    server::ServerOptions readOnly;
    readOnly.readOnly = true;
    const auto before = snapshot(atlas);
    Served ro(atlas, readOnly);
    auto r = ro.client();
    EXPECT_EQ(r.Get("/api/entries")->status, 200);
    const auto w = r.Post("/api/entries/x/versions", R"({"recipe": {}})", "application/json");
    EXPECT_EQ(w->status, 403);
    EXPECT_EQ(json::parse(w->body)["status"], 403);
    EXPECT_TRUE(snapshot(atlas) == before);
}

}  // namespace
}  // namespace cryoatlas::test
