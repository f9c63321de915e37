// The tiles of a frame and the entries each can show (render/entry_tiles.h), and the camera's
// projection they rest on (Camera::project). The tiles must never leave out an entry that a ray
// of the tile meets: checked against traceRay over every entry, at the centre and the corners of
// every pixel, for cameras outside (perspective and orthographic, near and far), at a grazing
// angle and inside an entry; the frame renderScene draws with them must be the one traceRay
// draws pixel by pixel; and they must leave entries out where nothing is near, or they would
// save nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/entry_tiles.h"
#include "render/ray_caster.h"
#include "support/render_phantom.h"

namespace cryoatlas::render {
namespace {

using test::Phantom;

/// Four small entries apart from one another, one of them a single voxel.
struct Apart {
    Phantom phantom{Dims{48, 40, 36}, geometry()};
    std::vector<RenderEntry> entries;

    static Geometry geometry() {
        Geometry g;
        g.spacing = {0.8, 1.0, 1.3};
        g.origin = {5.0, -4.0, 2.0};
        return g;
    }
    Apart() {
        const size_t a = phantom.add(test::sphereSdf({14.0, 8.0, 14.0}, 5.0), {200.0, 70.0, 60.0}, 1200.0);
        const size_t b = phantom.add(test::boxSdf({34.0, 22.0, 36.0}, {4.0, 6.0, 3.0}), {230.0, 205.0, 120.0}, 900.0);
        const size_t c = phantom.add(test::torusSdf({30.0, 10.0, 16.0}, 5.0, 1.6), {90.0, 200.0, 90.0}, 2000.0);
        // One voxel: the sphere's radius well below a voxel, at a voxel centre.
        const glm::dvec3 centre = glm::dvec3(geometry().worldFromVoxel() * glm::dvec4(10.0, 30.0, 26.0, 1.0));
        const size_t d = phantom.add(test::sphereSdf(centre, 0.3), {60.0, 60.0, 220.0}, 300.0);
        entries = {phantom.colourEntry(a, 1), phantom.maskEntry(b, 2), phantom.thresholdEntry(c, 3),
                   phantom.maskEntry(d, 4)};
    }
};

Apart& apart() {
    static Apart shapes;
    return shapes;
}

using test::orthographicView;
using test::perspectiveView;

std::vector<std::pair<std::string, Scene>> scenes() {
    std::vector<std::pair<std::string, Scene>> out;
    // Frames of 2 to 4 pixels a voxel, so that a tile is narrower than a brick.
    out.emplace_back("oblique", perspectiveView({-30.0, -40.0, 70.0}, {25.0, 15.0, 25.0}, 181, 141));
    out.emplace_back("far", perspectiveView({200.0, -300.0, 150.0}, {25.0, 15.0, 25.0}, 120, 120, 8.0));
    out.emplace_back("grazing", perspectiveView({25.0, -80.0, 24.9}, {25.0, 15.0, 25.0}, 192, 96, 30.0));
    out.emplace_back("inside", perspectiveView({14.0, 8.0, 14.0}, {34.0, 22.0, 36.0}, 99, 99, 90.0));
    out.emplace_back("superior", orthographicView(View::Superior, 150, 132));
    out.emplace_back("left", orthographicView(View::Left, 111, 153));
    return out;
}

/// The camera and the tiles of a scene's frame.
struct Framed {
    Camera camera;
    EntryTiles tiles;
    Framed(const Scene& s, const std::vector<RenderEntry>& entries)
        : camera(s.camera, entriesBounds(entries), s.image.width, s.image.height),
          tiles(camera, entries, s.image.width, s.image.height) {}
};

bool has(const uint64_t* bits, int id) {
    const size_t i = size_t(id - 1);  // the entries' ids are their index + 1
    return (bits[i / 64] >> (i % 64)) & 1u;
}

TEST(CameraProject, IsTheInverseOfRay) {
    const Box box{{0.0, 0.0, 0.0}, {40.0, 30.0, 20.0}};
    for (const auto& [name, s] : scenes()) {
        SCOPED_TRACE(name);
        const Camera cam(s.camera, box, s.image.width, s.image.height);
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(-0.5, 1.5), t(0.5, 300.0);
        for (int i = 0; i < 200; ++i) {
            const double px = u(rng) * s.image.width, py = u(rng) * s.image.height;
            const Ray r = cam.ray(px, py);
            glm::dvec2 p(-7.0);
            ASSERT_TRUE(cam.project(r.origin + t(rng) * r.dir, p));
            EXPECT_NEAR(p.x, px, 1e-7 * s.image.width);
            EXPECT_NEAR(p.y, py, 1e-7 * s.image.height);
        }
        if (s.camera.projection == Projection::Perspective) {
            glm::dvec2 p(-7.0);
            EXPECT_FALSE(cam.project(cam.eye() - cam.forward(), p));  // behind the eye
            EXPECT_FALSE(cam.project(cam.eye() + cam.right(), p));    // on the eye's plane
            EXPECT_EQ(p, glm::dvec2(-7.0));
        }
    }
}

TEST(EntryTiles, NeverLeaveOutAnEntryThatARayOfTheTileMeets) {
    const std::vector<RenderEntry>& entries = apart().entries;
    for (const auto& [name, s] : scenes()) {
        SCOPED_TRACE(name);
        const int w = s.image.width, h = s.image.height;
        const Framed f(s, entries);
        int hits = 0, missing = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (const glm::dvec2 o : {glm::dvec2(0.5, 0.5), glm::dvec2(0.01, 0.01), glm::dvec2(0.99, 0.01),
                                           glm::dvec2(0.01, 0.99), glm::dvec2(0.99, 0.99)}) {
                    // Each entry alone, so that one in front hides none behind it.
                    for (const RenderEntry& e : entries) {
                        const RayHit hit = traceRay(s, {e}, f.camera.ray(x + o.x, y + o.y));
                        if (!hit.hit) continue;
                        ++hits;
                        missing += !has(f.tiles.at(x, y), e.id);
                    }
                }
        EXPECT_GT(hits, 0);
        EXPECT_EQ(missing, 0);
    }
}

TEST(EntryTiles, LeaveOutWhatIsNotNearAndMarkEverythingFromInside) {
    const std::vector<RenderEntry>& entries = apart().entries;
    for (const auto& [name, s] : scenes()) {
        SCOPED_TRACE(name);
        const Framed f(s, entries);
        int marks = 0, slots = 0, firstMarks = 0, tiles = 0;
        for (int y = 0; y < s.image.height; y += EntryTiles::kTile)
            for (int x = 0; x < s.image.width; x += EntryTiles::kTile) {
                ++tiles;
                firstMarks += has(f.tiles.at(x, y), 1);
                for (const RenderEntry& e : entries) {
                    marks += has(f.tiles.at(x, y), e.id);
                    ++slots;
                }
            }
        std::printf("[ figures ] %s: %d of %d (tile, entry) pairs marked\n", name.c_str(), marks, slots);
        if (name == "inside") {
            // The eye lies in the first entry: its boxes reach the eye's plane.
            EXPECT_EQ(firstMarks, tiles);
        } else {
            EXPECT_LT(marks, slots / 2);
        }
        EXPECT_GT(marks, 0);
    }
}

TEST(EntryTiles, TheFrameIsTheOneEveryEntryGives) {
    const std::vector<RenderEntry>& entries = apart().entries;
    for (auto [name, s] : scenes()) {
        SCOPED_TRACE(name);
        const RenderResult r = renderScene(s, entries);
        int wrong = 0;
        for (int y = 0; y < r.image.height; ++y)
            for (int x = 0; x < r.image.width; ++x) {
                const RayHit hit = traceRay(s, entries, r.camera.ray(x + 0.5, y + 0.5));
                const size_t p = size_t(y) * r.image.width + x;
                wrong += (hit.hit ? uint32_t(hit.id) : 0u) != r.image.id[p] ||
                         (hit.hit && r.image.depth[p] != float(hit.t));
            }
        EXPECT_EQ(wrong, 0);
    }
}

}  // namespace
}  // namespace cryoatlas::render
