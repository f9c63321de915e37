// Accuracy against time, the renderer's central benchmark (issue 5). The default phantom (seed
// 1, 192 x 192 x 128 voxels of 0.833 x 0.833 x 0.9375 mm) is segmented with the example recipes,
// and a scene of its disjoint organs is rendered from the front at each quality setting: blocky
// (voxel faces), then sub-voxel surfaces at 1, 2 and 4 steps per voxel, with 1 and 4 rays per
// pixel, and refinement off (the first inside sample). Every pixel is compared with the exact
// first hit of the same ray on the phantom's analytic shapes: depth error in voxels of the finest
// spacing (mean and 95th percentile), normal error in degrees, and the fraction of pixels that
// show the wrong object. Time per frame is the median of 5 frames.
//   bench_render [--size N] [--csv FILE] [--svg FILE] [--only TEXT (settings whose name has it)]
// Writes the table to stdout, and a CSV and an SVG plot of error against time; with
// BENCH_RENDER_IMAGES=1 in the environment, also each row's frame as <masks>_<row>.png.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "bench_arguments.h"
#include "render/image_output.h"
#include "render_truth.h"

using namespace cryoatlas;

namespace {

struct Setting {
    std::string name;
    render::Quality quality;
};

/// A log-log plot of mean depth error against time per frame, one labelled point per setting.
void writeSvg(const std::string& file, const std::vector<std::string>& names,
              const std::vector<double>& seconds, const std::vector<double>& errors) {
    const double w = 640, h = 420, left = 70, right = 20, top = 30, bottom = 50;
    double tMin = 1e9, tMax = 0, eMin = 1e9, eMax = 0;
    for (size_t i = 0; i < names.size(); ++i) {
        tMin = std::min(tMin, seconds[i]);
        tMax = std::max(tMax, seconds[i]);
        eMin = std::min(eMin, errors[i]);
        eMax = std::max(eMax, errors[i]);
    }
    const double lt0 = std::log10(tMin) - 0.1, lt1 = std::log10(tMax) + 0.1;
    const double le0 = std::log10(eMin) - 0.1, le1 = std::log10(eMax) + 0.1;
    const auto X = [&](double t) { return left + (std::log10(t) - lt0) / (lt1 - lt0) * (w - left - right); };
    const auto Y = [&](double e) { return h - bottom - (std::log10(e) - le0) / (le1 - le0) * (h - top - bottom); };
    std::ofstream o(file);
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
      << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' fill='white'/>\n";
    o << "<text x='" << w / 2 << "' y='18' text-anchor='middle'>mean depth error against time per frame "
         "(log-log)</text>\n";
    o << "<line x1='" << left << "' y1='" << h - bottom << "' x2='" << w - right << "' y2='" << h - bottom
      << "' stroke='black'/>\n<line x1='" << left << "' y1='" << top << "' x2='" << left << "' y2='"
      << h - bottom << "' stroke='black'/>\n";
    o << "<text x='" << w / 2 << "' y='" << h - 12 << "' text-anchor='middle'>seconds per frame</text>\n";
    o << "<text x='16' y='" << h / 2 << "' transform='rotate(-90 16 " << h / 2
      << ")' text-anchor='middle'>mean depth error (voxels)</text>\n";
    for (int k = int(std::floor(lt0)); k <= int(std::ceil(lt1)); ++k)
        for (int m : {1, 2, 5}) {
            const double t = m * std::pow(10.0, k);
            if (std::log10(t) < lt0 || std::log10(t) > lt1) continue;
            o << "<text x='" << X(t) << "' y='" << h - bottom + 16 << "' text-anchor='middle'>" << t << "</text>\n";
        }
    for (int k = int(std::floor(le0)); k <= int(std::ceil(le1)); ++k)
        for (int m : {1, 2, 5}) {
            const double e = m * std::pow(10.0, k);
            if (std::log10(e) < le0 || std::log10(e) > le1) continue;
            o << "<text x='" << left - 6 << "' y='" << Y(e) + 4 << "' text-anchor='end'>" << e << "</text>\n";
        }
    const double goal = 0.25;
    if (std::log10(goal) > le0 && std::log10(goal) < le1)
        o << "<line x1='" << left << "' y1='" << Y(goal) << "' x2='" << w - right << "' y2='" << Y(goal)
          << "' stroke='grey' stroke-dasharray='4 4'/><text x='" << w - right - 4 << "' y='" << Y(goal) - 4
          << "' text-anchor='end' fill='grey'>goal 0.25 voxel</text>\n";
    for (size_t i = 0; i < names.size(); ++i)
        o << "<circle cx='" << X(seconds[i]) << "' cy='" << Y(errors[i]) << "' r='4' fill='steelblue'/>"
          << "<text x='" << X(seconds[i]) + 6 << "' y='" << Y(errors[i]) - 6 << "'>" << names[i] << "</text>\n";
    o << "</svg>\n";
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv,
                          "[--size N] [--csv FILE] [--svg FILE] [--only TEXT (settings whose name has it)]");
    const int size = int(args.integer("--size", 512, 16, 16384));
    const std::string csv = args.text("--csv").value_or("bench_render.csv");
    const std::string svg = args.text("--svg").value_or("bench_render.svg");
    const std::string only = args.text("--only").value_or("");
    args.finish();
    try {
        const ingest::Phantom phantom = ingest::makePhantom(ingest::PhantomOptions{});
        const std::vector<std::string> names = {"liver", "kidney_left", "kidney_right", "heart",
                                                "stomach", "aorta", "vertebra", "muscle_back_left",
                                                "muscle_back_right"};
        const auto objects = ingest::phantomObjects(1);
        const auto& sp = phantom.rgb.geometry().spacing;
        const double voxelMm = std::min({sp.x, sp.y, sp.z});
        using SS = render::SurfaceSource;
        using NS = render::NormalSource;

        struct EntrySet {
            std::string name;
            std::vector<bench::TruthEntry> entries;
        };
        std::vector<EntrySet> sets;
        sets.push_back({"exact", bench::phantomEntries(phantom, names, true)});
        sets.push_back({"exact", bench::phantomEntries(phantom, names, true, SS::Ellipsoids, NS::Colour)});
        sets.push_back({"recipes", bench::phantomEntries(phantom, names, false)});
        sets.push_back({"recipes", bench::phantomEntries(phantom, names, false, SS::Ellipsoids, NS::Colour)});

        render::Scene scene;
        scene.image.width = scene.image.height = size;
        scene.camera.view = render::View::Anterior;
        std::vector<render::RenderEntry> frameEntries;
        for (const auto& t : sets[0].entries) frameEntries.push_back(t.entry);
        const render::Camera camera(scene.camera, render::entriesBounds(frameEntries), size, size);
        std::vector<int> labels, labelOfId{0};
        for (const auto& t : sets[0].entries) {
            labels.push_back(t.label);
            labelOfId.push_back(t.label);
        }
        const auto truth = bench::truthImage(camera, size, size, objects, labels);
        // Every frame uses this camera, whatever its entries' bounds.
        scene.camera.view = render::View::None;
        scene.camera.eye = camera.eye();
        scene.camera.lookAt = camera.eye() + camera.forward();
        scene.camera.up = camera.up();

        // (entry set, setting): the quality sweep on the exact segmentation with the default
        // sources, then the ellipsoid crossing and colour normals, then the recipes' masks.
        struct Row {
            size_t set;
            Setting setting;
        };
        std::vector<Row> rows;
        const auto add = [&](size_t set, const std::string& name, bool blocky, double steps, int rays,
                             bool refine) {
            render::Quality q;
            q.blocky = blocky;
            q.stepsPerVoxel = steps;
            q.raysPerPixel = rays;
            q.refine = refine;
            rows.push_back({set, {name, q}});
        };
        add(0, "blocky", true, 1, 1, false);
        add(0, "blocky 4rpp", true, 1, 4, false);
        add(0, "no-refine 2spv", false, 2, 1, false);
        add(0, "1spv", false, 1, 1, true);
        add(0, "2spv (default)", false, 2, 1, true);
        add(0, "4spv", false, 4, 1, true);
        add(0, "2spv 4rpp", false, 2, 4, true);
        add(0, "4spv 4rpp", false, 4, 4, true);
        add(1, "ellipsoid 2spv", false, 2, 1, true);
        add(2, "blocky", true, 1, 1, false);
        add(2, "2spv (default)", false, 2, 1, true);
        add(3, "ellipsoid 2spv", false, 2, 1, true);

        std::printf("renderer accuracy against time: phantom seed 1, %zu organs, %dx%d anterior view, "
                    "depth in voxels of %.4f mm, median of 5 frames, %s\n",
                    names.size(), size, size, voxelMm, "2 threads unless limited");
        std::printf("masks: exact = the phantom's exact labels (the renderer's error alone); recipes = "
                    "the example recipes' masks (segmentation error included)\n");
        std::printf("%-8s %-16s %9s %8s %9s %8s %9s %9s %9s\n", "masks", "setting", "ms/frame",
                    "depth", "depth p95", "signed", "normal", "wrong obj", "samples");
        std::ofstream out(csv);
        out << "masks,setting,seconds_per_frame,mean_depth_voxels,p95_depth_voxels,signed_depth_voxels,"
               "mean_normal_deg,p95_normal_deg,wrong_object_fraction,samples_per_ray\n";
        std::vector<std::string> plotNames;
        std::vector<double> plotSeconds, plotErrors;
        for (const Row& row : rows) {
            if (!only.empty() && row.setting.name.find(only) == std::string::npos) continue;
            std::vector<render::RenderEntry> entries;
            for (const auto& t : sets[row.set].entries) entries.push_back(t.entry);
            scene.quality = row.setting.quality;
            render::RenderResult last = render::renderScene(scene, entries);
            const double seconds = bench::medianSeconds(5, [&] { last = render::renderScene(scene, entries); });
            const bench::FrameError e = bench::frameError(last.image, truth, labelOfId, voxelMm);
            const double spr = double(last.stats.samples + last.stats.voxelsVisited) / double(last.stats.rays);
            const std::string& masks = sets[row.set].name;
            std::printf("%-8s %-16s %9.1f %8.3f %9.3f %8.3f %9.2f %9.4f %9.1f\n", masks.c_str(),
                        row.setting.name.c_str(), seconds * 1e3, e.meanDepth, e.p95Depth, e.signedDepth,
                        e.meanNormalDeg, e.wrongObject, spr);
            out << masks << ',' << row.setting.name << ',' << seconds << ',' << e.meanDepth << ','
                << e.p95Depth << ',' << e.signedDepth << ',' << e.meanNormalDeg << ',' << e.p95NormalDeg
                << ',' << e.wrongObject << ',' << spr << '\n';
            if (row.set == 0) {
                plotNames.push_back(row.setting.name);
                plotSeconds.push_back(seconds);
                plotErrors.push_back(std::max(e.meanDepth, 1e-4));
            }
            if (std::getenv("BENCH_RENDER_IMAGES"))
                render::writeRender(last.image, masks + "_" + std::to_string(&row - rows.data()) + ".png", {});
        }
        writeSvg(svg, plotNames, plotSeconds, plotErrors);
        std::printf("wrote %s and %s (the exact-mask sweep)\n", csv.c_str(), svg.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_render: %s\n", e.what());
        return 1;
    }
    return 0;
}
