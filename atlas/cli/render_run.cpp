// Rendering atlas entries (render_run.h). The stages, each timed for --json:
//  open:    the scene (file and flags), the atlas, the selectors resolved to mask versions (a
//           name gives the newest version or the one named, a query the newest version of each
//           match, as `ls` does; groups and tombstones have no mask and are skipped by queries,
//           refused by name), duplicates dropped, ids 1..n in scene order;
//  grids:   each selected version's mask blob, and only those, read and flattened into an
//           EntryGrid on its source's grid (dims and geometry, registration included, from the
//           catalog row);
//  prepare: recipes turned into quadrics or threshold intervals, sources mapped, fields and
//           styles resolved, plus the renderer's own per-frame preparation;
//  trace, write.
// Sources are raw NRRD blobs. Each is memory-mapped read-only (MADV_RANDOM, so the kernel reads
// only the pages that samples touch rather than reading ahead) and wrapped in a SourceField whose
// owner unmaps it; a blob whose samples are misaligned for their type or byte-swapped cannot be
// viewed in place and is decoded into memory instead (reported as "mapped": false).
#include "atlas/cli/render_run.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <tuple>

#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/json_file.h"
#include "atlas/core/log.h"
#include "atlas/core/mask_grid.h"
#include "atlas/core/text.h"
#include "ingest/nrrd.h"
#include "render/ray_caster.h"
#include "render/render_entry.h"
#include "segment/recipe.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr const char* kSceneFormat = "cryoatlas-scene-1";

// ---- options -> scene -------------------------------------------------------------------

glm::dvec3 parseColour(const std::string& text, const std::string& what) {
    glm::dvec3 c;
    try {
        c = text::parseVec3(text, what);
    } catch (const Error& e) {
        throw UsageError(std::string(e.what()) + " (expected R,G,B, each in 0..1)");
    }
    for (int i = 0; i < 3; ++i)
        if (c[i] < 0.0 || c[i] > 1.0)
            throw UsageError(what + " '" + text + "': each of R,G,B must be in 0..1 (sRGB)");
    return c;
}

glm::dvec3 parsePoint(const std::string& text, const std::string& what) {
    try {
        return text::parseVec3(text, what);
    } catch (const Error& e) {
        throw UsageError(std::string(e.what()) + " (expected X,Y,Z in mm)");
    }
}

/// "1024x768": each side 1..8192 pixels.
std::pair<int, int> parseSize(const std::string& text) {
    const std::string t = text::lower(text::trim(text));
    const size_t x = t.find('x');
    auto bad = [&] {
        return UsageError("--size '" + text +
                          "': expected WIDTHxHEIGHT in pixels, each 1 to "
                          "8192, such as 1024x768");
    };
    if (x == std::string::npos) throw bad();
    int64_t w = 0, h = 0;
    try {
        w = text::parseInt(t.substr(0, x), "--size", 1, 8192);
        h = text::parseInt(t.substr(x + 1), "--size", 1, 8192);
    } catch (const Error&) {
        throw bad();
    }
    return {int(w), int(h)};
}

bool anyEntryFlag(const RenderRunOptions& o) {
    return !o.entries.empty() || !o.queryName.empty() || !o.queryTags.empty() ||
           !o.queryOntology.empty() || !o.queryUnder.empty() || !o.queryOverlaps.empty();
}

/// The "entries" array that the entry flags describe, as scene JSON: names keep the style the
/// scene file gives them (when it lists them by name), then one query of the query flags.
nlohmann::json entriesFromFlags(const RenderRunOptions& o, const nlohmann::json& fileDoc) {
    nlohmann::json items = nlohmann::json::array();
    for (const auto& list : o.entries)
        for (const auto& piece : text::split(list, ",")) {
            const std::string ref(text::trim(piece));
            if (ref.empty()) continue;
            const store::VersionRef r = store::parseVersionRef(ref);
            nlohmann::json item = nlohmann::json::object();
            if (fileDoc.is_object() && fileDoc.contains("entries") && fileDoc["entries"].is_array())
                for (const auto& e : fileDoc["entries"])
                    if (e.is_object() && e.value("name", std::string()) == r.entry) {
                        item = e;
                        item.erase("version");
                        break;
                    }
            item["name"] = r.entry;
            if (r.version > 0) item["version"] = r.version;
            items.push_back(item);
        }
    nlohmann::json q = nlohmann::json::object();
    if (!o.queryName.empty()) q["name"] = o.queryName;
    if (!o.queryTags.empty()) q["tags"] = o.queryTags;
    if (!o.queryOntology.empty()) q["ontology"] = o.queryOntology;
    if (!o.queryUnder.empty()) q["under"] = o.queryUnder;
    if (!o.queryOverlaps.empty()) {
        const store::WorldBox b = store::parseWorldBox(o.queryOverlaps);
        q["overlaps"] = {b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z};
    }
    if (!q.empty()) items.push_back({{"query", q}});
    if (items.empty()) throw UsageError("--entries names no entry");
    return items;
}

