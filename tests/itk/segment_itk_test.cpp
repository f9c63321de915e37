// Differential tests of the segment operations against ITK 5.2 on random masks of several
// densities and on blob masks (unions of random balls, some hollow), with isotropic and
// anisotropic spacing; every comparison is exact (masks bit for bit, labellings as partitions).
//
// Correspondences, read from the ITK headers and asserted here:
//  - fillHoles(background 6 / 26) == BinaryFillholeImageFilter, FullyConnected off / on: ITK
//    labels the inverted image (itkBinaryFillholeImageFilter.hxx) and keeps the objects with
//    NUMBER_OF_PIXELS_ON_BORDER >= 1 as background, i.e. fills the background components with no
//    voxel on the border; FullyConnected is the connectivity of that background labelling.
//  - medianMask(r) == BinaryMedianImageFilter(radius r): ZeroFluxNeumannBoundaryCondition (the
//    nearest border voxel) and foreground iff count > size / 2 (itkBinaryMedianImageFilter.hxx).
//  - labelComponents(6 / 26) == ConnectedComponentImageFilter, FullyConnected off / on, as
//    partitions (ITK numbers its labels in its own order).
//  - dilate / erode by our ball of radius r + 0.5 voxels == BinaryDilateImageFilter /
//    BinaryErodeImageFilter with BinaryBallStructuringElement radius r. ITK builds the ball
//    (itkFlatStructuringElement.hxx, Ball) as the pixels of a (2r + 1)^3 image whose centres
//    (index + 0.5, the "center inclusion strategy") lie in the ellipsoid of axes 2 r + 1 centred
//    at r + 0.5: offsets d with sum (d[a] / (r[a] + 0.5))^2 <= 1, which is our ball of radius
//    r + 0.5 (no lattice point lies on that sphere, so the inequality's direction and our 1e-9
//    tolerance do not matter). An anisotropic ITK radius (rx, ry, rz) is our mm ball of radius
//    1 mm on a mask with spacing (1 / (rx + 0.5), 1 / (ry + 0.5), 1 / (rz + 0.5)). Borders:
//    ITK's dilation has BoundaryToForeground off (nothing grows in from outside) and its erosion
//    has it on (the border does not erode), the convention of segment/morphology.h.
// ITK's filters work in voxels, so the spacing of the images changes none of the results.
#include <gtest/gtest.h>

#include <itkBinaryBallStructuringElement.h>
#include <itkBinaryDilateImageFilter.h>
#include <itkBinaryErodeImageFilter.h>
#include <itkBinaryFillholeImageFilter.h>
#include <itkBinaryMedianImageFilter.h>
#include <itkConnectedComponentImageFilter.h>

#include "atlas/core/mask.h"
#include "itk/itk_support.h"
#include "segment/components.h"
#include "segment/fill_holes.h"
#include "segment/morphology.h"
#include "segment/smoothing.h"
#include "support/mask_support.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;
using cryoatlas::test::ItkMaskImage;

