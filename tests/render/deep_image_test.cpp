// Frames traced in parts of z and composited from their deep images (render/deep_image.h,
// render/render_across.h) against the same frame traced whole (renderScene): every byte of the
// image and its AOVs must match, for 1 to 7 parts, equal slabs and planes at awkward places
// (voxel centres, a sphere's centre, one voxel apart), on scenes whose rays cross the planes
// obliquely, run along z, or never cross them (d.z = 0), with entries that touch, a
// semi-transparent entry, cut planes, a camera inside an entry, and 4 rays per pixel. Plus the
// processes of a run played by threads, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "render/deep_image.h"
#include "render/ray_caster.h"
#include "render/render_across.h"
#include "support/render_phantom.h"
#include "support/thread_ranks.h"

namespace cryoatlas::render {
namespace {

using test::Phantom;

/// Three entries that touch, the sphere semi-transparent when `glass`.
struct Shapes {
    Phantom phantom{Dims{40, 36, 30}, geometry()};
    std::vector<RenderEntry> entries;

    static Geometry geometry() {
        Geometry g;
        g.spacing = {0.9, 1.0, 1.6};
        g.origin = {-3.0, 2.0, 5.0};
        return g;
    }
    explicit Shapes(bool glass) {
        // World mm: the sphere sits on the box; the torus passes through both.
        const size_t ball = phantom.add(test::sphereSdf({14.0, 20.0, 28.0}, 8.0), {200.0, 70.0, 60.0}, 1200.0);
        const size_t box = phantom.add(test::boxSdf({14.0, 20.0, 15.0}, {9.0, 7.0, 5.0}), {230.0, 205.0, 120.0}, 900.0);
        const size_t ring = phantom.add(test::torusSdf({20.0, 18.0, 22.0}, 9.0, 2.5), {90.0, 200.0, 90.0}, 2000.0);
        EntryStyle style;
        if (glass) style.opacity = 0.45;
        entries = {phantom.colourEntry(ball, 1, style), phantom.maskEntry(box, 2),
                   phantom.thresholdEntry(ring, 3)};
    }
};

Scene perspective(const glm::dvec3& eye, const glm::dvec3& at, int size) {
    Scene s = test::perspectiveView(eye, at, size, size);
    s.light.direction = {0.3, 0.7, -0.6};
    s.image.background = {0.05, 0.07, 0.1};
    return s;
}

Scene orthographic(View view, int size) { return test::orthographicView(view, size, size - 6); }

/// Pixels where any byte of the image or an AOV differs.
int differingPixels(const RenderImage& a, const RenderImage& b) {
    if (a.width != b.width || a.height != b.height) return -1;
    int n = 0;
    for (size_t p = 0; p < size_t(a.width) * a.height; ++p)
        n += std::memcmp(&a.rgb[3 * p], &b.rgb[3 * p], 12) != 0 || std::memcmp(&a.normal[3 * p], &b.normal[3 * p], 12) != 0 ||
             std::memcmp(&a.depth[p], &b.depth[p], 4) != 0 || a.id[p] != b.id[p] || a.cutFace[p] != b.cutFace[p];
    return n;
}

RenderImage byParts(const Scene& s, const std::vector<RenderEntry>& entries, const std::vector<ZPart>& parts,
                    bool viaBytes = false) {
    std::vector<DeepImage> deep;
    for (const ZPart& part : parts) {
        DeepImage d = traceDeepImage(s, entries, part);
        deep.push_back(viaBytes ? unpackDeepImage(packDeepImage(d)) : std::move(d));
    }
    return compositeDeepImages(s, entries, deep).image;
}

/// Parts cut at the given planes (increasing).
std::vector<ZPart> cutAt(const std::vector<double>& planes) {
    std::vector<ZPart> parts(planes.size() + 1);
    for (size_t i = 0; i < planes.size(); ++i) {
        parts[i].zHi = planes[i];
        parts[i + 1].zLo = planes[i];
    }
    return parts;
}

std::vector<Scene> scenes() {
    std::vector<Scene> out;
    Scene a = perspective({-25.0, -30.0, 60.0}, {14.0, 20.0, 20.0}, 56);
    a.quality.raysPerPixel = 4;
    out.push_back(a);
    out.push_back(perspective({40.0, 60.0, -20.0}, {16.0, 20.0, 22.0}, 48));  // from below
    Scene cut = perspective({-10.0, -35.0, 45.0}, {14.0, 20.0, 20.0}, 48);
    cut.cuts.push_back(CutPlane{{14.0, 20.0, 24.0}, glm::normalize(glm::dvec3(0.3, -0.5, 1.0))});
    cut.cuts.push_back(CutPlane{{0.0, 14.0, 0.0}, {0.0, -1.0, 0.0}});
    out.push_back(cut);
    out.push_back(orthographic(View::Superior, 48));  // rays along -z: every ray crosses every plane
    out.push_back(orthographic(View::Inferior, 40));
    out.push_back(orthographic(View::Left, 48));      // d.z = 0: each ray lies in one part
    Scene inside = perspective({14.0, 20.0, 27.0}, {30.0, 24.0, 10.0}, 40);  // in the sphere
    inside.camera.nearMm = 1.0;
    out.push_back(inside);
    // Other qualities: long and odd steps, no refinement.
    Scene coarse = a;
    coarse.quality.raysPerPixel = 1;
    coarse.quality.stepsPerVoxel = 0.5;
    out.push_back(coarse);
    Scene odd = orthographic(View::Superior, 40);
    odd.quality.stepsPerVoxel = 7.3;
    out.push_back(odd);
    Scene unrefined = perspective({40.0, 60.0, -20.0}, {16.0, 20.0, 22.0}, 40);
    unrefined.quality.refine = false;
    out.push_back(unrefined);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 6; ++i) {
        glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        out.push_back(perspective(glm::dvec3(15.0, 20.0, 22.0) + 55.0 * dir, {15.0 + 4 * u(rng), 20.0, 22.0}, 36));
    }
    return out;
}

TEST(DeepImage, PartsOfZGiveTheWholeFrameByteForByte) {
    for (bool glass : {false, true}) {
        Shapes shapes(glass);
        const std::vector<std::vector<ZPart>> cuts{
            zParts(shapes.entries, 1), zParts(shapes.entries, 2), zParts(shapes.entries, 3),
            zParts(shapes.entries, 4), zParts(shapes.entries, 7),
            // Voxel centres (z = 5 + 1.6 k), the sphere's centre, planes one voxel apart, and a
            // plane outside everything.
            cutAt({5.0 + 1.6 * 10, 28.0}), cutAt({5.0 + 1.6 * 12, 5.0 + 1.6 * 13, 5.0 + 1.6 * 14}),
            cutAt({-100.0, 20.0, 20.000001, 1000.0})};
        int scene = 0;
        for (const Scene& s : scenes()) {
            const RenderResult whole = renderScene(s, shapes.entries);
            int hit = 0;
            for (uint32_t id : whole.image.id) hit += id != 0;
            EXPECT_GT(hit, 50) << "scene " << scene << " sees too little to test";
            for (size_t c = 0; c < cuts.size(); ++c)
                EXPECT_EQ(0, differingPixels(whole.image, byParts(s, shapes.entries, cuts[c], c == 3)))
                    << "scene " << scene << ", cut " << c << ", glass " << glass;
            ++scene;
        }
    }
}

TEST(DeepImage, AnEntryAcrossPartsCountsOnceAndPartsInAnyOrderGiveTheSameImage) {
    Shapes shapes(true);
    const Scene s = orthographic(View::Superior, 40);
    const std::vector<ZPart> parts = zParts(shapes.entries, 4);
    std::vector<DeepImage> deep;
    for (const ZPart& part : parts) deep.push_back(traceDeepImage(s, shapes.entries, part));
    // Looking down z, the semi-transparent sphere spans every part: several parts hit it.
    size_t sphereHits = 0;
    for (const DeepImage& d : deep)
        for (const DeepHit& h : d.hits) sphereHits += h.entry == 0;
    int sphere = 0;
    const RenderResult whole = renderScene(s, shapes.entries);
    for (uint32_t id : whole.image.id) sphere += id == 1;
    EXPECT_GT(sphereHits, size_t(sphere) + 20) << "some rays should meet the sphere in two parts";
    std::reverse(deep.begin(), deep.end());
    EXPECT_EQ(0, differingPixels(whole.image, compositeDeepImages(s, shapes.entries, deep).image));
    // Stats add up; rays are the frame's.
    const RenderResult merged = compositeDeepImages(s, shapes.entries, deep);
    EXPECT_EQ(merged.stats.rays, int64_t(s.image.width) * s.image.height);
    EXPECT_GE(merged.stats.hits, whole.stats.hits);
}

TEST(DeepImage, RenderAcrossThreadProcessesGivesTheFrameOnRankZero) {
    Shapes shapes(true);
    Scene s = scenes().front();
    const RenderResult whole = renderScene(s, shapes.entries);
    for (int n = 1; n <= 4; ++n) {
        std::vector<std::optional<RenderResult>> got(static_cast<size_t>(n));
        test::runOnThreadRanks(n, [&](Ranks& ranks) {
            got[size_t(ranks.rank())] = renderAcross(s, shapes.entries, ranks, false);
        });
        ASSERT_TRUE(got[0].has_value());
        EXPECT_EQ(0, differingPixels(whole.image, got[0]->image)) << n << " processes";
        for (int r = 1; r < n; ++r) EXPECT_FALSE(got[size_t(r)].has_value());
    }
    // A scene value that cannot be rendered fails on every process with the same error, also
    // when only the last process sees it; and so does rank 0's compositing failing after the
    // others sent their parts (here: rank 0 was given a frame of another size).
    Scene bad = s;
    bad.quality.raysPerPixel = 3;
    Scene wider = s;
    wider.image.width += 2;
    for (int n : {2, 3}) {
        for (int failing : {-1, n - 1, 0}) {
            std::vector<std::string> errors(static_cast<size_t>(n));
            test::runOnThreadRanks(n, [&](Ranks& ranks) {
                const int r = ranks.rank();
                const Scene& mine = failing == 0 ? (r == 0 ? wider : s) : (failing < 0 || r == failing ? bad : s);
                try {
                    renderAcross(mine, shapes.entries, ranks, false);
                } catch (const Error& e) {
                    errors[size_t(r)] = e.what();
                }
            });
            const std::string says = failing == 0 ? "same frame" : "rays_per_pixel";
            for (const std::string& e : errors)
                EXPECT_NE(e.find(says), std::string::npos) << n << " processes, failing " << failing << ": " << e;
        }
    }
}

TEST(DeepImage, BadInputIsRefused) {
    Shapes shapes(false);
    Scene s = orthographic(View::Anterior, 24);
    s.quality.blocky = true;
    const std::vector<ZPart> parts = zParts(shapes.entries, 2);
    EXPECT_THROW(traceDeepImage(s, shapes.entries, parts[0]), InputError);
    EXPECT_NO_THROW(traceDeepImage(s, shapes.entries, ZPart{}));  // a whole ray is fine blocky
    s.quality.blocky = false;
    EXPECT_THROW(traceDeepImage(s, shapes.entries, ZPart{4.0, 3.0}), UsageError);
    EXPECT_TRUE(traceDeepImage(s, shapes.entries, ZPart{20.0, 20.0}).hits.empty());  // empty part
    EXPECT_THROW(zParts(shapes.entries, 0), UsageError);
    DeepImage d = traceDeepImage(s, shapes.entries, parts[0]);
    Scene bigger = s;
    bigger.image.width += 1;
    EXPECT_THROW(compositeDeepImages(bigger, shapes.entries, {d}), UsageError);
    EXPECT_THROW(compositeDeepImages(s, shapes.entries, {}), UsageError);
    const std::string bytes = packDeepImage(d);
    EXPECT_THROW(unpackDeepImage(bytes.substr(0, bytes.size() - 1)), UsageError);
    EXPECT_THROW(unpackDeepImage(bytes + "x"), UsageError);
    EXPECT_THROW(unpackDeepImage(std::string(64, 'z')), UsageError);
    if (!d.hits.empty()) {
        d.hits.front().entry = 99;
        EXPECT_THROW(compositeDeepImages(s, shapes.entries, {d}), UsageError);
    }
}

}  // namespace
}  // namespace cryoatlas::render
