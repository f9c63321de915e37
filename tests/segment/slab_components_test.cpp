// Component selection and 3-D hole filling by z-slabs against the in-memory functions on the
// whole mask (bit for bit, and the component count): random and blob masks, a spiral and combs
// whose components cross every slab, empty slabs, slab depths 1, 2, 7 and uneven partitions,
// every connectivity and ComponentChoice mode (size ties, world seeds), seed and usage errors,
// hole filling with and without a region, and cavities at the volume's first and last planes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "atlas/core/error.h"
#include "segment/components.h"
#include "segment/fill_holes.h"
#include "segment/mask_test_support.h"
#include "segment/slab_components.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

const Connectivity kConnectivities[] = {Connectivity::Face6, Connectivity::FaceEdge18,
                                        Connectivity::Full26};

// (z0, depth) of consecutive slabs covering 0 .. nz, the depths taken from `pattern` in turn
// (the last slab cut to fit).
using Partition = std::vector<std::pair<int64_t, int64_t>>;
Partition partitionOf(int64_t nz, const std::vector<int64_t>& pattern) {
    Partition out;
    size_t k = 0;
    for (int64_t z = 0; z < nz; k = (k + 1) % pattern.size()) {
        const int64_t d = std::min(pattern[k], nz - z);
        out.push_back({z, d});
        z += d;
    }
    return out;
}

const std::vector<std::vector<int64_t>> kPatterns = {{1}, {2}, {7}, {3, 1, 5, 2}, {1000}};

std::string describe(const std::vector<int64_t>& pattern) {
    std::string s = "depths";
    for (int64_t d : pattern) s += " " + std::to_string(d);
    return s;
}

// Planes z0 .. z0 + depth - 1 of `m`, with the geometry of that sub-grid.
Mask slabOf(const Mask& m, int64_t z0, int64_t depth) {
    Mask s({m.dim(0), m.dim(1), depth}, subGridGeometry(m.geometry(), {0, 0, z0}));
    const int64_t words = m.wordsPerRow() * m.dim(1) * depth;
    if (words) std::copy(m.row(0, z0), m.row(0, z0) + words, s.words());
    return s;
}

void putSlab(Mask& whole, const Mask& slab, int64_t z0) {
    ASSERT_EQ(slab.dim(0), whole.dim(0));
    ASSERT_EQ(slab.dim(1), whole.dim(1));
    std::copy(slab.words(), slab.words() + slab.wordCount(),
              whole.wordCount() ? whole.row(0, z0) : whole.words());
}

ComponentSelection slabSelect(const Mask& m, const ComponentChoice& choice, const Partition& p,
                              bool threaded = true) {
    SlabComponents sc(m.dims(), m.geometry(), choice, threaded);
    for (const auto& [z0, d] : p) sc.scan(slabOf(m, z0, d), z0);
    ComponentSelection out{Mask(m.dims(), m.geometry()), sc.componentCount()};
    for (const auto& [z0, d] : p) {
        const Mask kept = sc.select(slabOf(m, z0, d), z0);
        EXPECT_EQ(kept.dims(), (Dims{m.dim(0), m.dim(1), d}));
        EXPECT_EQ(kept.geometry(), subGridGeometry(m.geometry(), {0, 0, z0}));
        putSlab(out.mask, kept, z0);
    }
    return out;
}

Mask slabFill(const Mask& m, Connectivity bg, const Mask* region, const Partition& p,
              bool threaded = true) {
    SlabHoleFill f(m.dims(), bg, threaded);
    for (const auto& [z0, d] : p) {
        const Mask r = region ? slabOf(*region, z0, d) : Mask();
        f.scan(slabOf(m, z0, d), z0, region ? &r : nullptr);
    }
    Mask out(m.dims(), m.geometry());
    for (const auto& [z0, d] : p) {
        const Mask r = region ? slabOf(*region, z0, d) : Mask();
        putSlab(out, f.fill(slabOf(m, z0, d), z0, region ? &r : nullptr), z0);
    }
    return out;
}

