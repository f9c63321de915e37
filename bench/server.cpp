// bench_server: the HTTP API's figures (issue "one service layer"), measured on the real
// `cryoatlas serve` process driven over loopback, each beside its goal:
//  - a 2048 x 1216 RGB slice (the Visible Human's size) of a 2048 x 1216 x 100 source, PNG and
//    JPEG, end to end and server side (the Server-Timing header);
//  - a preview of a 3-step recipe (classify, region, open) on three 2048 x 1216 slices after an
//    f change;
//  - a 512 x 512 render of the demo atlas, and how soon a render superseded by a newer one from
//    the same client stops;
//  - a whole-volume run on 512 x 512 x 250 as a job: the longest gap between its progress
//    events, and how soon a cancel is honoured;
//  - load: N clients (default 20) fetching slices and renders for a bounded time (default 30 s)
//    while one commits every second: failures, lost commits, p50 and p99 latency, the server's
//    resident memory.
// Usage: bench_server [--clients N] [--seconds S]. Medians of repeated requests. It binds
// 127.0.0.1 only, writes under the system temp directory and removes what it wrote.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/demo.h"
#include "atlas/app/source_io.h"
#include "atlas/core/hash.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "ingest/phantom.h"

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using cryoatlas::Dims;

namespace {

double msSince(Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t i = std::min(v.size() - 1, size_t(std::ceil(p * double(v.size())) - 1));
    return v[i];
}

/// The server's own time from its Server-Timing header ("app;dur=12.3"), in ms; -1 without one.
double serverMs(const httplib::Result& r) {
    const std::string h = r->get_header_value("Server-Timing");
    const size_t p = h.find("dur=");
    return p == std::string::npos ? -1.0 : std::atof(h.c_str() + p + 4);
}

/// `cryoatlas serve ATLAS --port 0` as a child process; the port from the line it prints.
class ServerProcess {
public:
    explicit ServerProcess(const fs::path& atlas) {
        int out[2];
        if (pipe(out) != 0) throw std::runtime_error("pipe failed");
        mPid = fork();
        if (mPid == 0) {
            dup2(out[1], 1);
            close(out[0]);
            close(out[1]);
            const std::string a = atlas.string();
            execl(CRYOATLAS_BINARY, CRYOATLAS_BINARY, "serve", a.c_str(), "--port", "0", "--quiet",
                  static_cast<char*>(nullptr));
            _exit(127);
        }
        close(out[1]);
        std::string line;
        char c = 0;
        while (read(out[0], &c, 1) == 1 && c != '\n') line += c;
        close(out[0]);
        const size_t colon = line.rfind(':');
        if (line.find("serving") != 0 || colon == std::string::npos)
            throw std::runtime_error("cryoatlas serve did not start: '" + line + "'");
        mPort = std::atoi(line.c_str() + colon + 1);
    }
    ~ServerProcess() {
        kill(mPid, SIGTERM);
        int status = 0;
        waitpid(mPid, &status, 0);
    }
    int port() const { return mPort; }
    /// The server's resident memory in MiB: all of it (VmRSS, which counts the pages of the
    /// memory-mapped sources that were read) and its anonymous part (RssAnon: heaps and stacks).
    std::pair<double, double> memoryMiB() const {
        std::ifstream in("/proc/" + std::to_string(mPid) + "/status");
        std::string line;
        double rss = 0, anon = 0;
        while (std::getline(in, line)) {
            if (line.rfind("VmRSS:", 0) == 0) rss = std::atof(line.c_str() + 6) / 1024.0;
            if (line.rfind("RssAnon:", 0) == 0) anon = std::atof(line.c_str() + 8) / 1024.0;
        }
        return {rss, anon};
    }

private:
    pid_t mPid = -1;
    int mPort = 0;
};

httplib::Client client(int port) {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(300, 0);
    c.set_keep_alive(true);
    c.set_tcp_nodelay(true);
    return c;
}

json readJson(const fs::path& p) {
    std::ifstream in(p);
    return json::parse(in);
}

/// The demo's liver recipe moved onto a phantom of other dims (the phantom's field of view is
/// fixed in mm, so scaling voxel coordinates per axis keeps the anatomy), on `source`.
json scaledLiverRecipe(const Dims& from, const Dims& to, const std::string& source,
                       const std::string& hash) {
    json r = readJson(fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom/liver.recipe.json");
    const double s[3] = {double(to[0]) / double(from[0]), double(to[1]) / double(from[1]),
                         double(to[2]) / double(from[2])};
    auto scale = [&](double v, int axis) { return (v + 0.5) * s[axis] - 0.5; };
    r["source"] = {{"name", source}, {"hash", hash}};
    for (json& step : r["steps"]) {
        if (step["op"] == "classify")
            for (json& cls : step["ellipsoids"]["classes"])
                for (json& o : cls["outlines"]) {
                    o["slice"] = int64_t(std::lround(scale(o["slice"].get<double>(), 2)));
                    for (json& p : o["polygon"]) p = {scale(p[0], 0), scale(p[1], 1)};
                }
        if (step["op"] == "region")
            for (const char* k : {"min", "max"})
                for (int a = 0; a < 3; ++a)
                    step["box"][k][size_t(a)] = int64_t(std::lround(scale(step["box"][k][size_t(a)].get<double>(), a)));
        if (step["op"] == "components")
            for (json& seed : step["seeds"])
                for (int a = 0; a < 3; ++a) seed[size_t(a)] = int64_t(std::lround(scale(seed[size_t(a)].get<double>(), a)));
    }
    return r;
}

/// A phantom of `size` (no supersampling: this is about speed) stored as RGB source `name`.
std::string addPhantomSource(const fs::path& atlasDir, const std::string& name, const Dims& size) {
    cryoatlas::ingest::PhantomOptions o;
    o.size = size;
    o.supersample = 1;
    cryoatlas::ingest::Phantom p = cryoatlas::ingest::makePhantom(o);
    cryoatlas::store::Atlas atlas = cryoatlas::store::Atlas::open(atlasDir);
    cryoatlas::AnyVolume v = std::move(p.rgb);
    return cryoatlas::app::storeSource(atlas, name, "rgb", v, {{"bench", "bench_server"}}).contentHash;
}

/// Server-sent events of a job, each (event name, data, ms since `t0`), until its end.
struct JobEvents {
    std::vector<std::pair<std::string, double>> events;
    json last;
};
JobEvents watchJob(int port, const std::string& id, Clock::time_point t0,
                   const std::function<void(const std::string&)>& onEvent = {}) {
    JobEvents out;
    std::string buffer;
    auto c = client(port);
    c.Get(("/api/jobs/" + id + "/events").c_str(), [&](const char* data, size_t n) {
        buffer.append(data, n);
        size_t end;
        while ((end = buffer.find("\n\n")) != std::string::npos) {
            const std::string block = buffer.substr(0, end);
            buffer.erase(0, end + 2);
            std::string event, payload;
            size_t pos = 0;
            while (pos < block.size()) {
                size_t nl = block.find('\n', pos);
                if (nl == std::string::npos) nl = block.size();
                const std::string line = block.substr(pos, nl - pos);
                if (line.rfind("event: ", 0) == 0) event = line.substr(7);
                if (line.rfind("data: ", 0) == 0) payload = line.substr(6);
                pos = nl + 1;
            }
            out.events.emplace_back(event, msSince(t0));
            out.last = json::parse(payload, nullptr, false);
            if (onEvent) onEvent(event);
        }
        return true;
    });
    return out;
}

std::string postJob(int port, const json& body) {
    auto c = client(port);
    const auto r = c.Post("/api/jobs", body.dump(), "application/json");
    if (!r || r->status != 202) throw std::runtime_error("job refused: " + (r ? r->body : std::string("no reply")));
    return json::parse(r->body)["id"];
}

void row(const std::string& what, const std::string& ours, const std::string& goal, bool met) {
    std::printf("%-62s %24s   goal %-10s %s\n", what.c_str(), ours.c_str(), goal.c_str(), met ? "met" : "MISSED");
}

std::string fmt(const char* f, double a, double b = 0) {
    char s[96];
    std::snprintf(s, sizeof s, f, a, b);
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    cryoatlas::bench::Arguments args(argc, argv, "[--clients N] [--seconds S]");
    const int clients = int(args.integer("--clients", 20, 1, 1000));
    const double seconds = args.number("--seconds", 30, 1, 600);
    args.finish();
    const fs::path dir = fs::temp_directory_path() / ("cryoatlas-bench-server-" + std::to_string(getpid()));
    fs::remove_all(dir);
    struct Cleanup {
        fs::path d;
        ~Cleanup() { fs::remove_all(d); }
    } cleanup{dir};

    std::printf("bench_server: cryoatlas serve on 127.0.0.1, driven over loopback; %u hardware threads\n",
                std::thread::hardware_concurrency());
    const auto tSetup = Clock::now();
    cryoatlas::app::Execution exec;
    const cryoatlas::app::DemoResult demo = cryoatlas::app::runDemo({(dir / "demo").string(), {}, false}, exec);
    const fs::path atlas = demo.atlas;
    const Dims demoDims = demo.rgb.dims;
    const Dims vhDims{2048, 1216, 100}, bodyDims{512, 512, 250};
    const std::string vhHash = addPhantomSource(atlas, "vh", vhDims);
    const std::string bodyHash = addPhantomSource(atlas, "body", bodyDims);
    std::printf("setup (demo atlas, a 2048x1216x100 and a 512x512x250 RGB source): %.1f s\n\n",
                msSince(tSetup) / 1000.0);

    ServerProcess server(atlas);
    const int port = server.port();
    auto c = client(port);
    int failures = 0;

    // 1. Slices of the Visible Human's size.
    for (const std::string format : {"png&quality=1", "png&quality=0", "jpeg"}) {
        std::vector<double> e2e, srv;
        for (int i = 0; i < 15; ++i) {
            const std::string path = "/api/sources/vh/slice?axis=z&slice=" + std::to_string(20 + 4 * i) + "&format=" + format;
            const auto t = Clock::now();
            const auto r = c.Get(path.c_str());
            const double ms = msSince(t);
            if (!r || r->status != 200) { ++failures; continue; }
            if (i > 0) {  // the first maps the source
                e2e.push_back(ms);
                srv.push_back(serverMs(r));
            }
        }
        const double m = cryoatlas::bench::median(e2e);
        row("slice 2048x1216 of 2048x1216x100, " + format + " (e2e / server)",
            fmt("%.1f / %.1f ms", m, cryoatlas::bench::median(srv)), "<= 30 ms", m <= 30);
    }

    // 2. Preview of 3 steps on three 2048x1216 slices after an f change.
    {
        json recipe = scaledLiverRecipe(demoDims, vhDims, "vh", vhHash);
        recipe["steps"] = json::array({recipe["steps"][0], recipe["steps"][1], recipe["steps"][2]});
        std::vector<double> e2e, srv, run;
        for (int i = 0; i < 11; ++i) {
            recipe["steps"][0]["ellipsoids"]["classes"][0]["f"] = i % 2 ? 2.5 : 3.0;
            const json body = {{"recipe", recipe},
                               {"planes", {{{"axis", "z"}, {"slice", 30}}, {{"axis", "z"}, {"slice", 45}}, {{"axis", "z"}, {"slice", 60}}}}};
            const auto t = Clock::now();
            const auto r = c.Post("/api/preview", body.dump(), "application/json");
            const double ms = msSince(t);
            if (!r || r->status != 200) {
                ++failures;
                std::printf("preview failed: %s\n", r ? r->body.substr(0, 300).c_str() : "no reply");
                continue;
            }
            if (i > 0) {
                e2e.push_back(ms);
                srv.push_back(serverMs(r));
                run.push_back(1000.0 * json::parse(r->body).value("runSeconds", 0.0));
            }
            if (i == 1) {
                const json j = json::parse(r->body);
                std::printf("  preview plan %s, voxels on the slices:", j.value("plan", "").c_str());
                for (const json& s : j["slices"]) std::printf(" %lld", (long long)s.value("voxels", int64_t(0)));
                std::printf("\n");
            }
        }
        const double m = cryoatlas::bench::median(e2e);
        row("preview, 3 steps on three 2048x1216 slices, f changed (e2e / server)",
            fmt("%.1f / %.1f ms", m, cryoatlas::bench::median(srv)), "<= 50 ms", m <= 50);
        std::printf("  of which the steps themselves (fit, classify, region, open on the slabs): %.1f ms\n",
                    cryoatlas::bench::median(run));
    }

    // 3. A 512x512 render of the demo atlas, and a superseded render.
    const json scene = readJson(fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom/composition.scene.json");
    {
        // The 3-D view's frames: 1 ray per pixel (as the example scenes have it). The server's
        // own share is the time beyond the ray casting (the trace in X-Render-Stats).
        for (const char* name : {"composition", "cut"}) {
            const json s = readJson(fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom" / (std::string(name) + ".scene.json"));
            std::vector<double> e2e, trace;
            for (int i = 0; i < 9; ++i) {
                const json body = {{"scene", s}, {"width", 512}, {"height", 512}, {"format", "jpeg"}};
                const auto t = Clock::now();
                const auto r = c.Post("/api/render", body.dump(), "application/json");
                const double ms = msSince(t);
                if (!r || r->status != 200) { ++failures; continue; }
                if (i > 0) {
                    e2e.push_back(ms);
                    const json stats = json::parse(r->get_header_value("X-Render-Stats"), nullptr, false);
                    trace.push_back(stats.is_object() ? 1000.0 * stats["seconds"].value("trace", 0.0) : 0.0);
                }
            }
            const double m = cryoatlas::bench::median(e2e), tr = cryoatlas::bench::median(trace);
            row(std::string("render 512x512 JPEG, demo atlas, ") + name + ".scene (e2e / ray casting)",
                fmt("%.1f / %.1f ms", m, tr), "<= 60 ms", m <= 60);
            std::printf("  of which beyond the ray casting (selection, grids, encoding, HTTP): %.1f ms\n", m - tr);
        }

        std::vector<double> stops;
        for (int i = 0; i < 7; ++i) {
            std::atomic<double> answeredAt{-1};
            int status = 0;
            const auto t0 = Clock::now();
            std::thread slow([&] {
                auto cs = client(port);
                json body = {{"scene", scene}, {"width", 1024}, {"height", 1024}, {"client", "bench-view"}};
                body["scene"]["quality"]["rays_per_pixel"] = 4;
                const auto r = cs.Post("/api/render", body.dump(), "application/json");
                answeredAt = msSince(t0);
                status = r ? r->status : -1;
            });
            std::this_thread::sleep_for(std::chrono::milliseconds(150));
            auto cn = client(port);
            const double sentAt = msSince(t0);
            const json body = {{"scene", scene}, {"width", 128}, {"height", 128}, {"client", "bench-view"}};
            const auto r = cn.Post("/api/render", body.dump(), "application/json");
            slow.join();
            if (status != 409 || !r || r->status != 200) {
                ++failures;
                std::printf("  supersede run %d: the first render answered %d (expected 409)\n", i, status);
                continue;
            }
            stops.push_back(answeredAt - sentAt);
        }
        const double stop = cryoatlas::bench::median(stops);
        row("superseded render stops after the newer one arrives", fmt("%.1f ms", stop), "<= 20 ms", stop <= 20);
    }

    // 4. A whole-volume run as a job: progress gaps and cancel.
    {
        const json recipe = scaledLiverRecipe(demoDims, bodyDims, "body", bodyHash);
        const auto t0 = Clock::now();
        const std::string id = postJob(port, {{"kind", "run"}, {"recipe", recipe}});
        const JobEvents ev = watchJob(port, id, t0);
        double gap = 0, prev = 0;
        for (const auto& [name, at] : ev.events) {
            gap = std::max(gap, at - prev);
            prev = at;
        }
        std::printf("  run on 512x512x250: %zu events over %.0f ms, state %s\n", ev.events.size(), prev,
                    ev.last.value("state", "").c_str());
        if (ev.last.value("state", "") != "done") ++failures;
        row("whole-volume run 512x512x250: longest gap between progress events", fmt("%.0f ms", gap), "<= 250 ms", gap <= 250);

        // A longer recipe for the cancels (more steps of ball morphology), so that they land
        // inside different steps while it runs.
        json longer = recipe;
        for (int k = 0; k < 24; ++k)
            longer["steps"].push_back({{"op", k % 2 ? "close" : "open"}, {"radius", 2}, {"unit", "voxel"}, {"element", "ball"}});
        // The cancels land at 7 moments spread over the run's own length, measured first (a
        // fixed schedule let a fast machine finish the run before most of them).
        double runMs = 0.0;
        {
            const auto t0 = Clock::now();
            const JobEvents e = watchJob(port, postJob(port, {{"kind", "run"}, {"recipe", longer}}), t0);
            runMs = e.events.empty() ? 0.0 : e.events.back().second;
        }
        std::printf("  the longer run alone: %.0f ms\n", runMs);
        std::vector<double> cancels;
        for (int i = 0; i < 7; ++i) {
            const auto t1 = Clock::now();
            const std::string jid = postJob(port, {{"kind", "run"}, {"recipe", longer}});
            std::atomic<double> cancelledAt{-1}, cancelSent{-1};
            std::atomic<bool> running{false};
            std::thread watcher([&] {
                const JobEvents e = watchJob(port, jid, t1, [&](const std::string&) { running = true; });
                for (const auto& [name, at] : e.events)
                    if (name == "cancelled") cancelledAt = at;
            });
            while (!running) std::this_thread::sleep_for(std::chrono::milliseconds(1));
            // Inside different steps: 0.05 to 0.8 of the run.
            std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(runMs * (0.05 + 0.125 * i)));
            auto cc = client(port);
            cancelSent = msSince(t1);
            cc.Post(("/api/jobs/" + jid + "/cancel").c_str(), "", "application/json");
            watcher.join();
            if (cancelledAt < 0) {
                std::printf("  cancel run %d: the job finished before the cancel\n", i);
                continue;
            }
            cancels.push_back(cancelledAt - cancelSent);
        }
        const double m = cryoatlas::bench::median(cancels);
        const double worst = cancels.empty() ? 0 : *std::max_element(cancels.begin(), cancels.end());
        row("cancel of a whole-volume run honoured (median / worst)", fmt("%.0f / %.0f ms", m, worst), "<= 200 ms", worst <= 200 && !cancels.empty());
    }

    std::printf("requests that failed outside the load test: %d\n", failures);

    // 5. Load: clients fetching slices and renders while one commits every second.
    {
        const json liver = readJson(fs::path(CRYOATLAS_SOURCE_DIR) / "examples/phantom/liver.recipe.json");
        std::mutex m;
        std::vector<double> sliceMs, renderMs, commitMs;
        std::atomic<int> failed{0};
        const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
        double peakRss = 0, peakAnon = 0;
        std::vector<std::thread> workers;
        for (int k = 0; k < clients; ++k)
            workers.emplace_back([&, k] {
                auto cl = client(port);
                std::mt19937 rng(uint32_t(k + 1));
                const char* axes[3] = {"x", "y", "z"};
                for (int i = 0; Clock::now() < deadline; ++i) {
                    const bool render = i % 4 == 3;
                    const int axis = int(rng() % 3);
                    const std::string path = std::string("/api/sources/rgb/slice?axis=") + axes[axis] +
                                             "&slice=" + std::to_string(int64_t(rng() % uint32_t(demoDims[axis])));
                    const json body = {{"scene", scene}, {"width", 256}, {"height", 256}};
                    const auto t = Clock::now();
                    const httplib::Result r = render ? cl.Post("/api/render", body.dump(), "application/json")
                                                     : cl.Get(path.c_str());
                    const double ms = msSince(t);
                    if (!r || r->status != 200) { ++failed; continue; }
                    std::lock_guard<std::mutex> lock(m);
                    (render ? renderMs : sliceMs).push_back(ms);
                }
            });
        int acknowledged = 0;
        std::thread committer([&] {
            auto cl = client(port);
            for (int i = 0; Clock::now() < deadline; ++i) {
                const auto next = Clock::now() + std::chrono::seconds(1);
                json recipe = liver;
                recipe["steps"][0]["ellipsoids"]["classes"][0]["f"] = 2.5 + 0.05 * (i % 10);
                const json body = {{"recipe", recipe}, {"expectVersion", i}, {"message", "load " + std::to_string(i)}};
                const auto t = Clock::now();
                const auto r = cl.Post("/api/entries/load_liver/versions", body.dump(), "application/json");
                const double ms = msSince(t);
                if (!r || r->status != 201) {
                    ++failed;
                    std::printf("  commit %d failed: %s\n", i, r ? r->body.substr(0, 200).c_str() : "no reply");
                    break;
                }
                ++acknowledged;
                {
                    std::lock_guard<std::mutex> lock(m);
                    commitMs.push_back(ms);
                }
                std::this_thread::sleep_until(next);
            }
        });
        while (Clock::now() < deadline) {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            const auto [rss, anon] = server.memoryMiB();
            peakRss = std::max(peakRss, rss);
            peakAnon = std::max(peakAnon, anon);
        }
        for (auto& w : workers) w.join();
        committer.join();
        const auto log = json::parse(c.Get("/api/entries/load_liver/log")->body, nullptr, false);
        const int64_t versions = log.is_object() && log.contains("versions") ? int64_t(log["versions"].size()) : -1;
        const auto [rss, anon] = server.memoryMiB();
        std::printf("\nload: %d clients for %.0f s (3 slices : 1 render of 256x256), one commit a second\n", clients, seconds);
        std::printf("  slices  %6zu requests, p50 %7.1f ms, p99 %7.1f ms\n", sliceMs.size(), percentile(sliceMs, 0.5), percentile(sliceMs, 0.99));
        std::printf("  renders %6zu requests, p50 %7.1f ms, p99 %7.1f ms\n", renderMs.size(), percentile(renderMs, 0.5), percentile(renderMs, 0.99));
        std::printf("  commits %6d acknowledged, %lld versions in the log, p50 %7.1f ms, p99 %7.1f ms\n", acknowledged,
                    (long long)versions, percentile(commitMs, 0.5), percentile(commitMs, 0.99));
        std::printf("  server resident memory, sampled every 200 ms: peak %.0f MiB (anonymous %.0f MiB; the rest is\n"
                    "  pages of the memory-mapped sources), after the load %.0f MiB (anonymous %.0f MiB)\n",
                    peakRss, peakAnon, rss, anon);
        row("load: failed requests", fmt("%.0f", double(failed.load())), "0", failed == 0);
        row("load: commits lost (acknowledged, not in the log)", fmt("%.0f", double(acknowledged - versions)), "0", versions == acknowledged);
    }
    return 0;
}
