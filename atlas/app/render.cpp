#include "atlas/app/render.h"

#include <map>

#include "atlas/app/selection.h"
#include "atlas/core/byte_pack.h"
#include "atlas/core/error.h"
#include "atlas/core/log.h"
#include "atlas/core/stopwatch.h"
#include "render/render_across.h"
#include "render/render_entry.h"
#include "segment/recipe.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {


struct Chosen {
    store::VersionRecord version;  ///< with its recipe
    render::EntryStyle style;
    bool byName = false;
};

std::vector<Chosen> resolveSelectors(const store::Atlas& atlas, const render::Scene& scene) {
    std::vector<Chosen> chosen;
    std::map<std::pair<std::string, int64_t>, size_t> seen;
    auto add = [&](store::VersionRecord v, const render::EntryStyle& style, bool byName) {
        const auto key = std::make_pair(v.entry, v.version);
        if (const auto it = seen.find(key); it != seen.end()) {
            // An entry named explicitly keeps the style written for it, wherever a query
            // already picked it up; its place (and id) stays the first one.
            if (byName && !chosen[it->second].byName) {
                chosen[it->second].style = style;
                chosen[it->second].byName = true;
            }
            return;
        }
        seen.emplace(key, chosen.size());
        chosen.push_back({std::move(v), style, byName});
    };
    for (const auto& sel : scene.entries) {
        Selection s;
        if (!sel.name.empty())
            s.entries.push_back({sel.name, sel.version.value_or(0)});
        else
            s = selectionFromJson({{"query", sel.query}}, "scene query");
        const auto versions = resolveSelection(atlas, s, SelectionUse::Masks, true);
        if (versions.empty())
            log::warning("scene query " + sel.query.dump() + " selects no entry with a mask");
        for (const auto& v : versions) add(v, sel.style, !sel.name.empty());
    }
    if (chosen.empty()) throw InputError("the scene selects no entry with a mask to render", "entries");
    return chosen;
}

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

