#include "render/deep_image.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "atlas/core/byte_pack.h"
#include "atlas/core/error.h"
#include "render/image_output.h"

namespace cryoatlas::render {

std::vector<ZPart> zParts(const std::vector<RenderEntry>& entries, int n) {
    if (n < 1) throw UsageError("zParts: at least one part");
    const Box b = entriesBounds(entries);
    const bool some = !b.empty() && std::isfinite(b.min.z) && std::isfinite(b.max.z);
    const double lo = some ? b.min.z : 0.0, hi = some && b.max.z > b.min.z ? b.max.z : lo + 1.0;
    std::vector<ZPart> parts(static_cast<size_t>(n));
    for (int i = 1; i < n; ++i) {
        const double plane = lo + (hi - lo) * double(i) / double(n);
        parts[size_t(i - 1)].zHi = plane;
        parts[size_t(i)].zLo = plane;
    }
    return parts;
}

DeepImage traceDeepImage(const Scene& scene, const std::vector<RenderEntry>& entries,
                         const ZPart& part, bool threaded, const Progress* progress) {
    const int w = scene.image.width, h = scene.image.height;
    DeepImage out;
    out.width = w;
    out.height = h;
    out.raysPerPixel = scene.quality.raysPerPixel;
    const size_t raysPerRow = size_t(std::max(w, 0)) * size_t(std::max(out.raysPerPixel, 0));
    out.counts.assign(raysPerRow * size_t(std::max(h, 0)), 0u);
    // A row is traced by one thread, its rays in order: each row's hits gather apart.
    std::vector<std::vector<DeepHit>> rows(static_cast<size_t>(std::max(h, 0)));
    out.stats = traceFrameHits(scene, entries, part, threaded, progress,
                               [&](size_t ray, const std::vector<Hit>& hits) {
        std::vector<DeepHit>& row = rows[ray / raysPerRow];
        out.counts[ray] = uint32_t(hits.size());
        for (const Hit& hit : hits) {
            DeepHit d;
            d.t = hit.t;
            d.sample = hit.sample;
            d.entry = uint32_t(hit.entry - entries.data());
            d.cutFace = hit.cutFace ? 1u : 0u;
            for (int c = 0; c < 3; ++c) {
                d.normal[c] = hit.normal[c];
                d.colour[c] = hit.colour[c];
            }
            row.push_back(d);
        }
    });
    size_t total = 0;
    for (const auto& row : rows) total += row.size();
    out.hits.reserve(total);
    for (auto& row : rows) {
        out.hits.insert(out.hits.end(), row.begin(), row.end());
        std::vector<DeepHit>().swap(row);
    }
    return out;
}

RenderResult compositeDeepImages(const Scene& scene, const std::vector<RenderEntry>& entries,
                                 const std::vector<DeepImage>& parts, bool threaded) {
    const auto start = std::chrono::steady_clock::now();
    const int w = scene.image.width, h = scene.image.height, perPixel = scene.quality.raysPerPixel;
    const size_t rays = size_t(w) * size_t(h) * size_t(perPixel);
    if (parts.empty()) throw UsageError("compositing a frame needs at least one part");
    RenderStats stats;
    double slowest = 0.0;
    // Where each part's rays start in its hits.
    std::vector<std::vector<size_t>> firsts(parts.size());
    for (size_t k = 0; k < parts.size(); ++k) {
        const DeepImage& part = parts[k];
        if (part.width != w || part.height != h || part.raysPerPixel != perPixel ||
            part.counts.size() != rays)
            throw UsageError("the parts of a frame must be of the same frame (" +
                             std::to_string(part.width) + "x" + std::to_string(part.height) +
                             " against " + std::to_string(w) + "x" + std::to_string(h) + ")");
        std::vector<size_t>& first = firsts[k];
        first.resize(rays + 1);
        size_t at = 0;
        for (size_t r = 0; r < rays; ++r) {
            first[r] = at;
            at += part.counts[r];
        }
        first[rays] = at;
        if (at != part.hits.size()) throw UsageError("a deep image's counts do not add up to its hits");
        for (const DeepHit& d : part.hits)
            if (d.entry >= entries.size() || !std::isfinite(d.t) || d.sample < 0)
                throw UsageError("a deep image holds a hit of an entry it was not given, or at no "
                                 "finite distance");
        const RenderStats& s = part.stats;
        stats.addCounters(s);
        stats.prepareSeconds = std::max(stats.prepareSeconds, s.prepareSeconds);
        slowest = std::max(slowest, s.traceSeconds);
    }
    stats.rays = int64_t(rays);

    RenderImage img = blankImage(w, h);
    const glm::dvec3 background = decodeSrgb(scene.image.background);
    const auto compositeRows = [&](int y0, int y1) {
        PixelComposite pixel;
        std::vector<Hit> hits;
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t p = size_t(y) * size_t(w) + size_t(x);
                pixel.clear();
                for (int s = 0; s < perPixel; ++s) {
                    const size_t ray = p * size_t(perPixel) + size_t(s);
                    hits.clear();
                    for (size_t k = 0; k < parts.size(); ++k)
                        for (size_t i = firsts[k][ray]; i < firsts[k][ray + 1]; ++i) {
                            const DeepHit& d = parts[k].hits[i];
                            Hit hit;
                            hit.t = d.t;
                            hit.sample = d.sample;
                            hit.entry = &entries[d.entry];
                            hit.cutFace = d.cutFace != 0;
                            hit.normal = {d.normal[0], d.normal[1], d.normal[2]};
                            hit.colour = {d.colour[0], d.colour[1], d.colour[2]};
                            hits.push_back(hit);
                        }
                    // Each entry's first hit along the whole ray: its lowest sample.
                    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
                        return a.entry < b.entry || (a.entry == b.entry && a.sample < b.sample);
                    });
                    hits.erase(std::unique(hits.begin(), hits.end(),
                                           [](const Hit& a, const Hit& b) { return a.entry == b.entry; }),
                               hits.end());
                    keepVisible(hits);
                    pixel.addRay(hits, background);
                }
                pixel.write(img, p);
            }
    };
    forRows(h, threaded, compositeRows);
    stats.traceSeconds =
        slowest + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return RenderResult{std::move(img), stats, Camera(scene.camera, entriesBounds(entries), w, h)};
}

