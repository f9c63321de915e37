// cryoatlas log ATLAS [NAME]: the atlas's event log (every ingest, registration, commit, group,
// deletion, migration and gc, oldest first), or the versions of one entry, newest first.
#include <map>

#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addLogCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, name;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("log", "the atlas's history, or one entry's versions");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("name", o->name, "an entry: list its versions, newest first");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        nlohmann::json doc = nlohmann::json::array();
        std::string text;
        if (!o->name.empty()) {
            const auto versions = atlas.history(o->name);
            for (auto it = versions.rbegin(); it != versions.rend(); ++it) {
                doc.push_back(store::versionToJson(*it));
                text += versionLine(*it) + "\n    " + it->createdAt + "  " + it->author +
                        "  event " + std::to_string(it->eventId) + "\n    " +
                        (it->message.empty() ? "(no message)" : it->message) + "\n";
            }
            ctx.result(doc, text.empty() ? text : text.substr(0, text.size() - 1));
            return;
        }
        std::map<int64_t, store::VersionRecord> byEvent;
        for (auto& v : atlas.allVersions()) byEvent.emplace(v.eventId, std::move(v));
        for (const auto& e : atlas.events()) {
            nlohmann::json j = {{"event", e.id},         {"time", e.time},
                                {"author", e.author},    {"kind", e.kind},
                                {"subject", e.subject},  {"payload", e.payload}};
            char head[160];
            std::snprintf(head, sizeof head, "%6lld  %s  %-10s %-9s ", static_cast<long long>(e.id),
                          e.time.c_str(), e.author.c_str(), e.kind.c_str());
            std::string line = head;
            if (const auto it = byEvent.find(e.id); it != byEvent.end()) {
                line += it->second.ref();
                if (!it->second.message.empty()) line += "  " + it->second.message;
                j["message"] = it->second.message;
            } else {
                line += e.subject;
            }
            doc.push_back(j);
            text += line + "\n";
        }
        ctx.result(doc, text.empty() ? text : text.substr(0, text.size() - 1));
    });
}

}  // namespace cryoatlas::cli