SceneRender renderAtlasScene(const store::Atlas& atlas, const render::Scene& scene,
                             const Execution& exec, SourceViews* sharedViews,
                             EntryViews* sharedEntries, const FramePass& pass, Ranks* ranks) {
    const bool byProcesses = ranks && ranks->size() > 1;
    if (byProcesses && pass.pass != render::RenderPass::Whole)
        throw UsageError("a progressive pass is rendered by one process");
    return exec.run([&] {
        const Stopwatch start;
        SceneRender out;
        out.scene = scene;
        out.processes = byProcesses ? ranks->size() : 1;
        std::optional<SourceViews> ownViews;
        std::optional<EntryViews> ownEntries;
        std::vector<std::shared_ptr<const EntryView>> views;
        std::vector<render::RenderEntry> entries;
        std::vector<Chosen> chosen;
        // Every process opens the same entries; one that fails says so to all (agree).
        std::exception_ptr failure;
        try {
            // open: selectors -> versions, and the atlas's grid bytes for the ratio.
            chosen = resolveSelectors(atlas, scene);
            for (const auto& head : atlas.query(store::EntryQuery{}))
                if (head.kind == store::VersionKind::Mask) {
                    std::error_code ec;
                    const auto n = fs::file_size(atlas.blobs().pathOf(head.blob), ec);
                    out.atlasGridBytes += ec ? 0 : int64_t(n);
                }
            out.openSeconds = start.seconds();
            exec.checkCancelled();

            // grids: only the selected versions' blobs (kept from an earlier render when the
            // caller keeps entry views).
            const Stopwatch tGrids;
            SourceViews& sources = sharedViews ? *sharedViews : ownViews.emplace(atlas);
            EntryViews& entryViews = sharedEntries ? *sharedEntries : ownEntries.emplace();
            for (const auto& c : chosen) {
                bool built = false;
                views.push_back(entryViews.view(atlas, c.version, sources.record(c.version.source), &built));
                RenderedEntry e;
                e.gridBlobBytes = views.back()->blobBytes;
                out.entries.push_back(e);
                if (built) out.gridBytesRead += views.back()->blobBytes;
            }
            out.loadGridsSeconds = tGrids.seconds();
            exec.checkCancelled();

            // prepare: sources, styles.
            const Stopwatch tPrepare;
            for (size_t i = 0; i < chosen.size(); ++i) {
                const store::VersionRecord& v = chosen[i].version;
                render::RenderEntry e;
                e.id = int(i + 1);
                e.name = v.entry;
                e.version = v.version;
                e.mask = views[i]->grid;
                e.style = chosen[i].style;
                e.ellipsoids = views[i]->ellipsoids;
                e.thresholdLo = views[i]->thresholdLo;
                e.thresholdHi = views[i]->thresholdHi;
                e.surfaceField = sources.field(v.source);
                std::string texture;
                if (e.surfaceField->isColour() && e.style.textureSource.empty())
                    texture = v.source;
                else
                    texture = sources.textureSourceName(e.style.textureSource);
                if (!texture.empty()) e.textureField = sources.field(texture);
                render::resolveSources(e);
                RenderedEntry& r = out.entries[i];
                r.name = e.name;
                r.version = e.version;
                r.id = e.id;
                r.source = v.source;
                r.surface = render::surfaceSourceName(e.surface);
                r.normal = render::normalSourceName(e.normal);
                r.style = e.style;
                r.textureSource = texture;
                r.textured = e.style.texture && e.textureField != nullptr;
                r.ellipsoids = e.ellipsoids.size();
                r.gridLeaves = e.mask->leafCount();
                entries.push_back(std::move(e));
            }
            out.prepareSeconds = tPrepare.seconds();
        } catch (...) {
            if (!byProcesses) throw;
            failure = std::current_exception();
        }
        if (byProcesses) agree(*ranks, "", failure);
        SourceViews& sources = sharedViews ? *sharedViews : *ownViews;
        // The sources as this frame touched them (touched bytes and bricks: this process's).
        const auto reportSources = [&] {
            for (const auto& s : sources.opened())
                out.sources.push_back({s.name, s.record.voxelType, s.record.dims, s.field->bytes(),
                                       s.field->bytesTouched(), s.field->bricksTouched(), s.mapped});
        };

        if (byProcesses) {
            // Each process traces its part of z; rank 0 composites the frame and reports the
            // source bytes that all of them touched.
            if (auto frame = render::renderAcross(scene, entries, *ranks, true, &exec.progress()))
                out.frame.emplace(std::move(*frame));
            BytePacker touched;
            for (const auto& s : sources.opened()) {
                touched.put(s.field->bytesTouched());
                touched.put(s.field->bricksTouched());
            }
            const std::vector<std::string> all = agree(*ranks, touched.take());
            if (!out.frame) return out;
            out.prepareSeconds += out.frame->stats.prepareSeconds;
            reportSources();
            for (size_t r = 1; r < all.size(); ++r) {
                ByteUnpacker in(all[r]);
                for (RenderedSource& s : out.sources) {
                    s.bytesTouched += in.get<int64_t>();
                    s.bricksTouched += in.get<int64_t>();
                }
            }
            return out;
        }

        // A progressive frame is the scene as rendered and the versions it resolved to.
        std::string frameKey;
        std::shared_ptr<const render::RenderImage> coarse;
        if (pass.frames && pass.pass != render::RenderPass::Whole) {
            frameKey = render::toJson(scene).dump();
            for (const auto& c : chosen) frameKey += "\n" + c.version.entry + "@" + std::to_string(c.version.version);
            if (pass.pass == render::RenderPass::Rest) coarse = pass.frames->find(pass.client, frameKey);
        }
        out.pass = pass.pass == render::RenderPass::Rest && !coarse ? render::RenderPass::Whole : pass.pass;
        out.frame.emplace(render::renderScene(scene, entries, true, &exec.progress(), out.pass, coarse.get()));
        if (out.pass == render::RenderPass::Coarse && pass.frames)
            pass.frames->keep(pass.client, frameKey,
                              std::make_shared<const render::RenderImage>(out.frame->image));
        out.prepareSeconds += out.frame->stats.prepareSeconds;
        reportSources();
        return out;
    });
}