// ---- resolving selectors ----------------------------------------------------------------

store::EntryQuery queryFromJson(const nlohmann::json& q) {
    store::EntryQuery out;
    if (!q.is_object()) return out;
    if (q.contains("name")) out.nameGlob = q["name"].get<std::string>();
    if (q.contains("tags")) out.tags = q["tags"].get<std::vector<std::string>>();
    if (q.contains("ontology")) out.ontology = q["ontology"].get<std::string>();
    if (q.contains("under")) out.under = q["under"].get<std::string>();
    if (q.contains("overlaps")) {
        const auto v = q["overlaps"].get<std::vector<double>>();
        if (v.size() == 6) out.overlaps = store::WorldBox{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    }
    return out;
}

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
        if (!sel.name.empty()) {
            const store::VersionRef ref{sel.name, sel.version.value_or(0)};
            store::VersionRecord v = atlas.version(ref);
            if (v.kind == store::VersionKind::Group)
                throw InputError("scene entry '" + sel.name +
                                 "' is a group (a part-of node "
                                 "without a mask); select what is part of it with {\"query\": "
                                 "{\"under\": \"" +
                                 sel.name + "\"}}");
            if (v.kind == store::VersionKind::Tombstone)
                throw InputError("scene entry '" + store::formatVersionRef(ref) + "' is deleted (" +
                                 v.ref() + " is a tombstone); name an earlier version, such as " +
                                 sel.name + "@" +
                                 std::to_string(std::max<int64_t>(1, v.version - 1)));
            add(std::move(v), sel.style, true);
            continue;
        }
        int masks = 0;
        for (const auto& head : atlas.query(queryFromJson(sel.query))) {
            if (head.kind != store::VersionKind::Mask) continue;  // groups, tombstones
            add(atlas.version({head.entry, head.version}), sel.style, false);
            ++masks;
        }
        if (masks == 0)
            log::warning("scene query " + sel.query.dump() + " selects no entry with a mask");
    }
    if (chosen.empty()) throw InputError("the scene selects no entry with a mask to render");
    return chosen;
}

// ---- sources ----------------------------------------------------------------------------

/// A read-only mapping of a whole file; unmapped when the last SourceField using it goes.
std::shared_ptr<const void> mapFile(const fs::path& path, uint64_t& bytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw IoError(path.string() + ": cannot open for reading: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size <= 0) {
        ::close(fd);
        throw IoError(path.string() + ": cannot read its size");
    }
    bytes = uint64_t(st.st_size);
    void* base = ::mmap(nullptr, size_t(bytes), PROT_READ, MAP_SHARED, fd, 0);
    const int err = errno;
    ::close(fd);
    if (base == MAP_FAILED)
        throw IoError(path.string() + ": cannot memory-map it: " + std::strerror(err));
    ::madvise(base, size_t(bytes), MADV_RANDOM);
    const size_t length = size_t(bytes);
    return std::shared_ptr<const void>(
        base, [length](const void* p) { ::munmap(const_cast<void*>(p), length); });
}

struct OpenSource {
    std::shared_ptr<render::SourceField> field;
    store::SourceRecord record;
    bool mapped = false;
};

class SourceCache {
public:
    explicit SourceCache(const store::Atlas& atlas) : mAtlas(atlas) {}

    const store::SourceRecord& record(const std::string& name) {
        auto it = mRecords.find(name);
        if (it == mRecords.end()) it = mRecords.emplace(name, mAtlas.source(name)).first;
        return it->second;
    }

