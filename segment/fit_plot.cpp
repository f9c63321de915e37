// The fit scatter plot; see fit_plot.h.
#include "segment/fit_plot.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

namespace {

class Canvas {
public:
    explicit Canvas(Volume<Rgb8>& image) : mImage(image) {}
    void set(int x, int y, const Rgb8& c) {
        if (x >= 0 && y >= 0 && x < mImage.dim(0) && y < mImage.dim(1)) mImage(x, y, 0) = c;
    }
    // Only inside the clip rectangle [x0, x1] x [y0, y1].
    void setClipped(int x, int y, const Rgb8& c, const glm::ivec4& clip) {
        if (x >= clip[0] && x <= clip[2] && y >= clip[1] && y <= clip[3]) set(x, y, c);
    }
    void fill(int x0, int y0, int x1, int y1, const Rgb8& c) {
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) set(x, y, c);
    }

private:
    Volume<Rgb8>& mImage;
};

void checkOptions(const FitPlotOptions& o) {
    if (o.panelSize < 64 || o.panelSize > 2048)
        throw UsageError("fit plot: panelSize must be in [64, 2048] pixels, got " +
                         std::to_string(o.panelSize));
    if (o.margin < 12 || o.margin > 200)
        throw UsageError("fit plot: margin must be in [12, 200] pixels, got " +
                         std::to_string(o.margin));
    if (o.pointRadius < 0 || o.pointRadius > 8)
        throw UsageError("fit plot: pointRadius must be in [0, 8] pixels, got " +
                         std::to_string(o.pointRadius));
}

double channel(const Rgb8& c, int ch) { return ch == 0 ? c.r : ch == 1 ? c.g : c.b; }

Rgb8 channelColour(int ch, int level) {
    const uint8_t v = uint8_t(std::clamp(level, 0, 255));
    return ch == 0 ? Rgb8{v, 0, 0} : ch == 1 ? Rgb8{0, v, 0} : Rgb8{0, 0, v};
}

}  // namespace

Ellipse2 projectEllipsoid(const Ellipsoid& e, int a, int b) {
    if (a < 0 || a > 2 || b < 0 || b > 2 || a == b)
        throw UsageError(
            "projectEllipsoid: channels must be two different values in {0, 1, 2}, "
            "got " +
            std::to_string(a) + " and " + std::to_string(b));
    const glm::dmat3 sigma = e.covariance();
    const double s2 = e.scale() * e.scale();
    Ellipse2 out;
    out.centre = {e.centre()[a], e.centre()[b]};
    // glm is column-major: sigma[col][row]; the matrix is symmetric anyway.
    out.shape = glm::dmat2(sigma[a][a] * s2, sigma[a][b] * s2, sigma[b][a] * s2, sigma[b][b] * s2);
    return out;
}

glm::ivec2 fitPlotChannels(int panel) {
    switch (panel) {
        case 0:
            return {0, 1};
        case 1:
            return {0, 2};
        case 2:
            return {1, 2};
    }
    throw UsageError("fit plot: panel must be 0, 1 or 2, got " + std::to_string(panel));
}

glm::ivec2 fitPlotPixel(const FitPlotOptions& o, int panel, double xValue, double yValue) {
    const double k = double(o.panelSize - 1) / 255.0;
    const int left = panel * (o.panelSize + 2 * o.margin) + o.margin;
    const int top = o.margin;
    return {left + int(std::lround(xValue * k)),
            top + (o.panelSize - 1) - int(std::lround(yValue * k))};
}

