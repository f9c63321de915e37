// The scatter plot of `cryoatlas fit --plot`: the method's 2-D projection of the sample triples
// along the blue axis (R-G), plus the other two (R-B along green, G-B along red), side by side.
// Kept samples, rejected samples and the fitted ellipsoid's outline are drawn in distinct
// colours, so a curator sees what f does.
//
// The outline of each panel is the exact shadow of the ellipsoid on that plane: projecting
// {x : (x - m)^T Sigma^-1 (x - m) <= s^2} onto channels (a, b) gives the ellipse with centre
// (m_a, m_b) and shape s^2 [Sigma_aa Sigma_ab; Sigma_ab Sigma_bb] (the 2x2 block of Sigma, i.e.
// the inverse of the Schur complement of Sigma^-1), drawn as a closed polyline through
// c + s L (cos t, sin t) with L L^T the 2x2 block. A colour gradient along each axis (black to
// full red, green or blue) stands in for axis labels; ticks mark every 32 levels. The pixels
// are returned as an image; writing the file is the caller's job.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/volume.h"
#include "segment/ellipsoid.h"

namespace cryoatlas::segment {

struct FitPlotOptions {
    int panelSize = 256;  ///< pixels spanning 0..255 on each axis, in [64, 2048]
    int margin = 20;      ///< pixels around each panel (gradient bars and ticks), in [12, 200]
    int pointRadius = 1;  ///< samples are (2r+1)^2 squares, r in [0, 8]
    Rgb8 keptColour{0, 90, 230};
    Rgb8 rejectedColour{240, 60, 0};
    Rgb8 outlineColour{0, 0, 0};
    Rgb8 background{255, 255, 255};
    Rgb8 surround{225, 225, 225};
};

/// A 2-D ellipse {y : (y - centre)^T shape^-1 (y - centre) <= 1}, 8-bit units.
struct Ellipse2 {
    glm::dvec2 centre{0.0};
    glm::dmat2 shape{1.0};
};

/// The shadow of `e` on the plane of channels (a, b), a != b in {0, 1, 2}: centre (m_a, m_b),
/// shape s^2 times the (a, b) block of Sigma. Throws UsageError on bad channels. Pure.
Ellipse2 projectEllipsoid(const Ellipsoid& e, int a, int b);

/// The channels (x axis, y axis) of panel 0, 1, 2: (R, G), (R, B), (G, B).
glm::ivec2 fitPlotChannels(int panel);

/// The pixel (column, row; row 0 at the top) where value (xValue, yValue) of panel `panel` lands.
glm::ivec2 fitPlotPixel(const FitPlotOptions& options, int panel, double xValue, double yValue);

/// The three panels side by side: an image of dims {3 (panelSize + 2 margin), panelSize +
/// 2 margin, 1}. samples must be the samples the fit was made from (same order, same count as
/// fit.kept), else UsageError; so must the options be in range. Single-threaded; about a
/// millisecond per thousand samples.
Volume<Rgb8> plotFit(const std::vector<Rgb8>& samples, const EllipsoidFit& fit,
                     const FitPlotOptions& options = {});

}  // namespace cryoatlas::segment
