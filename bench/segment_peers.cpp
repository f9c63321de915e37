// Segment operations beside their ITK 5.2 peers on the same mask, with 1 and 2 threads:
//   - fill holes: fillHoles (background 6) | itk::BinaryFillholeImageFilter (FullyConnected off);
//   - binary median r = 1: medianMask {1, 1, 1} | itk::BinaryMedianImageFilter radius 1;
//   - ball dilation r = 3: dilateMask, ball of 3.5 voxels | itk::BinaryDilateImageFilter with a
//     BinaryBallStructuringElement of radius 3;
//   - components, 6-connectivity: labelComponentRuns and labelComponents |
//     itk::ConnectedComponentImageFilter (FullyConnected off).
// ITK's ball of radius r is the ellipsoid of axes 2 r + 1 sampled at voxel centres, our ball of
// radius r + 0.5 (tests/itk/segment_itk_test.cpp asserts the equality on small masks). The mask
// is the realistic one of the other segment benchmarks: a thresholded two-octave smooth
// value-noise field on 512^3, about 30% foreground in organ-like blobs (bench_masks.h). ITK runs
// on an itk::Image<uint8_t, 3> of 0/1 (its native input); the conversion is timed and printed
// separately. Ours is limited with ThreadLimit, ITK with
// MultiThreaderBase::SetGlobalDefaultNumberOfThreads and SetNumberOfWorkUnits on every filter.
// Each result is checked once against ITK's (masks bit for bit, labellings as partitions).
// Medians of R runs for ours (default 5) and P for ITK (default 3: ITK is slow).
//   bench_segment_peers [--size N] [--runs R] [--peer-runs P]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <itkBinaryBallStructuringElement.h>
#include <itkBinaryDilateImageFilter.h>
#include <itkBinaryFillholeImageFilter.h>
#include <itkBinaryMedianImageFilter.h>
#include <itkMultiThreaderBase.h>

#include "atlas/core/parallel.h"
#include "bench_masks.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "itk_peer.h"
#include "segment/components.h"
#include "segment/fill_holes.h"
#include "segment/morphology.h"
#include "segment/smoothing.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using namespace cryoatlas::bench;

using Ball = itk::BinaryBallStructuringElement<uint8_t, 3>;

double seconds(const std::chrono::steady_clock::time_point& a) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// Median wall time of `runs` calls of fn; `release` runs before each, untimed (it frees the
// previous result, so no run pays for freeing the one before).
double timeMedian(
    int runs, const std::function<void()>& fn, const std::function<void()>& release = [] {}) {
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
        release();
        const auto a = std::chrono::steady_clock::now();
        fn();
        t.push_back(seconds(a));
    }
    return median(t);
}

Mask fromItk(const ItkMask* image, const Dims& dims) {
    Mask m(dims);
    const uint8_t* p = image->GetBufferPointer();
    const int64_t nx = dims[0], ny = dims[1];
    parallelFor(0, dims[2], 1, [&](int64_t z) {
        for (int64_t y = 0; y < ny; ++y) {
            uint64_t* row = m.row(y, z);
            const uint8_t* src = p + nx * (y + ny * z);
            for (int64_t x = 0; x < nx; ++x)
                if (src[x] == 1) row[x >> 6] |= uint64_t(1) << (x & 63);
        }
    });
    return m;
}

struct Row {
    std::string name;
    double ours = 0, theirs = 0, goal = 0;
    bool agree = true;
};