// Processes' parts of 0 .. nz (each non-empty): two halves; three uneven parts with a one-plane
// part first; and one-plane parts at both ends. Volumes too thin for a split get none.
std::vector<std::vector<SlabPart>> partsOf(int64_t nz) {
    std::vector<std::vector<SlabPart>> out;
    if (nz >= 2) out.push_back({{0, nz / 2}, {nz / 2, nz}});
    if (nz >= 5) out.push_back({{0, 1}, {1, nz / 3 + 1}, {nz / 3 + 1, nz}});
    if (nz >= 4) out.push_back({{0, 1}, {1, nz - 1}, {nz - 1, nz}});
    return out;
}

std::string describe(const std::vector<SlabPart>& parts) {
    std::string s = "parts";
    for (const SlabPart& p : parts) s += " " + std::to_string(p.begin) + ".." + std::to_string(p.end);
    return s;
}

// As the processes of one run: each part scanned by its own object in slabs of `pattern`, the
// summaries merged by every part, and pass 2 of each slab by the next part's object (pass 2 may
// revisit any part's slabs).
template <class Slabwise, class Make, class Scan, class Pass2>
Mask byParts(const Mask& m, const std::vector<SlabPart>& parts,
             const std::vector<int64_t>& pattern, Make&& make, Scan&& scan, Pass2&& pass2,
             std::vector<Slabwise>& objects) {
    std::vector<Partition> slabs;
    std::vector<std::string> summaries;
    for (const SlabPart& part : parts) {
        objects.push_back(make(part));
        Partition p = partitionOf(part.end - part.begin, pattern);
        for (auto& [z0, d] : p) {
            z0 += part.begin;
            scan(objects.back(), slabOf(m, z0, d), z0);
        }
        slabs.push_back(std::move(p));
        summaries.push_back(objects.back().summary());
    }
    for (Slabwise& o : objects) o.merge(summaries);
    Mask out(m.dims(), m.geometry());
    for (size_t k = 0; k < parts.size(); ++k)
        for (const auto& [z0, d] : slabs[k])
            putSlab(out, pass2(objects[(k + 1) % objects.size()], slabOf(m, z0, d), z0), z0);
    return out;
}

// The slab selection equals the in-memory one on every partition, and split into processes'
// parts; the count too.
void expectSameSelection(const Mask& m, const ComponentChoice& choice, const std::string& what) {
    const ComponentSelection whole = selectComponentsCounted(m, choice);
    for (const std::vector<int64_t>& pattern : kPatterns) {
        const ComponentSelection slabs = slabSelect(m, choice, partitionOf(m.dim(2), pattern));
        EXPECT_TRUE(slabs.mask.sameBits(whole.mask))
            << what << ", " << describe(pattern) << ": " << slabs.mask.count() << " voxels kept, "
            << whole.mask.count() << " in memory";
        EXPECT_EQ(slabs.componentCount, whole.componentCount) << what << ", " << describe(pattern);
        for (const std::vector<SlabPart>& parts : partsOf(m.dim(2))) {
            std::vector<SlabComponents> objects;
            const Mask kept = byParts(
                m, parts, pattern,
                [&](const SlabPart& part) {
                    return SlabComponents(m.dims(), m.geometry(), choice, true, part);
                },
                [](SlabComponents& o, const Mask& slab, int64_t z0) { o.scan(slab, z0); },
                [](SlabComponents& o, const Mask& slab, int64_t z0) { return o.select(slab, z0); },
                objects);
            EXPECT_TRUE(kept.sameBits(whole.mask))
                << what << ", " << describe(pattern) << ", " << describe(parts) << ": "
                << kept.count() << " voxels kept, " << whole.mask.count() << " in memory";
            for (const SlabComponents& o : objects)
                EXPECT_EQ(o.componentCount(), whole.componentCount)
                    << what << ", " << describe(pattern) << ", " << describe(parts);
        }
    }
}