nlohmann::json toJson(const SceneRender& r, const std::vector<std::string>& files, double write) {
    nlohmann::json jEntries = nlohmann::json::array();
    for (const auto& e : r.entries)
        jEntries.push_back(
            {{"name", e.name},
             {"version", e.version},
             {"id", e.id},
             {"source", e.source},
             {"surface", e.surface},
             {"normal", e.normal},
             {"colour", e.textured ? nlohmann::json("texture") : vec(e.style.colour)},
             {"textureSource",
              e.textureSource.empty() ? nlohmann::json(nullptr) : nlohmann::json(e.textureSource)},
             {"opacity", e.style.opacity},
             {"ellipsoids", e.ellipsoids},
             {"gridBlobBytes", e.gridBlobBytes},
             {"gridLeaves", e.gridLeaves}});
    int64_t touched = 0, total = 0;
    nlohmann::json jSources = nlohmann::json::array();
    for (const auto& s : r.sources) {
        touched += s.bytesTouched;
        total += s.bytes;
        jSources.push_back({{"name", s.name},
                            {"type", voxelTypeName(s.type)},
                            {"dims", s.dims},
                            {"bytes", s.bytes},
                            {"bytesTouched", s.bytesTouched},
                            {"bricksTouched", s.bricksTouched},
                            {"mapped", s.mapped}});
    }
    const render::RenderStats& st = r.frame->stats;
    const render::Scene& scene = r.scene;
    const double totalSeconds = r.openSeconds + r.loadGridsSeconds + r.prepareSeconds + st.traceSeconds + write;
    auto ratio = [](int64_t a, int64_t b) { return b > 0 ? double(a) / double(b) : 0.0; };
    return {{"files", files},
            {"image", {{"width", r.frame->image.width}, {"height", r.frame->image.height}}},
            {"camera",
             {{"projection", scene.camera.projection == render::Projection::Perspective
                                 ? "perspective"
                                 : "orthographic"},
              {"view", render::viewName(scene.camera.view)},
              {"eye", vec(r.frame->camera.eye())},
              {"forward", vec(r.frame->camera.forward())},
              {"up", vec(r.frame->camera.up())}}},
            {"entries", jEntries},
            {"cuts", scene.cuts.size()},
            {"quality",
             {{"raysPerPixel", scene.quality.raysPerPixel},
              {"stepsPerVoxel", scene.quality.stepsPerVoxel},
              {"refine", scene.quality.refine},
              {"blocky", scene.quality.blocky}}},
            {"processes", r.processes},
            {"gatheredBytes", st.gatheredBytes},
            {"pass", r.pass == render::RenderPass::Coarse ? "coarse"
                     : r.pass == render::RenderPass::Rest ? "rest" : "whole"},
            {"rays", st.rays},
            {"samples", st.samples},
            {"bricksVisited", st.bricksVisited},
            {"voxelsVisited", st.voxelsVisited},
            {"hits", st.hits},
            {"cutFaceHits", st.cutFaceHits},
            {"refined",
             {{"colour", st.refinedByColour},
              {"threshold", st.refinedByThreshold},
              {"mask", st.refinedByMask}}},
            {"gridBytesRead", r.gridBytesRead},
            {"atlasGridBytes", r.atlasGridBytes},
            {"gridBytesFraction", ratio(r.gridBytesRead, r.atlasGridBytes)},
            {"sourceBytesTouched", touched},
            {"sourceBytes", total},
            {"sourceBytesFraction", ratio(touched, total)},
            {"sources", jSources},
            {"seconds",
             {{"open", r.openSeconds},
              {"loadGrids", r.loadGridsSeconds},
              {"prepare", r.prepareSeconds},
              {"trace", st.traceSeconds},
              {"write", write},
              {"total", totalSeconds}}}};
}

}  // namespace cryoatlas::app
