// The fit scatter plot: image size, kept and rejected samples where they belong, and the
// outline of each panel at the exact shadow of the ellipsoid.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "segment/mask_test_support.h"
#include "segment/fit_plot.h"

namespace cryoatlas::segment {
namespace {

bool near(const Volume<Rgb8>& img, glm::ivec2 p, const Rgb8& colour, int radius) {
    for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
            const int x = p.x + dx, y = p.y + dy;
            if (x >= 0 && y >= 0 && x < img.dim(0) && y < img.dim(1) && img(x, y, 0) == colour)
                return true;
        }
    return false;
}

TEST(FitPlot, ProjectionIsTheShadowOfTheEllipsoid) {
    // The support function of a projection equals the 3-D support function in that direction:
    // h(n) = s sqrt(n^T Sigma n).
    const Ellipsoid e({120, 90, 60}, rotation(0.4, -0.7, 1.2), {900, 100, 16}, 2.0);
    const glm::dmat3 sigma = e.covariance();
    for (int panel = 0; panel < 3; ++panel) {
        const glm::ivec2 ch = fitPlotChannels(panel);
        const Ellipse2 p = projectEllipsoid(e, ch.x, ch.y);
        EXPECT_EQ(p.centre, glm::dvec2(e.centre()[ch.x], e.centre()[ch.y]));
        for (double t = 0; t < 6.3; t += 0.1) {
            const glm::dvec2 n2(std::cos(t), std::sin(t));
            glm::dvec3 n3(0.0);
            n3[ch.x] = n2.x;
            n3[ch.y] = n2.y;
            const double h3 = e.scale() * std::sqrt(glm::dot(n3, sigma * n3));
            const double h2 = std::sqrt(glm::dot(n2, p.shape * n2));
            EXPECT_NEAR(h2, h3, 1e-9 * h3);
        }
    }
    EXPECT_THROW(projectEllipsoid(e, 1, 1), UsageError);
    EXPECT_THROW(projectEllipsoid(e, 0, 3), UsageError);
}

TEST(FitPlot, DrawsSamplesAndOutline) {
    std::vector<Rgb8> samples;
    for (int i = -3; i <= 3; ++i)
        for (int j = -3; j <= 3; ++j)
            samples.push_back(Rgb8{uint8_t(100 + 4 * i), uint8_t(140 + 4 * j), uint8_t(60 + i)});
    samples.push_back(Rgb8{230, 20, 200});  // an outlier
    const EllipsoidFit fit = fitEllipsoid(samples, 2.5);
    ASSERT_FALSE(fit.kept.back());
    FitPlotOptions o;
    const Volume<Rgb8> img = plotFit(samples, fit, o);
    EXPECT_EQ(img.dims(), (Dims{3 * (256 + 40), 256 + 40, 1}));
    for (int panel = 0; panel < 3; ++panel) {
        const glm::ivec2 ch = fitPlotChannels(panel);
        auto value = [&](const Rgb8& c, int k) {
            return double(k == 0 ? c.r : k == 1 ? c.g : c.b);
        };
        const Rgb8& out = samples.back();
        EXPECT_EQ(img(fitPlotPixel(o, panel, value(out, ch.x), value(out, ch.y)).x,
                      fitPlotPixel(o, panel, value(out, ch.x), value(out, ch.y)).y, 0),
                  o.rejectedColour);
        // A corner sample of the grid (kept, away from the centre cross).
        const Rgb8& k = samples[0];
        EXPECT_TRUE(
            near(img, fitPlotPixel(o, panel, value(k, ch.x), value(k, ch.y)), o.keptColour, 1));
        // The outline crosses the extreme points c +- sqrt(shape_xx) along x.
        const Ellipse2 p = projectEllipsoid(fit.ellipsoid, ch.x, ch.y);
        const double hx = std::sqrt(p.shape[0][0]);
        // The extreme point in x sits at y = c_y + shape_xy / sqrt(shape_xx).
        const double yx = p.centre.y + p.shape[0][1] / hx;
        EXPECT_TRUE(near(img, fitPlotPixel(o, panel, p.centre.x + hx, yx), o.outlineColour, 1))
            << panel;
        EXPECT_TRUE(near(img, fitPlotPixel(o, panel, p.centre.x - hx, 2 * p.centre.y - yx),
                         o.outlineColour, 1));
        // Nothing of the outline far outside it.
        EXPECT_FALSE(
            near(img, fitPlotPixel(o, panel, p.centre.x + hx + 8, yx), o.outlineColour, 1));
    }
    // The gradient bar under panel 0's x axis runs from black to full red.
    const glm::ivec2 p255 = fitPlotPixel(o, 0, 255, 0);
    EXPECT_EQ(img(p255.x, p255.y + 4, 0), (Rgb8{255, 0, 0}));
}

TEST(FitPlot, EllipsoidPastThePlotIsClipped) {
    std::vector<Rgb8> corners;
    for (int i = 0; i < 8; ++i)
        corners.push_back(
            Rgb8{uint8_t(i & 1 ? 255 : 0), uint8_t(i & 2 ? 255 : 0), uint8_t(i & 4 ? 255 : 0)});
    const EllipsoidFit fit = fitEllipsoid(corners, 3.0);
    FitPlotOptions o;
    o.panelSize = 100;
    o.margin = 12;
    const Volume<Rgb8> img = plotFit(corners, fit, o);
    // Outside the plot areas only the surround, frames, bars and ticks: no outline pixels.
    for (int64_t y = 0; y < img.dim(1); ++y)
        for (int64_t x = 0; x < img.dim(0); ++x) {
            const int px = int(x % (o.panelSize + 2 * o.margin));
            const bool inArea = px >= o.margin && px < o.margin + o.panelSize && y >= o.margin &&
                                y < o.margin + o.panelSize;
            if (!inArea) {
                ASSERT_FALSE(img(x, y, 0) == o.keptColour) << x << "," << y;
            }
        }
}

TEST(FitPlot, RejectsMismatchedInput) {
    const std::vector<Rgb8> s{{1, 2, 3}, {5, 6, 7}};
    const EllipsoidFit fit = fitEllipsoid(s, 3.0);
    EXPECT_THROW(plotFit({{1, 2, 3}}, fit), UsageError);
    FitPlotOptions o;
    o.panelSize = 10;
    EXPECT_THROW(plotFit(s, fit, o), UsageError);
}

}  // namespace
}  // namespace cryoatlas::segment