void expectSameFill(const Mask& m, Connectivity bg, const Mask* region, const std::string& what) {
    const Mask whole = fillHoles(m, bg, region);
    for (const std::vector<int64_t>& pattern : kPatterns) {
        const Mask slabs = slabFill(m, bg, region, partitionOf(m.dim(2), pattern));
        EXPECT_TRUE(slabs.sameBits(whole))
            << what << ", " << describe(pattern) << ": " << slabs.count() << " voxels, "
            << whole.count() << " in memory";
        for (const std::vector<SlabPart>& parts : partsOf(m.dim(2))) {
            std::vector<SlabHoleFill> objects;
            auto regionSlab = [&](const Mask& slab, int64_t z0) {
                return region ? slabOf(*region, z0, slab.dim(2)) : Mask();
            };
            const Mask filled = byParts(
                m, parts, pattern,
                [&](const SlabPart& part) { return SlabHoleFill(m.dims(), bg, true, part); },
                [&](SlabHoleFill& o, const Mask& slab, int64_t z0) {
                    const Mask r = regionSlab(slab, z0);
                    o.scan(slab, z0, region ? &r : nullptr);
                },
                [&](SlabHoleFill& o, const Mask& slab, int64_t z0) {
                    const Mask r = regionSlab(slab, z0);
                    return o.fill(slab, z0, region ? &r : nullptr);
                },
                objects);
            EXPECT_TRUE(filled.sameBits(whole))
                << what << ", " << describe(pattern) << ", " << describe(parts) << ": "
                << filled.count() << " voxels, " << whole.count() << " in memory";
        }
    }
}

std::vector<ComponentChoice> sizeChoices(Connectivity c) {
    return {ComponentChoice::largest(c),     ComponentChoice::nLargest(1, c),
            ComponentChoice::nLargest(3, c), ComponentChoice::nLargest(1000000, c),
            ComponentChoice::atLeast(1, c),  ComponentChoice::atLeast(3, c),
            ComponentChoice::atLeast(40, c)};
}

std::string nameOf(const ComponentChoice& ch) {
    static const char* modes[] = {"seeds", "largest", "minimum size", "n largest", "remove seeds"};
    return std::string(modes[int(ch.mode)]) + " (min " + std::to_string(ch.minimumSize) + ", n " +
           std::to_string(ch.count) + ", " + std::to_string(int(ch.connectivity)) + "-connected)";
}

// Up to n set voxels of `m`, chosen at random from a fixed seed.
std::vector<VoxelIndex> setVoxels(const Mask& m, size_t n, uint64_t seed) {
    std::vector<VoxelIndex> all;
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x)
                if (m.get(x, y, z)) all.push_back({x, y, z});
    std::mt19937_64 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(std::min(n, all.size()));
    return all;
}

Mask blobs(const Dims& d, int n, double r, uint64_t seed) {
    Mask m(d);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < n; ++i)
        paintSphere(m,
                    glm::dvec3(u(rng) * double(d[0]), u(rng) * double(d[1]), u(rng) * double(d[2])),
                    r * (0.5 + u(rng)));
    return m;
}

// A helix of 2x2 voxel cross-section that climbs through every plane, each step moving by at
// most one voxel in x or y (6-connected), plus loose voxels beside it.
Mask spiral(const Dims& d) {
    Mask m(d);
    const double cx = 0.5 * double(d[0] - 2), cy = 0.5 * double(d[1] - 2);
    const double r = 0.4 * double(std::min(d[0], d[1]));
    int64_t px = -1, py = -1;
    for (int64_t z = 0; z < d[2]; ++z) {
        const double a = 0.15 * double(z);
        int64_t x = int64_t(std::lround(cx + r * std::cos(a)));
        int64_t y = int64_t(std::lround(cy + r * std::sin(a)));
        if (px >= 0) {  // at most one step per axis from the previous plane
            x = std::clamp(x, px - 1, px + 1);
            y = std::clamp(y, py - 1, py + 1);
        }
        for (int64_t dy = 0; dy < 2; ++dy)
            for (int64_t dx = 0; dx < 2; ++dx) m.set(x + dx, y + dy, z, true);
        px = x;
        py = y;
        if (z % 3 == 0) m.set((x + d[0] / 2) % d[0], (y + d[1] / 2) % d[1], z, true);
    }
    return m;
}

}  // namespace