    /// The field of a source, opened on first use.
    std::shared_ptr<render::SourceField> field(const std::string& name) {
        if (const auto it = mOpen.find(name); it != mOpen.end()) return it->second.field;
        OpenSource s;
        s.record = record(name);
        const fs::path path = mAtlas.blobs().pathOf(s.record.blob);
        const std::string who = "source '" + name + "'";
        if (!fs::exists(path))
            throw VerificationError(who + ": its blob " + s.record.blob + " is missing from " +
                                    mAtlas.blobs().dir().string());
        ingest::NrrdRawLayout layout;
        try {
            layout = ingest::probeRawNrrd(path);
        } catch (const InputError& e) {
            throw VerificationError(who + ": its blob is damaged: " + e.what());
        }
        if (layout.type != s.record.voxelType || layout.dims != s.record.dims)
            throw VerificationError(
                who + ": its blob holds " + std::string(voxelTypeName(layout.type)) + " " +
                formatDims(layout.dims) + " but the catalog says " +
                std::string(voxelTypeName(s.record.voxelType)) + " " + formatDims(s.record.dims));
        const size_t sample = s.record.voxelType == VoxelType::Rgb8 ? 1 : voxelBytes(layout.type);
        const bool swapped = layout.bigEndian != (std::endian::native == std::endian::big);
        if ((sample > 1 && swapped) || layout.dataOffset % sample != 0) {
            // Typed loads cannot read these bytes in place.
            s.field = render::SourceField::fromVolume(name, loadSource(mAtlas, s.record));
        } else {
            uint64_t bytes = 0;
            auto owner = mapFile(path, bytes);
            const auto* voxels = static_cast<const uint8_t*>(owner.get()) + layout.dataOffset;
            s.field =
                std::make_shared<render::SourceField>(name, s.record.voxelType, s.record.dims,
                                                      s.record.geometry, voxels, std::move(owner));
            s.mapped = true;
        }
        return mOpen.emplace(name, std::move(s)).first->second.field;
    }

    /// The RGB source to texture from when an entry's own source is not colour: the named one,
    /// else the atlas's first RGB source; empty when there is none.
    std::string textureSourceName(const std::string& requested) {
        if (!requested.empty()) return requested;
        if (!mRgbLooked) {
            mRgbLooked = true;
            for (const auto& s : mAtlas.sources())
                if (s.voxelType == VoxelType::Rgb8) {
                    mRgb = s.name;
                    break;
                }
        }
        return mRgb;
    }

    const std::map<std::string, OpenSource>& open() const { return mOpen; }

private:
    const store::Atlas& mAtlas;
    std::map<std::string, store::SourceRecord> mRecords;
    std::map<std::string, OpenSource> mOpen;
    bool mRgbLooked = false;
    std::string mRgb;
};

// ---- names for the report ---------------------------------------------------------------


nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

uint64_t fileBytes(const fs::path& p) {
    std::error_code ec;
    const auto n = fs::file_size(p, ec);
    return ec ? 0 : uint64_t(n);
}

std::string formatSeconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, s < 10 ? "%.3g s" : "%.1f s", s);
    return buf;
}

std::string formatBytes(double b) {
    char buf[32];
    if (b >= 1e6)
        std::snprintf(buf, sizeof buf, "%.3g MB", b / 1e6);
    else if (b >= 1e3)
        std::snprintf(buf, sizeof buf, "%.3g kB", b / 1e3);
    else
        std::snprintf(buf, sizeof buf, "%.0f B", b);
    return buf;
}

/// The extensions writeRender takes, checked before any work so that a typo costs nothing.
void checkOutput(const std::string& out) {
    if (out.empty()) throw UsageError("--out is required: the image to write (IMG.png or IMG.exr)");
    const fs::path p(out);
    const std::string ext = text::lower(p.extension().string());
    static const std::set<std::string> ok = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".exr"};
    if (!ok.count(ext))
        throw UsageError("--out '" + out + "': unknown image extension '" + ext +
                         "'; valid: .png, .tif, .tiff, .jpg, .jpeg (8-bit sRGB) or .exr (linear "
                         "float)");
    const fs::path parent = p.parent_path();
    if (!parent.empty() && !fs::is_directory(parent))
        throw UsageError("--out '" + out + "': the directory " + parent.string() +
                         " does not exist");
}

}  // namespace