void print(int threads, const Row& r) {
    const double ratio = r.theirs / r.ours;
    std::printf(
        "  %d thr  %-34s ours %9.1f ms | itk %9.1f ms | ratio %7.1fx (goal >= %2.0fx %s)"
        " | agree %s\n",
        threads, r.name.c_str(), 1e3 * r.ours, 1e3 * r.theirs, ratio, r.goal,
        ratio >= r.goal ? "met" : "NOT MET", r.agree ? "yes" : "NO");
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[--size N] [--runs R] [--peer-runs P]");
    const int64_t n = args.integer("--size", 512, 16, 4096);
    const int runs = int(args.integer("--runs", 5, 1, 1000));
    const int peerRuns = int(args.integer("--peer-runs", 3, 1, 1000));
    args.finish();
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
    const auto t0 = std::chrono::steady_clock::now();
    const Mask mask = blobMask(n, 0.30, 0, 1);
    const Dims dims = mask.dims();
    const int64_t voxels = voxelCount(dims);
    std::printf(
        "segment operations vs ITK 5.2 on a %lld^3 smooth-noise blob mask: %.1f%% foreground "
        "(made in %.2f s); medians of %d runs (ITK: %d)\n",
        (long long)n, 100.0 * double(mask.count()) / double(voxels), seconds(t0), runs, peerRuns);
    ItkMask::Pointer image;
    const double tConvert = timeMedian(
        runs, [&] { image = toItk(mask); }, [&] { image = nullptr; });
    std::printf(
        "  dense mask -> itk::Image<uint8_t> conversion: %.1f ms (not in the ITK figures)\n",
        1e3 * tConvert);

    bool allAgree = true;
    for (int threads : {1, 2}) {
        ThreadLimit limit(threads);
        itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
        auto units = [&](auto& filter) { filter->SetNumberOfWorkUnits(threads); };
        std::printf("\n%d thread(s) (ours: %d, ITK default: %d)\n", threads, ThreadLimit::current(),
                    itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads());
        const bool check = threads == 1;  // results do not depend on threads: check once

        {  // Fill holes.
            Row r{"fill holes, 6-conn background", 0, 0, 10};
            Mask ours;
            r.ours = timeMedian(
                runs, [&] { ours = fillHoles(mask, Connectivity::Face6); }, [&] { ours = Mask(); });
            using Filter = itk::BinaryFillholeImageFilter<ItkMask>;
            Filter::Pointer last;
            r.theirs = timeMedian(
                peerRuns,
                [&] {
                    auto f = Filter::New();
                    units(f);
                    f->SetForegroundValue(1);
                    f->SetFullyConnected(false);
                    f->SetInput(image);
                    f->Update();
                    last = f;
                },
                [&] { last = nullptr; });
            if (check) r.agree = fromItk(last->GetOutput(), dims).sameBits(ours);
            allAgree = allAgree && r.agree;
            print(threads, r);
        }
        {  // Binary median, radius 1.
            Row r{"binary median r=1", 0, 0, 10};
            Mask ours;
            r.ours = timeMedian(
                runs,
                [&] {
                    ours = medianMask(mask, {1, 1, 1});
                },
                [&] { ours = Mask(); });
            using Filter = itk::BinaryMedianImageFilter<ItkMask, ItkMask>;
            Filter::Pointer last;
            r.theirs = timeMedian(
                peerRuns,
                [&] {
                    auto f = Filter::New();
                    units(f);
                    Filter::InputSizeType radius;
                    radius.Fill(1);
                    f->SetRadius(radius);
                    f->SetForegroundValue(1);
                    f->SetBackgroundValue(0);
                    f->SetInput(image);
                    f->Update();
                    last = f;
                },
                [&] { last = nullptr; });
            if (check) r.agree = fromItk(last->GetOutput(), dims).sameBits(ours);
            allAgree = allAgree && r.agree;
            print(threads, r);
        }
        {  // Ball dilation, ITK radius 3 = our ball of radius 3.5 voxels.
            Row r{"ball dilate r=3 (ours ball 3.5 vox)", 0, 0, 20};
            Mask ours;
            const StructuringElement ball = StructuringElement::ball(3.5);
            r.ours = timeMedian(
                runs, [&] { ours = dilateMask(mask, ball); }, [&] { ours = Mask(); });
            using Filter = itk::BinaryDilateImageFilter<ItkMask, ItkMask, Ball>;
            Ball kernel;
            kernel.SetRadius(3);
            kernel.CreateStructuringElement();
            Filter::Pointer last;
            r.theirs = timeMedian(
                peerRuns,
                [&] {
                    auto f = Filter::New();
                    units(f);
                    f->SetKernel(kernel);
                    f->SetForegroundValue(1);
                    f->SetBackgroundValue(0);
                    f->SetInput(image);
                    f->Update();
                    last = f;
                },
                [&] { last = nullptr; });
            if (check) r.agree = fromItk(last->GetOutput(), dims).sameBits(ours);
            allAgree = allAgree && r.agree;
            print(threads, r);
        }
        {  // Connected components, 6-connectivity, as a partition.
            ItkComponents::Pointer last;
            const double theirs = timeMedian(
                peerRuns, [&] { last = itkComponents(image, false, threads); },
                [&] { last = nullptr; });
            Row runsRow{"components 6-conn, runs", 0, theirs, 10};
            Row labelsRow{"components 6-conn, dense labels", 0, theirs, 10};
            runsRow.ours = timeMedian(runs, [&] {
                const ComponentRuns t = labelComponentRuns(mask, Connectivity::Face6);
            });
            ComponentLabels labels;
            labelsRow.ours = timeMedian(
                runs, [&] { labels = labelComponents(mask, Connectivity::Face6); },
                [&] { labels = ComponentLabels(); });
            // The floor under the dense labelling: a zero-filled uint32 volume (Volume's
            // constructor fills it on one thread, first touch of every page included).
            const double tAlloc = timeMedian(runs, [&] { const Volume<uint32_t> v(dims, 0); });
            if (check) {
                labelsRow.agree = samePartition(labels.labels.data(),
                                                last->GetOutput()->GetBufferPointer(), voxels) &&
                                  int64_t(last->GetObjectCount()) == labels.count;
                // labelComponents writes out the runs' labels, so the runs agree with it.
                runsRow.agree = labelsRow.agree &&
                                labelComponentRuns(mask, Connectivity::Face6).count == labels.count;
            }
            allAgree = allAgree && runsRow.agree && labelsRow.agree;
            print(threads, runsRow);
            print(threads, labelsRow);
            std::printf(
                "        (%lld components; a zero-filled uint32 %s volume alone: %.1f ms,"
                " allocation, fill and free)\n",
                (long long)labels.count, formatDims(dims).c_str(), 1e3 * tAlloc);
        }
    }
    std::printf("\nresults %s ITK's\n", allAgree ? "all agree with" : "DIFFER from");
    return allAgree ? 0 : 1;
}