TEST(SlabComponents, PartitionsCoverTheVolume) {
    // The helper itself: uneven depths, the last slab cut to fit.
    EXPECT_EQ(partitionOf(10, {3, 1, 5, 2}), (Partition{{0, 3}, {3, 1}, {4, 5}, {9, 1}}));
    EXPECT_EQ(partitionOf(4, {7}), (Partition{{0, 4}}));
}

TEST(SlabComponents, MatchesInMemoryOnRandomMasks) {
    for (double density : {0.1, 0.3, 0.5, 0.75})
        for (uint64_t seed : {1u, 2u}) {
            const Mask m = randomMask({67, 13, 23}, density, seed);
            for (Connectivity c : kConnectivities)
                for (const ComponentChoice& ch : sizeChoices(c))
                    expectSameSelection(m, ch,
                                        nameOf(ch) + ", density " + std::to_string(density) +
                                            ", seed " + std::to_string(seed));
        }
}

TEST(SlabComponents, MatchesInMemoryOnBlobMasks) {
    const Mask m = blobs({70, 41, 50}, 14, 6.0, 5);
    ASSERT_GT(componentSizes(m, Connectivity::Face6).size(), 3u);
    for (Connectivity c : kConnectivities)
        for (const ComponentChoice& ch : sizeChoices(c)) expectSameSelection(m, ch, nameOf(ch));
}

TEST(SlabComponents, SpiralCrossingEverySlabIsOneComponent) {
    const Mask m = spiral({40, 36, 60});
    for (Connectivity c : kConnectivities) {
        const ComponentSelection whole = selectComponentsCounted(m, ComponentChoice::largest(c));
        const ComponentSelection slabs =
            slabSelect(m, ComponentChoice::largest(c), partitionOf(60, {1}));
        EXPECT_TRUE(slabs.mask.sameBits(whole.mask)) << int(c);
        EXPECT_EQ(slabs.componentCount, whole.componentCount) << int(c);
        EXPECT_EQ(slabs.mask.count(), 4 * 60) << int(c);  // the whole helix, nothing else
        for (const ComponentChoice& ch : sizeChoices(c)) expectSameSelection(m, ch, nameOf(ch));
        // Seeded at its top: the whole helix, found through every slab's face.
        const VoxelIndex top = setVoxels(slabOf(m, 59, 1), 64, 0).front();
        const ComponentChoice bySeed = ComponentChoice::bySeeds({{top[0], top[1], 59}}, c);
        expectSameSelection(m, bySeed, "seed at the top");
    }
}

TEST(SlabComponents, CombsMergeIntoTheEarliestRoot) {
    // Teeth that start apart in the first planes and meet in a bar at the last plane (their
    // roots merge late), and an inverted comb whose bar is at z = 0 and teeth separate upwards.
    const Dims d{66, 9, 20};
    Mask m(d);
    for (int64_t x = 2; x < 60; x += 4)
        for (int64_t z = 0; z < 20; ++z) m.set(x, 2, z, true);
    for (int64_t x = 2; x < 60; ++x) m.set(x, 2, 19, true);
    for (int64_t x = 1; x < 63; x += 3)
        for (int64_t z = 0; z < 20; ++z) m.set(x, 6, z, true);
    for (int64_t x = 1; x < 63; ++x) m.set(x, 6, 0, true);
    m.set(65, 8, 10, true);  // a loose voxel in the middle slab
    for (Connectivity c : kConnectivities) {
        EXPECT_EQ(selectComponentsCounted(m, ComponentChoice::atLeast(1, c)).componentCount, 3);
        for (const ComponentChoice& ch : sizeChoices(c)) expectSameSelection(m, ch, nameOf(ch));
        expectSameSelection(m, ComponentChoice::bySeeds({{65, 8, 10}}, c), "loose voxel");
        expectSameSelection(m, ComponentChoice::removingSeeds({{2, 2, 0}}, c), "comb removed");
    }
}