render::Scene sceneFromOptions(const RenderRunOptions& o) {
    nlohmann::json fileDoc;
    render::Scene scene;
    const bool flagsSelect = anyEntryFlag(o);
    if (!o.scene.empty()) {
        fileDoc = readJsonFile(o.scene, "scene");
        scene = render::sceneFromJson(fileDoc, o.scene);
    } else if (!flagsSelect) {
        throw UsageError(
            "nothing to render: give --scene SCENE.json, or --entries NAME,... or a "
            "query (--query-name, --query-tag, --ontology, --under, --overlaps)");
    }
    if (flagsSelect) {
        // Through the scene parser, so that flag entries get the file's defaults and styles and
        // the same validation as a file.
        nlohmann::json doc = {{"format", kSceneFormat}, {"entries", entriesFromFlags(o, fileDoc)}};
        if (fileDoc.is_object() && fileDoc.contains("defaults"))
            doc["defaults"] = fileDoc["defaults"];
        scene.entries = render::sceneFromJson(doc, "--entries").entries;
    }

    if (o.noCuts) scene.cuts.clear();
    if (!o.cuts.empty()) {
        scene.cuts.clear();
        for (const auto& c : o.cuts) scene.cuts.push_back(render::parseCut(c));
    }

    auto& cam = scene.camera;
    if (!o.projection.empty()) {
        const std::string p = text::lower(o.projection);
        if (p == "perspective")
            cam.projection = render::Projection::Perspective;
        else if (p == "orthographic" || p == "ortho")
            cam.projection = render::Projection::Orthographic;
        else
            throw UsageError("--projection '" + o.projection +
                             "'; valid: perspective, orthographic");
    }
    if (!o.view.empty()) cam.view = render::parseView(o.view);
    if (!o.eye.empty()) {
        if (!o.view.empty()) throw UsageError("--view and --eye exclude each other");
        cam.view = render::View::None;
        cam.eye = parsePoint(o.eye, "--eye");
        cam.lookAt = parsePoint(o.lookAt, "--look-at");
        if (cam.eye == cam.lookAt) throw UsageError("--eye and --look-at must differ");
    }
    if (!o.up.empty()) cam.up = parsePoint(o.up, "--up");
    if (o.fov) {
        if (!(*o.fov > 0.0 && *o.fov < 170.0))
            throw UsageError("--fov " + text::formatNumber(*o.fov) + ": valid: (0, 170) degrees");
        cam.fovYDeg = *o.fov;
    }
    if (o.zoom) {
        if (!(*o.zoom > 0.0 && *o.zoom <= 1e6))
            throw UsageError("--zoom " + text::formatNumber(*o.zoom) + ": valid: (0, 1e6]");
        cam.zoom = *o.zoom;
    }

    if (!o.size.empty()) std::tie(scene.image.width, scene.image.height) = parseSize(o.size);
    if (!o.background.empty()) scene.image.background = parseColour(o.background, "--background");
    if (o.rays) {
        if (*o.rays != 1 && *o.rays != 4 && *o.rays != 9 && *o.rays != 16)
            throw UsageError("--rays " + std::to_string(*o.rays) +
                             ": valid: 1, 4, 9, 16 (n x n "
                             "stratified rays per pixel)");
        scene.quality.raysPerPixel = *o.rays;
    }
    if (o.steps) {
        if (!(*o.steps > 0.0 && *o.steps <= 64.0))
            throw UsageError("--steps " + text::formatNumber(*o.steps) +
                             ": valid: (0, 64] samples per voxel");
        scene.quality.stepsPerVoxel = *o.steps;
    }
    if (o.blocky) scene.quality.blocky = true;
    if (o.noRefine) scene.quality.refine = false;

    if (!o.colour.empty()) {
        const bool texture = text::lower(text::trim(o.colour)) == "texture";
        const glm::dvec3 c = texture ? glm::dvec3(0.0) : parseColour(o.colour, "--colour");
        for (auto& e : scene.entries) {
            e.style.texture = texture;
            if (!texture) e.style.colour = c;
        }
    }
    if (o.opacity) {
        if (!(*o.opacity > 0.0 && *o.opacity <= 1.0))
            throw UsageError("--opacity " + text::formatNumber(*o.opacity) + ": valid: (0, 1]");
        for (auto& e : scene.entries) e.style.opacity = *o.opacity;
    }
    return scene;
}

