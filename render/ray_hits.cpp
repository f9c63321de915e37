#include "render/ray_hits.h"

#include <algorithm>

namespace cryoatlas::render {

void keepVisible(std::vector<Hit>& hits) {
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
        // Ties: the id, then the entry's place in the entries (ids are unique where the app
        // makes them; the place keeps the order total for any caller).
        return a.t < b.t || (a.t == b.t && (a.entry->id < b.entry->id ||
                                            (a.entry->id == b.entry->id && a.entry < b.entry)));
    });
    for (size_t i = 0; i < hits.size(); ++i)
        if (hits[i].entry->style.opacity >= 1.0) {
            hits.resize(i + 1);
            break;
        }
}

void PixelComposite::clear() {
    mSum = glm::dvec3(0.0);
    mRays = 0;
    mFronts.clear();
}

void PixelComposite::addRay(const std::vector<Hit>& visible, const glm::dvec3& background) {
    glm::dvec3 c(0.0);
    double transmitted = 1.0;
    for (const Hit& hit : visible) {
        const double a = hit.entry->style.opacity;
        c += transmitted * a * hit.colour;
        transmitted *= 1.0 - a;
    }
    mSum += c + transmitted * background;
    ++mRays;
    if (!visible.empty()) mFronts.push_back(visible.front());
}

void PixelComposite::write(RenderImage& img, size_t p) const {
    const glm::dvec3 colour = mSum / double(mRays);
    for (int c = 0; c < 3; ++c) img.rgb[3 * p + c] = float(std::clamp(colour[c], 0.0, 1.0));
    img.depth[p] = 0.0f;
    img.id[p] = 0u;
    img.cutFace[p] = 0u;
    for (int c = 0; c < 3; ++c) img.normal[3 * p + c] = 0.0f;
    if (mFronts.empty()) return;
    int bestId = 0, bestCount = 0;
    for (const Hit& f : mFronts) {
        int count = 0;
        for (const Hit& g : mFronts) count += g.entry->id == f.entry->id;
        if (count > bestCount || (count == bestCount && f.entry->id < bestId)) {
            bestCount = count;
            bestId = f.entry->id;
        }
    }
    double depth = 0.0;
    glm::dvec3 normal(0.0);
    int cuts = 0;
    for (const Hit& f : mFronts)
        if (f.entry->id == bestId) {
            depth += f.t;
            normal += f.normal;
            cuts += f.cutFace;
        }
    img.id[p] = uint32_t(bestId);
    img.depth[p] = float(depth / bestCount);
    const double len = glm::length(normal);
    if (len > 0.0)
        for (int c = 0; c < 3; ++c) img.normal[3 * p + c] = float(normal[c] / len);
    img.cutFace[p] = uint8_t(2 * cuts > bestCount);
}

}  // namespace cryoatlas::render