TEST(SlabComponents, EmptySlabsAndEmptyMasks) {
    Mask m = randomMask({33, 17, 30}, 0.4, 9);
    for (int64_t z = 8; z < 16; ++z)  // planes 8..15 empty: whole empty slabs at depth 1, 2, 7
        for (int64_t y = 0; y < 17; ++y)
            for (int64_t x = 0; x < 33; ++x) m.set(x, y, z, false);
    for (Connectivity c : kConnectivities)
        for (const ComponentChoice& ch : sizeChoices(c)) expectSameSelection(m, ch, nameOf(ch));
    const Mask none({33, 17, 30});
    for (const ComponentChoice& ch : sizeChoices(Connectivity::Full26)) {
        const ComponentSelection s = slabSelect(none, ch, partitionOf(30, {7}));
        EXPECT_EQ(s.mask.count(), 0);
        EXPECT_EQ(s.componentCount, 0);
    }
    // A volume of no planes has no slabs and no components; zero width has empty slabs.
    EXPECT_EQ(SlabComponents({4, 4, 0}, {}, ComponentChoice::largest()).componentCount(), 0);
    expectSameSelection(Mask({0, 5, 9}), ComponentChoice::largest(), "zero width");
    expectSameFill(Mask({0, 5, 9}), Connectivity::Face6, nullptr, "zero width");
}

TEST(SlabComponents, SizeTiesBreakByRasterOrder) {
    // Four components of 6 voxels: A in planes 0-1 (spans the first face at depth 1), B in plane
    // 3 alone, C in planes 4-6 (spans faces), D in plane 8 alone; a 5-voxel one first of all.
    const Dims d{20, 6, 10};
    Mask m(d);
    for (int64_t x = 10; x < 15; ++x) m.set(x, 0, 0, true);  // 5 voxels, earliest
    for (int64_t x = 0; x < 3; ++x)
        for (int64_t z = 0; z < 2; ++z) m.set(x, 2, z, true);  // A: 6, first voxel (0, 2, 0)
    for (int64_t x = 0; x < 6; ++x) m.set(x, 4, 3, true);      // B
    for (int64_t x = 0; x < 2; ++x)
        for (int64_t z = 4; z < 7; ++z) m.set(x + 10, 4, z, true);  // C
    for (int64_t x = 0; x < 6; ++x) m.set(x + 7, 1, 8, true);       // D
    for (Connectivity c : kConnectivities) {
        const Mask largest = slabSelect(m, ComponentChoice::largest(c), partitionOf(10, {1})).mask;
        EXPECT_EQ(largest.count(), 6);
        EXPECT_TRUE(largest.get(0, 2, 0)) << "A is the earliest of the ties";
        const Mask three =
            slabSelect(m, ComponentChoice::nLargest(3, c), partitionOf(10, {2})).mask;
        EXPECT_EQ(three.count(), 18);
        EXPECT_TRUE(three.get(0, 4, 3) && three.get(10, 4, 6) && !three.get(7, 1, 8));
        for (const ComponentChoice& ch : sizeChoices(c)) expectSameSelection(m, ch, nameOf(ch));
    }
    // Slabs [0], [1, 3], [4, 5], [6, 9]: a tie between a component inside one slab (decided
    // while scanning) and one spanning slabs (decided after the last scan). The earlier first
    // voxel wins either way round.
    const Partition p{{0, 1}, {1, 3}, {4, 2}, {6, 4}};
    Mask n(d);
    for (int64_t x = 0; x < 4; ++x) n.set(x, 1, 2, true);   // inside slab [1, 3], first
    for (int64_t z = 3; z < 7; ++z) n.set(15, 3, z, true);  // spans three slabs
    EXPECT_TRUE(slabSelect(n, ComponentChoice::largest(), p).mask.get(0, 1, 2));
    EXPECT_EQ(slabSelect(n, ComponentChoice::largest(), p).mask.count(), 4);
    expectSameSelection(n, ComponentChoice::largest(), "spanning tie later");
    Mask o(d);
    for (int64_t z = 1; z < 5; ++z) o.set(15, 3, z, true);  // spans two slabs, first
    for (int64_t x = 0; x < 4; ++x) o.set(x, 1, 7, true);   // inside slab [6, 9]
    EXPECT_TRUE(slabSelect(o, ComponentChoice::largest(), p).mask.get(15, 3, 1));
    EXPECT_EQ(slabSelect(o, ComponentChoice::largest(), p).mask.count(), 4);
    expectSameSelection(o, ComponentChoice::largest(), "spanning tie earlier");
}