Volume<Rgb8> plotFit(const std::vector<Rgb8>& samples, const EllipsoidFit& fit,
                     const FitPlotOptions& o) {
    checkOptions(o);
    if (samples.size() != fit.kept.size())
        throw UsageError("fit plot: " + std::to_string(samples.size()) +
                         " samples but the fit has " + std::to_string(fit.kept.size()) +
                         " kept flags; pass the samples the fit was made from");
    const int panelW = o.panelSize + 2 * o.margin;
    Volume<Rgb8> image({int64_t(3 * panelW), int64_t(panelW), 1}, o.surround);
    Canvas canvas(image);
    const Rgb8 frame{120, 120, 120}, tick{60, 60, 60};

    for (int panel = 0; panel < 3; ++panel) {
        const glm::ivec2 ch = fitPlotChannels(panel);
        const glm::ivec2 p00 = fitPlotPixel(o, panel, 0, 0), p11 = fitPlotPixel(o, panel, 255, 255);
        const glm::ivec4 clip{p00.x, p11.y, p11.x, p00.y};  // x0, y0 (top), x1, y1 (bottom)
        canvas.fill(clip[0] - 1, clip[1] - 1, clip[2] + 1, clip[3] + 1, frame);
        canvas.fill(clip[0], clip[1], clip[2], clip[3], o.background);
        // Gradient bars: under the x axis (x channel), left of the y axis (y channel).
        for (int v = 0; v <= 255; ++v) {
            const glm::ivec2 px = fitPlotPixel(o, panel, v, 0), py = fitPlotPixel(o, panel, 0, v);
            const glm::ivec2 px1 = fitPlotPixel(o, panel, std::min(v + 1, 255), 0);
            const glm::ivec2 py1 = fitPlotPixel(o, panel, 0, std::min(v + 1, 255));
            for (int x = px.x; x <= std::max(px.x, px1.x - 1); ++x)
                for (int y = clip[3] + 3; y <= clip[3] + 6; ++y)
                    canvas.set(x, y, channelColour(ch.x, v));
            for (int y = std::min(py.y, py1.y + 1); y <= py.y; ++y)
                for (int x = clip[0] - 6; x <= clip[0] - 3; ++x)
                    canvas.set(x, y, channelColour(ch.y, v));
        }
        // Ticks every 32 levels (and at 255), longer at 0, 128 and 255.
        for (int v = 0; v <= 256; v += 32) {
            const int level = std::min(v, 255);
            const int len = (level == 0 || level == 128 || level == 255) ? 6 : 3;
            const glm::ivec2 px = fitPlotPixel(o, panel, level, 0),
                             py = fitPlotPixel(o, panel, 0, level);
            for (int d = 0; d < len; ++d) {
                canvas.set(px.x, clip[3] + 8 + d, tick);
                canvas.set(clip[0] - 8 - d, py.y, tick);
            }
        }
        // Samples: kept first, rejected on top (they are fewer and matter more).
        for (int pass = 0; pass < 2; ++pass) {
            const bool wantKept = pass == 0;
            const Rgb8 colour = wantKept ? o.keptColour : o.rejectedColour;
            for (size_t i = 0; i < samples.size(); ++i) {
                if (bool(fit.kept[i]) != wantKept) continue;
                const glm::ivec2 p =
                    fitPlotPixel(o, panel, channel(samples[i], ch.x), channel(samples[i], ch.y));
                for (int dy = -o.pointRadius; dy <= o.pointRadius; ++dy)
                    for (int dx = -o.pointRadius; dx <= o.pointRadius; ++dx)
                        canvas.setClipped(p.x + dx, p.y + dy, colour, clip);
            }
        }
        // The outline: c + L (cos t, sin t), L the Cholesky factor of the shape.
        const Ellipse2 e = projectEllipsoid(fit.ellipsoid, ch.x, ch.y);
        const double a = e.shape[0][0], b = e.shape[0][1], c = e.shape[1][1];
        const double l00 = std::sqrt(std::max(a, 0.0));
        const double l10 = l00 > 0 ? b / l00 : 0.0;
        const double l11 = std::sqrt(std::max(c - l10 * l10, 0.0));
        const int steps = 4096;
        glm::dvec2 prev{};
        for (int i = 0; i <= steps; ++i) {
            const double t = 2.0 * std::numbers::pi * i / steps;
            const glm::dvec2 v{e.centre.x + l00 * std::cos(t),
                               e.centre.y + l10 * std::cos(t) + l11 * std::sin(t)};
            const double k = double(o.panelSize - 1) / 255.0;
            const glm::dvec2 px{clip[0] + v.x * k, clip[3] - v.y * k};
            if (i > 0) {
                const int n =
                    int(std::ceil(std::max(std::fabs(px.x - prev.x), std::fabs(px.y - prev.y))));
                for (int j = 0; j <= n && n < 100000; ++j) {
                    const double u = n ? double(j) / n : 0.0;
                    canvas.setClipped(int(std::lround(prev.x + (px.x - prev.x) * u)),
                                      int(std::lround(prev.y + (px.y - prev.y) * u)),
                                      o.outlineColour, clip);
                }
            }
            prev = px;
        }
        // The centre m: a small cross.
        const glm::ivec2 m =
            fitPlotPixel(o, panel, fit.ellipsoid.centre()[ch.x], fit.ellipsoid.centre()[ch.y]);
        for (int d = -4; d <= 4; ++d) {
            canvas.setClipped(m.x + d, m.y, o.outlineColour, clip);
            canvas.setClipped(m.x, m.y + d, o.outlineColour, clip);
        }
    }
    return image;
}

}  // namespace cryoatlas::segment
