// Tissue colour constants of the phantom.
//
// Measured tissues: mean and sample covariance (n - 1) of every pixel in rectangles of the Visible
// Human Female cryosection ../shared/data/vhf-slice/avf1432a.png (2048x1216 RGB, thorax at heart
// level). Rectangles are x, y (top-left pixel, y down), width x height, chosen by eye:
//   gel         blue embedding gel right of the right arm 1680,630 100x120; below the left arm
//               400,710 60x80 (16800 px)
//   fat         subcutaneous fat of the right chest wall 1500,560 80x120; anterior abdominal wall
//               1200,750 100x60; lateral fat of the left arm 295,320 35x90 (18750 px; the arm is
//               darker, so the spread includes real illumination falloff)
//   muscle      right arm 1640,385 60x50; left arm 450,410 60x60 and 360,310 40x40 (8200 px)
//   blood       clotted blood in the right heart chamber 1015,490 85x90 (7650 px)
//   myocardium  left ventricular wall 1165,510 75x65 (4875 px)
//   bone        cortical rings of both humeri 1687,350 8x28; 1702,386 22x7; 412,360 11x25;
//               428,392 30x8; 453,355 9x30 (1163 px)
//   marrow      red cancellous bone of the vertebral body 1030,317 20x33 (660 px)
// They were computed once, outside the repository, with a throwaway OpenImageIO program; the
// image is not needed (or copied) here.
//
// Derived tissues (no clean sample in that slice) are blends: mean = sum w_i mean_i and
// covariance = sum w_i cov_i of measured tissues, which keeps them positive definite and in the
// colour range of real tissue. CT values are textbook Hounsfield units.
#include "ingest/tissue_colours.h"

#include "atlas/core/error.h"

namespace cryoatlas::ingest {

namespace {

using Mean = std::array<double, 3>;
using Cov = std::array<std::array<double, 3>, 3>;

struct Measured {
    Mean mean;
    Cov cov;
};

constexpr Measured kGel{{34.96, 76.93, 110.92},
                        {{{20.10, 34.22, 23.39}, {34.22, 130.33, 107.65}, {23.39, 107.65, 97.76}}}};
constexpr Measured kFat{
    {189.87, 166.10, 106.64},
    {{{552.66, 607.59, 354.83}, {607.59, 712.79, 435.98}, {354.83, 435.98, 294.25}}}};
constexpr Measured kMuscle{
    {62.03, 37.22, 28.21},
    {{{360.46, 333.05, 232.35}, {333.05, 350.11, 235.60}, {232.35, 235.60, 169.55}}}};
constexpr Measured kBlood{{35.17, 19.13, 13.82},
                          {{{77.51, 28.71, 22.61}, {28.71, 18.07, 14.28}, {22.61, 14.28, 13.35}}}};
constexpr Measured kMyocardium{
    {95.07, 50.14, 37.34},
    {{{467.72, 334.31, 239.90}, {334.31, 255.27, 181.68}, {239.90, 181.68, 132.17}}}};
constexpr Measured kBone{
    {160.60, 146.22, 101.18},
    {{{239.05, 232.02, 157.46}, {232.02, 267.02, 185.65}, {157.46, 185.65, 149.90}}}};
constexpr Measured kMarrow{
    {153.80, 92.20, 67.47},
    {{{426.02, 576.16, 367.78}, {576.16, 958.95, 617.65}, {367.78, 617.65, 422.73}}}};

Measured blend(std::initializer_list<std::pair<double, const Measured*>> parts) {
    Measured out{};
    for (const auto& [w, m] : parts)
        for (int i = 0; i < 3; ++i) {
            out.mean[i] += w * m->mean[i];
            for (int j = 0; j < 3; ++j) out.cov[i][j] += w * m->cov[i][j];
        }
    return out;
}

TissueColour tissue(std::string_view name, const Measured& m, double hu, std::string_view source) {
    return TissueColour{name, m.mean, m.cov, hu, source};
}

std::vector<TissueColour> buildTissues() {
    return {
        tissue("gel", kGel, 10.0, "measured: avf1432a.png embedding gel"),
        tissue("skin", blend({{0.5, &kFat}, {0.5, &kMyocardium}}), 30.0,
               "derived: 0.5 fat + 0.5 myocardium"),
        tissue("fat", kFat, -100.0, "measured: avf1432a.png subcutaneous fat"),
        tissue("muscle", kMuscle, 40.0, "measured: avf1432a.png arm muscle"),
        tissue("blood", kBlood, 45.0, "measured: avf1432a.png heart chamber blood"),
        tissue("myocardium", kMyocardium, 50.0, "measured: avf1432a.png ventricular wall"),
        tissue("bone", kBone, 1200.0, "measured: avf1432a.png cortical bone of the humeri"),
        tissue("marrow", kMarrow, 700.0, "measured: avf1432a.png cancellous vertebral body"),
        tissue("liver", blend({{0.7, &kMyocardium}, {0.3, &kMarrow}}), 55.0,
               "derived: 0.7 myocardium + 0.3 marrow"),
        tissue("kidney_cortex", blend({{0.4, &kMyocardium}, {0.6, &kMarrow}}), 35.0,
               "derived: 0.4 myocardium + 0.6 marrow"),
        tissue("kidney_medulla", blend({{0.5, &kMyocardium}, {0.5, &kBlood}}), 30.0,
               "derived: 0.5 myocardium + 0.5 blood"),
        // The gastric wall is pink-brown muscle and mucosa, not fat-coloured; a mostly fat blend
        // made it indistinguishable from the fat around it.
        tissue("stomach_wall", blend({{0.2, &kFat}, {0.8, &kMarrow}}), 45.0,
               "derived: 0.2 fat + 0.8 marrow"),
        tissue("stomach_contents", blend({{0.5, &kFat}, {0.5, &kGel}}), 15.0,
               "derived: 0.5 fat + 0.5 gel"),
    };
}

}  // namespace

const std::vector<TissueColour>& phantomTissues() {
    static const std::vector<TissueColour> tissues = buildTissues();
    return tissues;
}

int tissueIndex(std::string_view name) {
    const auto& all = phantomTissues();
    for (size_t i = 0; i < all.size(); ++i)
        if (all[i].name == name) return int(i);
    std::string valid;
    for (const auto& t : all) valid += (valid.empty() ? "" : ", ") + std::string(t.name);
    throw InputError("phantom: unknown tissue '" + std::string(name) + "' (valid: " + valid + ")");
}

}  // namespace cryoatlas::ingest