RenderRunResult renderAtlas(const store::Atlas& atlas, const render::Scene& scene,
                            const std::string& out, const std::vector<render::Aov>& aovs,
                            double openSeconds) {
    checkOutput(out);
    const auto start = Clock::now();

    // open: selectors -> versions, and the atlas's grid bytes for the ratio.
    const std::vector<Chosen> chosen = resolveSelectors(atlas, scene);
    int64_t atlasGridBytes = 0;
    for (const auto& head : atlas.query(store::EntryQuery{}))
        if (head.kind == store::VersionKind::Mask)
            atlasGridBytes += int64_t(fileBytes(atlas.blobs().pathOf(head.blob)));
    const double open = openSeconds + secondsSince(start);

    // grids: only the selected versions' blobs.
    const auto tGrids = Clock::now();
    SourceCache sources(atlas);
    std::vector<std::shared_ptr<const render::EntryGrid>> grids;
    std::vector<int64_t> blobBytes;
    int64_t gridBytesRead = 0;
    for (const auto& c : chosen) {
        const store::VersionRecord& v = c.version;
        const store::SourceRecord& src = sources.record(v.source);
        const fs::path path = atlas.blobs().pathOf(v.blob);
        if (!fs::exists(path))
            throw VerificationError(v.ref() + ": its mask blob " + v.blob + " is missing from " +
                                    atlas.blobs().dir().string());
        try {
            const auto grid = readMaskGrid(path);
            grids.push_back(
                std::make_shared<const render::EntryGrid>(*grid, src.dims, src.geometry, true));
        } catch (const InputError& e) {
            throw VerificationError(v.ref() + ": its mask blob is damaged: " + e.what());
        } catch (const IoError& e) {
            throw VerificationError(v.ref() + ": its mask blob cannot be read: " + e.what());
        }
        blobBytes.push_back(int64_t(fileBytes(path)));
        gridBytesRead += blobBytes.back();
    }
    const double loadGrids = secondsSince(tGrids);

    // prepare: recipes, sources, styles.
    const auto tPrepare = Clock::now();
    std::vector<render::RenderEntry> entries;
    std::vector<std::string> textureNames;
    for (size_t i = 0; i < chosen.size(); ++i) {
        const store::VersionRecord& v = chosen[i].version;
        render::RenderEntry e;
        e.id = int(i + 1);
        e.name = v.entry;
        e.version = v.version;
        e.mask = grids[i];
        e.style = chosen[i].style;
        e.thresholdLo = 1.0;  // lo > hi: no threshold unless the recipe has one
        e.thresholdHi = 0.0;
        if (!v.recipe.is_null()) {
            const segment::ClassifierBoundary boundary = segment::classifierBoundary(
                segment::recipeFromJson(v.recipe, v.ref() + " recipe"));
            for (const segment::Ellipsoid& el : boundary.ellipsoids)
                e.ellipsoids.push_back({el.centre(), el.inverseCovariance(), el.scale() * el.scale()});
            if (boundary.threshold) {
                e.thresholdLo = boundary.threshold->lo;
                e.thresholdHi = boundary.threshold->hi;
            }
        }
        e.surfaceField = sources.field(v.source);
        std::string texture;
        if (e.surfaceField->isColour() && e.style.textureSource.empty())
            texture = v.source;
        else
            texture = sources.textureSourceName(e.style.textureSource);
        if (!texture.empty()) e.textureField = sources.field(texture);
        textureNames.push_back(texture);
        render::resolveSources(e);
        entries.push_back(std::move(e));
    }
    const double prepareOurs = secondsSince(tPrepare);

    const render::RenderResult r = render::renderScene(scene, entries, true);

    const auto tWrite = Clock::now();
    const auto written = render::writeRender(r.image, out, aovs);
    const double write = secondsSince(tWrite);

    RenderRunResult result;
    for (const auto& f : written) result.files.push_back(f.string());

    nlohmann::json jEntries = nlohmann::json::array();
    for (size_t i = 0; i < entries.size(); ++i) {
        const auto& e = entries[i];
        jEntries.push_back(
            {{"name", e.name},
             {"version", e.version},
             {"id", e.id},
             {"source", chosen[i].version.source},
             {"surface", render::surfaceSourceName(e.surface)},
             {"normal", render::normalSourceName(e.normal)},
             {"colour",
              e.style.texture && e.textureField ? nlohmann::json("texture") : vec(e.style.colour)},
             {"textureSource",
              textureNames[i].empty() ? nlohmann::json(nullptr) : nlohmann::json(textureNames[i])},
             {"opacity", e.style.opacity},
             {"ellipsoids", e.ellipsoids.size()},
             {"gridBlobBytes", blobBytes[i]},
             {"gridLeaves", e.mask->leafCount()}});
    }
    int64_t touched = 0, total = 0;
    nlohmann::json jSources = nlohmann::json::array();
    for (const auto& [name, s] : sources.open()) {
        touched += s.field->bytesTouched();
        total += s.field->bytes();
        jSources.push_back({{"name", name},
                            {"type", voxelTypeName(s.record.voxelType)},
                            {"dims", s.record.dims},
                            {"bytes", s.field->bytes()},
                            {"bytesTouched", s.field->bytesTouched()},
                            {"bricksTouched", s.field->bricksTouched()},
                            {"mapped", s.mapped}});
    }
    const render::RenderStats& st = r.stats;
    const double prepare = prepareOurs + st.prepareSeconds;
    const double totalSeconds = open + loadGrids + prepare + st.traceSeconds + write;
    auto ratio = [](int64_t a, int64_t b) { return b > 0 ? double(a) / double(b) : 0.0; };
    result.doc = {{"files", result.files},
                  {"image", {{"width", r.image.width}, {"height", r.image.height}}},
                  {"camera",
                   {{"projection", scene.camera.projection == render::Projection::Perspective
                                       ? "perspective"
                                       : "orthographic"},
                    {"view", render::viewName(scene.camera.view)},
                    {"eye", vec(r.camera.eye())},
                    {"forward", vec(r.camera.forward())},
                    {"up", vec(r.camera.up())}}},
                  {"entries", jEntries},
                  {"cuts", scene.cuts.size()},
                  {"quality",
                   {{"raysPerPixel", scene.quality.raysPerPixel},
                    {"stepsPerVoxel", scene.quality.stepsPerVoxel},
                    {"refine", scene.quality.refine},
                    {"blocky", scene.quality.blocky}}},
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
                  {"gridBytesRead", gridBytesRead},
                  {"atlasGridBytes", atlasGridBytes},
                  {"gridBytesFraction", ratio(gridBytesRead, atlasGridBytes)},
                  {"sourceBytesTouched", touched},
                  {"sourceBytes", total},
                  {"sourceBytesFraction", ratio(touched, total)},
                  {"sources", jSources},
                  {"seconds",
                   {{"open", open},
                    {"loadGrids", loadGrids},
                    {"prepare", prepare},
                    {"trace", st.traceSeconds},
                    {"write", write},
                    {"total", totalSeconds}}}};

    std::string files;
    for (const auto& f : result.files) files += (files.empty() ? "" : ", ") + f;
    result.text =
        "wrote " + files + "\n" + std::to_string(r.image.width) + "x" +
        std::to_string(r.image.height) + ", " + std::to_string(entries.size()) + " entr" +
        (entries.size() == 1 ? "y" : "ies") + ", " + std::to_string(st.rays) + " rays, " +
        std::to_string(st.hits) + " hits; read " + formatBytes(double(gridBytesRead)) +
        " of grids (" +
        text::formatNumber(std::round(1000.0 * ratio(gridBytesRead, atlasGridBytes)) / 10.0) +
        "% of the atlas) and " + formatBytes(double(touched)) + " of sources; " +
        formatSeconds(totalSeconds) + " (trace " + formatSeconds(st.traceSeconds) + ")";
    return result;
}

RenderRunResult runRender(const RenderRunOptions& o) {
    const auto start = Clock::now();
    checkOutput(o.out);
    const render::Scene scene = sceneFromOptions(o);
    const std::vector<render::Aov> aovs = render::parseAovs(o.aovs);
    const store::Atlas atlas = store::Atlas::open(o.atlas);
    return renderAtlas(atlas, scene, o.out, aovs, secondsSince(start));
}

}  // namespace cryoatlas::cli