namespace {

using ItkLabelImage = itk::Image<uint32_t, 3>;
using Ball = itk::BinaryBallStructuringElement<uint8_t, 3>;

Geometry spacingOf(const glm::dvec3& s) {
    Geometry g;
    g.spacing = s;
    return g;
}

// The masks every comparison runs on: random masks of three densities and blob masks, in
// awkward dims, with isotropic and anisotropic spacing.
struct Case {
    std::string name;
    Mask mask;
};

std::vector<Case> cases() {
    std::vector<Case> out;
    const Geometry iso, aniso = spacingOf({0.4, 0.9, 2.5});
    uint64_t seed = 11;
    for (const Dims& d : {Dims{37, 29, 23}, Dims{64, 48, 40}})
        for (double density : {0.3, 0.5, 0.7}) {
            Mask m = test::randomMask(d, density, seed++);
            m.geometry() = density == 0.5 ? aniso : iso;
            out.push_back({"random " + formatDims(d) + " " + std::to_string(density), m});
        }
    out.push_back({"blobs 64^3", test::blobMask({64, 64, 64}, 30, 12, 5, false, iso)});
    out.push_back({"hollow blobs 64^3", test::blobMask({64, 64, 64}, 24, 14, 6, true, aniso)});
    out.push_back({"hollow blobs 70x45x33", test::blobMask({70, 45, 33}, 20, 10, 7, true, iso)});
    return out;
}

template <typename Filter>
typename Filter::OutputImageType::Pointer run(typename Filter::Pointer filter, const Mask& m) {
    const ItkMaskImage::Pointer input = test::toItk(m);
    filter->SetInput(input);
    filter->Update();
    return filter->GetOutput();
}

Mask itkFillholes(const Mask& m, bool fullyConnected) {
    using Filter = itk::BinaryFillholeImageFilter<ItkMaskImage>;
    auto f = Filter::New();
    f->SetForegroundValue(1);
    f->SetFullyConnected(fullyConnected);
    return test::fromItk(run<Filter>(f, m).GetPointer(), m);
}

Mask itkMedian(const Mask& m, const std::array<int64_t, 3>& r) {
    using Filter = itk::BinaryMedianImageFilter<ItkMaskImage, ItkMaskImage>;
    auto f = Filter::New();
    Filter::InputSizeType radius;
    for (unsigned a = 0; a < 3; ++a) radius[a] = itk::SizeValueType(r[a]);
    f->SetRadius(radius);
    f->SetForegroundValue(1);
    f->SetBackgroundValue(0);
    return test::fromItk(run<Filter>(f, m).GetPointer(), m);
}

Ball itkBall(const std::array<int64_t, 3>& r) {
    Ball ball;
    Ball::SizeType radius;
    for (unsigned a = 0; a < 3; ++a) radius[a] = itk::SizeValueType(r[a]);
    ball.SetRadius(radius);
    ball.CreateStructuringElement();
    return ball;
}

Mask itkDilate(const Mask& m, const std::array<int64_t, 3>& r) {
    using Filter = itk::BinaryDilateImageFilter<ItkMaskImage, ItkMaskImage, Ball>;
    auto f = Filter::New();
    f->SetKernel(itkBall(r));
    f->SetForegroundValue(1);
    f->SetBackgroundValue(0);
    return test::fromItk(run<Filter>(f, m).GetPointer(), m);
}

Mask itkErode(const Mask& m, const std::array<int64_t, 3>& r) {
    using Filter = itk::BinaryErodeImageFilter<ItkMaskImage, ItkMaskImage, Ball>;
    auto f = Filter::New();
    f->SetKernel(itkBall(r));
    f->SetForegroundValue(1);
    f->SetBackgroundValue(0);
    return test::fromItk(run<Filter>(f, m).GetPointer(), m);
}

ItkLabelImage::Pointer itkComponents(const Mask& m, bool fullyConnected) {
    using Filter = itk::ConnectedComponentImageFilter<ItkMaskImage, ItkLabelImage>;
    auto f = Filter::New();
    f->SetFullyConnected(fullyConnected);
    return run<Filter>(f, m);
}

// The run labelling written out densely (what labelComponents does, done independently here).
std::vector<uint32_t> denseFromRuns(const ComponentRuns& t) {
    std::vector<uint32_t> out(size_t(voxelCount(t.dims)), 0);
    const int64_t ny = t.dims[1];
    for (int64_t r = 0; r + 1 < int64_t(t.rowStart.size()); ++r) {
        const int64_t base = t.dims[0] * (r % ny + ny * (r / ny));
        for (int64_t i = t.rowStart[size_t(r)]; i < t.rowStart[size_t(r + 1)]; ++i)
            for (uint32_t x = t.runs[size_t(i)].x0; x < t.runs[size_t(i)].x1; ++x)
                out[size_t(base + x)] = t.runs[size_t(i)].label;
    }
    return out;
}

}  // namespace

