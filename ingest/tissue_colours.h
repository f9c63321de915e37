// Tissue colour and CT models of the synthetic phantom. Each tissue has a mean colour and a full
// 3x3 covariance in 8-bit RGB units, so its cloud of colours is an anisotropic, correlated
// ellipsoid like the ones the colour classifier fits (DESIGN.md section 3), plus a CT value in
// Hounsfield units. The seven base tissues (gel, fat, muscle, blood, myocardium, bone, marrow)
// were measured on real Visible Human Female pixels; the others are documented blends of them.
// The numbers are compiled in: the phantom needs no data files at run time.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace cryoatlas::ingest {

struct TissueColour {
    std::string_view name;
    std::array<double, 3> mean{};                       ///< R, G, B in 8-bit units
    std::array<std::array<double, 3>, 3> covariance{};  ///< 8-bit units squared, symmetric PD
    double hu = 0.0;                                    ///< CT value, Hounsfield units
    std::string_view source;                            ///< where the numbers come from
};

/// Every phantom tissue, in a fixed order; index 0 is the blue embedding gel (the background).
/// Thread-safe (built once, immutable).
const std::vector<TissueColour>& phantomTissues();

/// Index of the tissue named `name` in phantomTissues(). Throws InputError naming the valid
/// names when there is none.
int tissueIndex(std::string_view name);

}  // namespace cryoatlas::ingest