TEST(SlabComponents, SeedsAndRemoveSeeds) {
    for (double density : {0.2, 0.5})
        for (Connectivity c : kConnectivities) {
            const Mask m = randomMask({45, 19, 26}, density, 11);
            for (size_t n : {1u, 3u, 12u}) {
                const std::vector<VoxelIndex> seeds = setVoxels(m, n, n + 7);
                expectSameSelection(m, ComponentChoice::bySeeds(seeds, c),
                                    "seeds " + std::to_string(n));
                expectSameSelection(m, ComponentChoice::removingSeeds(seeds, c),
                                    "remove seeds " + std::to_string(n));
            }
        }
}

TEST(SlabComponents, WorldSeeds) {
    Geometry g;
    g.spacing = {0.5, 0.5, 2.0};
    g.origin = {100, 200, -50};
    Mask m = blobs({40, 30, 24}, 8, 4.0, 3);
    m.geometry() = g;
    const std::vector<VoxelIndex> seeds = setVoxels(m, 3, 4);
    std::vector<glm::dvec3> world;
    for (const VoxelIndex& s : seeds)  // 0.2 of a voxel off still rounds to the voxel
        world.push_back(
            glm::dvec3(g.worldFromVoxel() * glm::dvec4(double(s[0]) + 0.2, double(s[1]) - 0.2,
                                                       double(s[2]) + 0.2, 1.0)));
    ComponentChoice both = ComponentChoice::byWorldSeeds(world);
    expectSameSelection(m, both, "world seeds");
    both.seeds = {seeds.front()};
    expectSameSelection(m, both, "voxel and world seeds");
    ComponentChoice removing = both;
    removing.mode = ComponentChoice::Mode::RemoveSeeds;
    expectSameSelection(m, removing, "removing world seeds");
    EXPECT_GT(selectComponents(m, ComponentChoice::byWorldSeeds(world)).count(), 0);
}

TEST(SlabComponents, InvalidChoicesThrowAsInMemory) {
    Mask m({8, 8, 8});
    m.set(1, 1, 1, true);
    m.set(1, 1, 6, true);
    auto inMemory = [&](const ComponentChoice& ch) {
        try {
            selectComponentsCounted(m, ch);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    // Checked at construction: outside the volume (world seeds too), none, bad numbers.
    const ComponentChoice atConstruction[] = {ComponentChoice::bySeeds({{1, 1, 8}}),
                                              ComponentChoice::bySeeds({{-1, 0, 0}}),
                                              ComponentChoice::removingSeeds({{9, 1, 1}}),
                                              ComponentChoice::byWorldSeeds({{1e300, 0, 0}}),
                                              ComponentChoice::bySeeds({}),
                                              ComponentChoice::removingSeeds({}),
                                              ComponentChoice::atLeast(0),
                                              ComponentChoice::nLargest(0),
                                              ComponentChoice::nLargest(-3)};
    for (const ComponentChoice& ch : atConstruction) {
        const std::string expected = inMemory(ch);
        ASSERT_NE(expected, "no error");
        try {
            SlabComponents sc(m.dims(), m.geometry(), ch);
            ADD_FAILURE() << "no error for " << expected;
        } catch (const InputError& e) {
            EXPECT_EQ(std::string(e.what()), expected);
        }
    }
    // A seed on background: from the scan of the slab that holds it, not before.
    const ComponentChoice bg = ComponentChoice::bySeeds({{1, 1, 6}, {2, 2, 5}});
    const std::string expected = inMemory(bg);
    EXPECT_NE(expected.find("(2, 2, 5)"), std::string::npos);
    EXPECT_NE(expected.find("background"), std::string::npos);
    SlabComponents sc(m.dims(), m.geometry(), bg);
    sc.scan(slabOf(m, 0, 2), 0);
    sc.scan(slabOf(m, 2, 2), 2);
    try {
        sc.scan(slabOf(m, 4, 2), 4);
        ADD_FAILURE() << "no error for a seed on background";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), expected);
    }
}

