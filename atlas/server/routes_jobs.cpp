// Routes of the jobs (jobs.h): a recipe run on the whole volume, a commit, a replay or an export,
// submitted, watched (polled, or as server-sent events: "progress" at every step and at least
// every 250 ms, then "done", "failed" or "cancelled"), cancelled, and an export's file
// downloaded.
#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/commit.h"
#include "atlas/app/export.h"
#include "atlas/app/recipe_result.h"
#include "atlas/app/replay.h"
#include "atlas/core/error.h"
#include "atlas/server/api.h"
#include "atlas/server/api_error.h"
#include "atlas/server/request_recipe.h"
#include "segment/recipe_runner.h"

namespace cryoatlas::server {

namespace fs = std::filesystem;

namespace {

bool terminal(const nlohmann::json& d) {
    const std::string s = d.value("state", "");
    return s == "done" || s == "failed" || s == "cancelled";
}

}  // namespace

void addJobRoutes(Api& api) {
    api.post("/api/jobs", [&api](const httplib::Request& req, httplib::Response& res) {
        const nlohmann::json body = api.body(req, "job");
        const std::string kind = body["kind"];
        if (kind == "commit" && api.options().readOnly)
            throw HttpError{403, "the server was started with --read-only; nothing is written"};
        AtlasSession& session = api.session();
        const ServerOptions& options = api.options();
        JobTable::Work work;
        if (kind == "run") {
            auto recipe = std::make_shared<segment::Recipe>(recipeOfRequest(body["recipe"]));
            std::optional<size_t> until;
            if (body.contains("until")) until = body["until"].get<size_t>();
            work = [&session, &options, recipe, until](Job& job) {
                const store::Atlas atlas = session.reader();
                app::AtlasResolver resolver(atlas, {}, false, session.loadedSources());
                app::Execution exec(options.threads, &job.progress);
                segment::RunOptions o;
                o.until = until;
                o.progress = &job.progress;
                job.result = app::toJson(exec.run([&] { return segment::runRecipe(*recipe, resolver, o); }));
            };
        } else if (kind == "commit") {
            auto recipe = std::make_shared<segment::Recipe>(recipeOfRequest(body["recipe"]));
            store::CommitRequest rq;
            rq.entry = Api::name(body["entry"], "entry");
            rq.message = body.value("message", std::string());
            if (body.contains("partOf")) rq.partOf = body["partOf"].get<std::string>();
            if (body.contains("ontology")) rq.ontology = body["ontology"].get<std::string>();
            if (body.contains("tags")) rq.tags = body["tags"].get<std::vector<std::string>>();
            if (body.contains("expectVersion")) rq.expectVersion = body["expectVersion"].get<int64_t>();
            store::validateRequest(rq, store::VersionKind::Mask);
            work = [&session, &options, recipe, rq](Job& job) {
                app::Execution exec(options.threads, &job.progress);
                try {
                    const app::CommitOutcome c = session.write([&](store::Atlas& atlas) {
                        app::AtlasResolver resolver(atlas, {}, false, session.loadedSources());
                        return app::commitRecipe(atlas, *recipe, rq, exec, &resolver);
                    });
                    job.result = app::toJson(c);
                } catch (const ConflictError& e) {
                    // Name the version that won, so the curator can look at it before retrying.
                    std::string won;
                    try {
                        won = session.reader().version({rq.entry, 0}).ref();
                    } catch (const Error&) {
                    }
                    throw HttpError{409, std::string(e.what()) + (won.empty() ? "" : "; the newest is " + won),
                                    e.field()};
                }
            };
        } else if (kind == "replay") {
            std::vector<store::VersionRef> targets;
            for (const auto& e : body.value("entries", nlohmann::json::array()))
                targets.push_back(store::parseVersionRef(Api::name(e, "entries")));
            work = [&session, &options, targets](Job& job) {
                const store::Atlas atlas = session.reader();
                app::Execution exec(options.threads, &job.progress);
                job.progress.begin("replay", 0, "versions");
                job.result = app::toJson(app::replayAtlas(atlas, targets, exec));
            };
        } else {
            app::ExportRequest rq;
            rq.format = body["format"];
            rq.selection = app::selectionFromJson(body["selection"], "selection");
            rq.smoothing = body.value("smoothing", 1);
            if (!app::isLabelFormat(rq.format) && rq.selection.entries.size() != 1)
                throw HttpError{400, "a mesh download holds one entry: select exactly one by name",
                                "selection/entries"};
            work = [&session, &options, rq](Job& job) mutable {
                const store::Atlas atlas = session.reader();
                app::Execution exec(options.threads, &job.progress);
                const fs::path dir = fs::temp_directory_path() / ("cryoatlas-export-" + job.id);
                fs::create_directories(dir);
                const std::string ext = rq.format == "seg.nrrd" ? ".seg.nrrd" : "." + rq.format;
                rq.out = (dir / ("entries" + ext)).string();
                const app::ExportResult r = app::exportEntries(atlas, rq, exec);
                job.result = app::toJson(r);
                job.download = r.files.front().path;
            };
        }
        const std::string id = api.jobs().submit(kind, body, std::move(work));
        Api::reply(res, api.jobs().describe(id), 202);
    }, false);

    api.get(R"(/api/jobs/([^/]+))", [&api](const httplib::Request& req, httplib::Response& res) {
        const nlohmann::json d = api.jobs().describe(Api::name(req.matches[1], "job"));
        if (d.is_null()) throw HttpError{404, "no job " + std::string(req.matches[1])};
        Api::reply(res, d);
    });

    api.post(R"(/api/jobs/([^/]+)/cancel)", [&api](const httplib::Request& req, httplib::Response& res) {
        const std::string id = Api::name(req.matches[1], "job");
        if (!api.jobs().cancel(id)) throw HttpError{404, "no job " + id};
        Api::reply(res, api.jobs().describe(id), 202);
    }, false);

    api.get(R"(/api/jobs/([^/]+)/events)", [&api](const httplib::Request& req, httplib::Response& res) {
        const std::string id = Api::name(req.matches[1], "job");
        if (api.jobs().describe(id).is_null()) throw HttpError{404, "no job " + id};
        auto seen = std::make_shared<uint64_t>(0);
        auto finished = std::make_shared<bool>(false);
        JobTable& jobs = api.jobs();
        res.set_header("Cache-Control", "no-cache");
        res.set_chunked_content_provider(
            "text/event-stream", [&jobs, id, seen, finished](size_t, httplib::DataSink& sink) {
                if (*finished) {
                    sink.done();
                    return true;
                }
                const nlohmann::json d = jobs.waitForChange(id, *seen, std::chrono::milliseconds(200));
                if (d.is_null()) return false;
                const bool end = terminal(d);
                const std::string event = end ? d["state"].get<std::string>() : "progress";
                const std::string text = "event: " + event + "\ndata: " + d.dump() + "\n\n";
                if (!sink.write(text.data(), text.size())) return false;
                *finished = end;
                return true;
            });
    });

    api.get(R"(/api/jobs/([^/]+)/download)", [&api](const httplib::Request& req, httplib::Response& res) {
        const std::string id = Api::name(req.matches[1], "job");
        const std::string file = api.jobs().download(id);
        if (file.empty()) throw HttpError{404, "job " + id + " has no file to download (yet)"};
        std::ifstream in(file, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        res.set_content(bytes, "application/octet-stream");
        res.set_header("Content-Disposition",
                       "attachment; filename=\"" + fs::path(file).filename().string() + "\"");
    });
}

}  // namespace cryoatlas::server