TEST(ItkSegment, FillHolesMatchesBinaryFillhole) {
    for (const Case& c : cases())
        for (bool fully : {false, true}) {
            const Mask ours = fillHoles(c.mask, fully ? Connectivity::Full26 : Connectivity::Face6);
            const Mask theirs = itkFillholes(c.mask, fully);
            EXPECT_TRUE(ours.sameBits(theirs)) << c.name << " fully connected " << fully;
            EXPECT_GE(ours.count(), c.mask.count());
        }
    // The hollow blobs do have holes to fill (the comparison is not between two copies).
    const Mask hollow = test::blobMask({64, 64, 64}, 24, 14, 6, true);
    EXPECT_GT(fillHoles(hollow).count(), hollow.count() + 1000);
}

TEST(ItkSegment, MedianMatchesBinaryMedian) {
    for (const Case& c : cases())
        for (const std::array<int64_t, 3>& r :
             {std::array<int64_t, 3>{1, 1, 1}, std::array<int64_t, 3>{2, 2, 2},
              std::array<int64_t, 3>{2, 1, 3}, std::array<int64_t, 3>{0, 1, 0}}) {
            const Mask ours = medianMask(c.mask, r);
            EXPECT_TRUE(ours.sameBits(itkMedian(c.mask, r)))
                << c.name << " radius " << r[0] << "," << r[1] << "," << r[2];
        }
}

TEST(ItkSegment, ComponentsMatchConnectedComponentsAsPartitions) {
    for (const Case& c : cases())
        for (bool fully : {false, true}) {
            const Connectivity conn = fully ? Connectivity::Full26 : Connectivity::Face6;
            const ItkLabelImage::Pointer theirs = itkComponents(c.mask, fully);
            const int64_t n = voxelCount(c.mask.dims());
            const ComponentLabels dense = labelComponents(c.mask, conn);
            EXPECT_TRUE(test::samePartition(dense.labels.data(), theirs->GetBufferPointer(), n))
                << c.name << " fully connected " << fully;
            const std::vector<uint32_t> fromRuns = denseFromRuns(labelComponentRuns(c.mask, conn));
            EXPECT_TRUE(test::samePartition(fromRuns.data(), theirs->GetBufferPointer(), n))
                << c.name << " fully connected " << fully << " (runs)";
            uint32_t maxLabel = 0;
            for (int64_t i = 0; i < n; ++i)
                maxLabel = std::max(maxLabel, theirs->GetBufferPointer()[i]);
            EXPECT_EQ(int64_t(maxLabel), dense.count) << c.name;
        }
}

TEST(ItkSegment, BallMorphologyMatchesBinaryBallStructuringElement) {
    for (const Case& c : cases())
        for (int64_t r : {1, 2, 3}) {
            // ITK ball of radius r == our ball of radius r + 0.5 voxels (file comment).
            const StructuringElement ball = StructuringElement::ball(double(r) + 0.5);
            const std::array<int64_t, 3> radius{r, r, r};
            EXPECT_TRUE(dilateMask(c.mask, ball).sameBits(itkDilate(c.mask, radius)))
                << c.name << " dilate r " << r;
            EXPECT_TRUE(erodeMask(c.mask, ball).sameBits(itkErode(c.mask, radius)))
                << c.name << " erode r " << r;
        }
}

TEST(ItkSegment, AnisotropicBallMatchesOurMillimetreBall) {
    // ITK radius (1, 2, 3): semi-axes 1.5, 2.5, 3.5 voxels, i.e. a 1 mm ball at spacing
    // (1 / 1.5, 1 / 2.5, 1 / 3.5) mm.
    const std::array<int64_t, 3> radius{1, 2, 3};
    const Geometry g = spacingOf({1.0 / 1.5, 1.0 / 2.5, 1.0 / 3.5});
    const StructuringElement ball = StructuringElement::ball(1.0, RadiusUnit::Millimetres);
    for (Case c : cases()) {
        c.mask.geometry() = g;
        EXPECT_TRUE(dilateMask(c.mask, ball).sameBits(itkDilate(c.mask, radius))) << c.name;
        EXPECT_TRUE(erodeMask(c.mask, ball).sameBits(itkErode(c.mask, radius))) << c.name;
    }
}