TEST(SlabComponents, SlabsOutOfOrderOrOfOtherDimsThrow) {
    const Mask m = randomMask({20, 10, 12}, 0.3, 1);
    SlabComponents sc(m.dims(), m.geometry(), ComponentChoice::largest());
    EXPECT_THROW(sc.componentCount(), UsageError);
    EXPECT_THROW(sc.select(slabOf(m, 0, 4), 0), UsageError);  // before every slab is scanned
    EXPECT_THROW(sc.scan(slabOf(m, 4, 4), 4), UsageError);    // a gap
    EXPECT_THROW(sc.scan(Mask({21, 10, 4}), 0), UsageError);  // other width
    EXPECT_THROW(sc.scan(Mask({20, 10, 0}), 0), UsageError);  // no planes
    sc.scan(slabOf(m, 0, 4), 0);
    EXPECT_THROW(sc.scan(slabOf(m, 0, 9), 4), UsageError);  // past dims.z
    sc.scan(slabOf(m, 4, 8), 4);
    EXPECT_THROW(sc.scan(slabOf(m, 11, 1), 12), UsageError);  // one too many
    EXPECT_THROW(sc.select(slabOf(m, 0, 3), 0), UsageError);  // another depth than pass 1
    EXPECT_THROW(sc.select(slabOf(m, 2, 4), 2), UsageError);  // a slab pass 1 did not scan
    EXPECT_TRUE(sc.select(slabOf(m, 4, 8), 4).dims() == (Dims{20, 10, 8}));  // any order
    // Other data in pass 2 than in pass 1 is caught when the label counts differ.
    Mask other = slabOf(m, 0, 4);
    other.set(0, 0, 0, !other.get(0, 0, 0));
    other.set(2, 0, 0, !other.get(2, 0, 0));
    other.set(4, 0, 0, !other.get(4, 0, 0));
    if (labelComponentRuns(other, Connectivity::Full26).count !=
        labelComponentRuns(slabOf(m, 0, 4), Connectivity::Full26).count) {
        EXPECT_THROW(sc.select(other, 0), UsageError);
    }
    SlabHoleFill f(m.dims(), Connectivity::Face6);
    EXPECT_THROW(f.fill(slabOf(m, 0, 4), 0, nullptr), UsageError);
    const Mask wrongRegion({20, 10, 3});
    EXPECT_THROW(f.scan(slabOf(m, 0, 4), 0, &wrongRegion), InputError);
}

TEST(SlabComponents, PartsMergeOnlyWhenCompleteAndInOrder) {
    const Mask m = randomMask({20, 10, 12}, 0.3, 1);
    const ComponentChoice ch = ComponentChoice::largest();
    SlabComponents a(m.dims(), m.geometry(), ch, true, SlabPart{0, 6});
    SlabComponents b(m.dims(), m.geometry(), ch, true, SlabPart{6, 12});
    EXPECT_THROW(a.summary(), UsageError);  // before the part's last slab
    EXPECT_THROW(b.scan(slabOf(m, 0, 6), 0), UsageError);  // outside the part
    EXPECT_THROW(a.scan(slabOf(m, 0, 7), 0), UsageError);  // past the part's end
    a.scan(slabOf(m, 0, 6), 0);
    b.scan(slabOf(m, 6, 6), 6);
    EXPECT_THROW(a.select(slabOf(m, 0, 6), 0), UsageError);  // before the merge
    EXPECT_THROW(a.merge({b.summary(), a.summary()}), UsageError);  // out of z order
    EXPECT_THROW(a.merge({a.summary()}), UsageError);               // not the whole volume
    EXPECT_THROW(SlabComponents(m.dims(), m.geometry(), ch, true, SlabPart{3, 13}), UsageError);
    const std::vector<std::string> all{a.summary(), b.summary()};
    a.merge(all);
    EXPECT_THROW(a.merge(all), UsageError);  // once
    EXPECT_EQ(a.componentCount(), selectComponentsCounted(m, ch).componentCount);
}

