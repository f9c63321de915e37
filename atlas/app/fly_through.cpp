#include "atlas/app/fly_through.h"

#include <fstream>
#include <system_error>

#include "atlas/app/entry_views.h"
#include "atlas/app/render.h"
#include "atlas/app/source_views.h"
#include "atlas/core/error.h"
#include "atlas/core/stopwatch.h"
#include "render/image_output.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {

/// Makes `dir` if only it is missing, then proves it writable with a probe file.
void prepareDirectory(const fs::path& given) {
    // "frames/" names the directory "frames".
    const fs::path dir = given.has_filename() ? given : given.parent_path();
    std::error_code ec;
    if (!fs::exists(dir, ec)) {
        const fs::path parent = dir.parent_path();
        if (!parent.empty() && !fs::is_directory(parent, ec))
            throw UsageError("the frames' directory '" + dir.string() + "': its parent " +
                             parent.string() + " does not exist", "out");
        if (!fs::create_directory(dir, ec) || ec)
            throw UsageError("the frames' directory '" + dir.string() + "' cannot be made (" +
                             ec.message() + ")", "out");
    } else if (!fs::is_directory(dir, ec)) {
        throw UsageError("'" + dir.string() +
                         "' is not a directory; a fly-through's output names the directory its "
                         "frames go to", "out");
    }
    const fs::path probe = dir / ".cryoatlas-write-probe";
    {
        std::ofstream out(probe);
        if (!out || !(out << "x") || !(out.flush()))
            throw UsageError("the frames' directory '" + dir.string() + "' is not writable", "out");
    }
    fs::remove(probe, ec);
}

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

std::string frameFileName(int index, int frames) {
    int digits = 4;
    for (int n = frames - 1; n >= 10000; n /= 10) ++digits;
    std::string number = std::to_string(index);
    if (int(number.size()) < digits) number.insert(0, size_t(digits) - number.size(), '0');
    return "frame_" + number + ".png";
}

PathRender renderAtlasPath(const store::Atlas& atlas, const render::Scene& scene,
                           const render::CameraPath& path, const fs::path& outDir,
                           const Execution& exec) {
    PathRender out;
    out.poses = render::samplePath(path.points, path.frames, scene.camera.up);
    out.lengthMm = render::pathLength(path.points);
    prepareDirectory(outDir);

    SourceViews sources(atlas);
    EntryViews entries;
    std::vector<fs::path> written;
    fs::path partial;
    try {
        for (size_t i = 0; i < out.poses.size(); ++i) {
            exec.checkCancelled();
            render::Scene frameScene = scene;
            frameScene.camera = render::cameraAt(scene.camera, out.poses[i]);
            const Stopwatch tRender;
            const SceneRender r = renderAtlasScene(atlas, frameScene, exec, &sources, &entries);
            out.renderSeconds += tRender.seconds();
            out.width = r.frame->image.width;
            out.height = r.frame->image.height;
            out.entries = int(r.entries.size());
            out.rays += r.frame->stats.rays;
            out.hits += r.frame->stats.hits;
            out.gridBytesRead += r.gridBytesRead;
            out.atlasGridBytes = r.atlasGridBytes;

            const Stopwatch tWrite;
            const std::string name = frameFileName(int(i), int(out.poses.size()));
            partial = outDir / ("." + name.substr(0, name.size() - 4) + ".partial.png");
            render::writeRender(r.frame->image, partial, {});
            const fs::path final = outDir / name;
            std::error_code ec;
            fs::rename(partial, final, ec);
            if (ec) throw IoError(final.string() + ": cannot write the frame (" + ec.message() + ")");
            partial.clear();
            written.push_back(final);
            out.writeSeconds += tWrite.seconds();
        }
    } catch (...) {
        std::error_code ec;
        if (!partial.empty()) fs::remove(partial, ec);
        for (const fs::path& f : written) fs::remove(f, ec);
        throw;
    }
    out.files = std::move(written);
    return out;
}

nlohmann::json toJson(const PathRender& r) {
    nlohmann::json files = nlohmann::json::array(), frames = nlohmann::json::array();
    for (const auto& f : r.files) files.push_back(f.string());
    for (const auto& p : r.poses)
        frames.push_back({{"eye", vec(p.eye)}, {"forward", vec(p.forward)}, {"up", vec(p.up)},
                          {"arcMm", p.arcMm}});
    return {{"files", files},
            {"frames", frames},
            {"lengthMm", r.lengthMm},
            {"image", {{"width", r.width}, {"height", r.height}}},
            {"entries", r.entries},
            {"rays", r.rays},
            {"hits", r.hits},
            {"gridBytesRead", r.gridBytesRead},
            {"atlasGridBytes", r.atlasGridBytes},
            {"seconds",
             {{"render", r.renderSeconds},
              {"write", r.writeSeconds},
              {"total", r.renderSeconds + r.writeSeconds}}}};
}

}  // namespace cryoatlas::app