namespace {

constexpr uint64_t kDeepMagic = 0x31504545445f4143ull;  // "CA_DEEP1"

/// A ray with hits, as packed: most rays of a part meet nothing there.
struct RayCount {
    uint64_t ray = 0;
    uint32_t count = 0, unused = 0;
};

}  // namespace

std::string packDeepImage(const DeepImage& image) {
    std::vector<RayCount> rays;
    for (size_t r = 0; r < image.counts.size(); ++r)
        if (image.counts[r]) rays.push_back({uint64_t(r), image.counts[r], 0u});
    BytePacker out;
    out.put(kDeepMagic);
    out.put(int32_t(image.width));
    out.put(int32_t(image.height));
    out.put(int32_t(image.raysPerPixel));
    out.put(uint64_t(image.counts.size()));
    out.put(rays);
    out.put(image.hits);
    out.put(image.stats);
    return out.take();
}

DeepImage unpackDeepImage(const std::string& bytes) {
    ByteUnpacker in(bytes);
    if (in.get<uint64_t>() != kDeepMagic) throw UsageError("these bytes are not a deep image");
    DeepImage image;
    image.width = in.get<int32_t>();
    image.height = in.get<int32_t>();
    image.raysPerPixel = in.get<int32_t>();
    const auto rays = in.get<uint64_t>();
    // The frame sizes a scene allows (ray_caster.cpp validateQuality), before any allocation.
    if (image.width < 1 || image.height < 1 || image.width > 16384 || image.height > 16384 ||
        image.raysPerPixel < 1 || image.raysPerPixel > 64 ||
        rays != uint64_t(image.width) * uint64_t(image.height) * uint64_t(image.raysPerPixel))
        throw UsageError("a deep image's size does not match its rays");
    image.counts.assign(rays, 0u);
    uint64_t total = 0;
    for (const RayCount& rc : in.getVector<RayCount>()) {
        if (rc.ray >= rays) throw UsageError("a deep image names a ray outside its frame");
        image.counts[rc.ray] = rc.count;
        total += rc.count;
    }
    image.hits = in.getVector<DeepHit>();
    if (total != image.hits.size()) throw UsageError("a deep image's counts do not add up to its hits");
    image.stats = in.get<RenderStats>();
    if (!in.done()) throw UsageError("a deep image has trailing bytes");
    return image;
}

}  // namespace cryoatlas::render