TEST(SlabComponents, IndependentOfThreads) {
    const Mask m = blobs({90, 70, 40}, 30, 7.0, 8);
    for (Connectivity c : kConnectivities) {
        const Partition p = partitionOf(40, {3, 1, 5, 2});
        const ComponentChoice ch = ComponentChoice::nLargest(4, c);
        const ComponentSelection a = slabSelect(m, ch, p, true);
        const ComponentSelection b = slabSelect(m, ch, p, false);
        EXPECT_TRUE(a.mask.sameBits(b.mask));
        EXPECT_EQ(a.componentCount, b.componentCount);
        EXPECT_TRUE(slabFill(m, c, nullptr, p, true).sameBits(slabFill(m, c, nullptr, p, false)));
    }
}

TEST(SlabHoleFill, MatchesInMemoryOnRandomMasks) {
    for (double density : {0.5, 0.65, 0.8})
        for (uint64_t seed : {3u, 4u}) {
            const Mask m = randomMask({67, 14, 21}, density, seed);
            for (Connectivity bg : kConnectivities) {
                const std::string what = std::to_string(int(bg)) +
                                         "-connected background, density " +
                                         std::to_string(density);
                if (bg == Connectivity::Face6) {
                    ASSERT_FALSE(fillHoles(m, bg).sameBits(m)) << what << ": no holes to fill";
                }
                expectSameFill(m, bg, nullptr, what);
            }
        }
}

TEST(SlabHoleFill, RegionFromABoxOrASphere) {
    const Dims d{70, 30, 28};
    const Mask m = randomMask(d, 0.7, 21);
    Mask box(d);
    for (int64_t z = 3; z < 25; ++z)
        for (int64_t y = 2; y < 27; ++y)
            for (int64_t x = 5; x < 66; ++x) box.set(x, y, z, true);
    Mask sphere(d);
    paintSphere(sphere, glm::dvec3(35, 15, 14), 13.0);
    for (Connectivity bg : kConnectivities) {
        if (bg == Connectivity::Face6) {  // the region changes what is filled
            ASSERT_FALSE(fillHoles(m, bg, &box).sameBits(fillHoles(m, bg)));
        }
        expectSameFill(m, bg, &box, "box region");
        expectSameFill(m, bg, &sphere, "sphere region");
    }
}

TEST(SlabHoleFill, HollowBallsAcrossSlabsAndAtTheVolumesFaces) {
    const Dims d{41, 40, 43};
    const glm::dvec3 c(20, 19.5, 21);
    Mask solid(d), cavity(d);
    paintSphere(solid, c, 15);
    paintSphere(cavity, c, 10);
    Mask hollow = solid;
    for (int64_t i = 0; i < hollow.wordCount(); ++i) hollow.words()[i] &= ~cavity.words()[i];
    for (Connectivity bg : kConnectivities)
        for (const std::vector<int64_t>& pattern : kPatterns)
            EXPECT_TRUE(slabFill(hollow, bg, nullptr, partitionOf(43, pattern)).sameBits(solid))
                << int(bg) << ", " << describe(pattern);
    // Cut by the volume's first or last plane, the cavity touches the border there: no hole,
    // although the slab faces in between are no border.
    for (const auto& [z0, depth] : Partition{{15, 28}, {0, 25}}) {
        const Mask cut = slabOf(hollow, z0, depth);
        ASSERT_TRUE(fillHoles(cut).sameBits(cut));
        ASSERT_FALSE(cut.sameBits(slabOf(solid, z0, depth)));
        for (Connectivity bg : kConnectivities) {
            EXPECT_TRUE(slabFill(cut, bg, nullptr, partitionOf(depth, {1})).sameBits(cut));
            expectSameFill(cut, bg, nullptr, "cut at z0 " + std::to_string(z0));
        }
    }
    // A cavity open only through the last plane of a one-plane last slab.
    Mask lid(d);
    for (int64_t z = 30; z < 43; ++z)
        for (int64_t y = 10; y < 20; ++y)
            for (int64_t x = 10; x < 20; ++x)
                if (z < 32 || y < 12 || y > 17 || x < 12 || x > 17) lid.set(x, y, z, true);
    for (Connectivity bg : kConnectivities) {
        expectSameFill(lid, bg, nullptr, "open at the last plane");
        EXPECT_TRUE(slabFill(lid, bg, nullptr, partitionOf(43, {42, 1})).sameBits(lid));
    }
}
