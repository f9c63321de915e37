// The Visible Human Female colour slice walkthrough (vhf-slice/avf1432a.png, thorax at heart
// level): ellipsoids against boxes on real tissue colours. It loads the hand-drawn outlines of
// examples/vhf-slice/ (training outlines on the slice's left arm, left trunk wall, the left heart
// chamber and the gel on the left; test outlines for the same four classes on the right arm, the
// right trunk wall, the left ventricle's cavity and the lower chamber, and the gel on the right),
// fits one ellipsoid per class with the robust fit (f from the training file) and one box per
// class with the same budget (box_classifier.h), classifies every test pixel by the nearest-class
// rule (containment, then the smallest normalised distance; unclassified counts as wrong), and
// prints both confusion matrices, per-class and overall accuracy and the unclassified fraction.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "atlas/core/hash.h"
#include "ingest/slice_stack.h"
#include "segment/box_classifier.h"
#include "segment/ellipsoid.h"
#include "segment/samples.h"
#include "segment/slice_edit.h"
#include "support/figures.h"
#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

// The bars. Each test outline lies inside one tissue, whose mean colour matches its training
// class; what a classifier can get wrong there is the outline's few boundary and septum pixels
// (a few percent) and colours outside its region. So the ellipsoids must classify at least 90%
// of all test pixels and 80% of every class's (measured at f = 3: 96.4% overall, 88.4% for
// muscle, the lowest), leave at most 5% unclassified (2.1%), and do no worse than boxes.
constexpr double kEllipsoidOverallBar = 0.90;
constexpr double kEllipsoidClassBar = 0.80;
constexpr double kEllipsoidUnclassifiedBar = 0.05;

const fs::path kExample = fs::path(CRYOATLAS_SOURCE_DIR) / "examples" / "vhf-slice";

struct LabelledOutlines {
    std::string label;
    std::vector<segment::Outline> outlines;
};

struct PolygonFile {
    std::string sourceHash;
    double f = 0.0;
    std::vector<LabelledOutlines> classes;
};

PolygonFile readPolygons(const fs::path& path) {
    const nlohmann::json j = nlohmann::json::parse(test::readFile(path));
    PolygonFile file;
    file.sourceHash = j.at("source").at("hash").get<std::string>();
    file.f = j.value("f", 0.0);
    for (const auto& c : j.at("classes")) {
        LabelledOutlines lc{c.at("label").get<std::string>(), {}};
        for (const auto& o : c.at("outlines")) {
            segment::Outline outline;
            outline.plane = {2, o.at("z").get<int64_t>()};
            for (const auto& v : o.at("polygon")) outline.polygon.push_back({v.at(0), v.at(1)});
            lc.outlines.push_back(outline);
        }
        file.classes.push_back(lc);
    }
    return file;
}

// Pixel indices (x + width y) inside a set of outlines on slice 0, by the one polygon rule.
std::set<int64_t> pixelsOf(const std::vector<segment::Outline>& outlines, int64_t width,
                           int64_t height) {
    std::set<int64_t> pixels;
    for (const auto& o : outlines)
        for (const auto& s : segment::polygonSpans(o.polygon, width, height))
            for (int64_t x = s.x0; x < s.x1; ++x) pixels.insert(x + width * s.y);
    return pixels;
}

// rows: true class; columns: predicted class, then unclassified.
using Confusion = std::vector<std::vector<int64_t>>;

struct Scores {
    std::vector<double> accuracy;  // per class
    double overall = 0.0;          // pixel-weighted: correct / all test pixels
    double meanClass = 0.0;        // the mean of the per-class accuracies (gel has most pixels)
    double unclassified = 0.0;
};

Scores score(const Confusion& m) {
    Scores s;
    int64_t correct = 0, total = 0, none = 0;
    for (size_t i = 0; i < m.size(); ++i) {
        int64_t row = 0;
        for (int64_t v : m[i]) row += v;
        s.accuracy.push_back(double(m[i][i]) / double(row));
        s.meanClass += s.accuracy.back() / double(m.size());
        correct += m[i][i];
        none += m[i].back();
        total += row;
    }
    s.overall = double(correct) / double(total);
    s.unclassified = double(none) / double(total);
    return s;
}

void printConfusion(const std::string& title, const Confusion& m,
                    const std::vector<std::string>& labels) {
    std::printf("%s (rows: true class; columns: assigned class)\n%-8s", title.c_str(), "");
    for (const auto& l : labels) std::printf("%9s", l.c_str());
    std::printf("%13s\n", "unclassified");
    for (size_t i = 0; i < m.size(); ++i) {
        std::printf("%-8s", labels[i].c_str());
        for (size_t k = 0; k < m[i].size(); ++k)
            std::printf(k + 1 < m[i].size() ? "%9lld" : "%13lld", (long long)m[i][k]);
        std::printf("\n");
    }
}

// Both classifiers fitted from the training outlines with f, and their confusion matrices on the
// test outlines.
struct Evaluation {
    std::vector<std::string> labels;
    std::vector<segment::EllipsoidFit> fits;
    std::vector<segment::ColourBoxFit> boxes;
    std::vector<size_t> trainSamples, testPixels;
    Confusion byEllipsoid, byBox;
};

Evaluation evaluate(const Volume<Rgb8>& rgb, const PolygonFile& train, const PolygonFile& test,
                    double f) {
    Evaluation ev;
    std::vector<segment::Ellipsoid> ellipsoids;
    std::vector<segment::ColourBox> boxes;
    for (const auto& c : train.classes) {
        const std::vector<Rgb8> samples = segment::collectSamples(rgb, c.outlines);
        ev.labels.push_back(c.label);
        ev.trainSamples.push_back(samples.size());
        ev.fits.push_back(segment::fitEllipsoid(samples, f));
        ev.boxes.push_back(segment::fitColourBox(samples, ev.fits.back()));
        ellipsoids.push_back(ev.fits.back().ellipsoid);
        boxes.push_back(ev.boxes.back().box);
    }
    const size_t n = ev.labels.size();
    ev.byEllipsoid.assign(n, std::vector<int64_t>(n + 1, 0));
    ev.byBox = ev.byEllipsoid;
    for (size_t i = 0; i < n; ++i) {
        const std::vector<Rgb8> pixels = segment::collectSamples(rgb, test.classes[i].outlines);
        ev.testPixels.push_back(pixels.size());
        for (const Rgb8& c : pixels) {
            const int e = segment::nearestClass(ellipsoids, c), b = segment::nearestClass(boxes, c);
            ++ev.byEllipsoid[i][e == segment::kUnclassified ? n : size_t(e)];
            ++ev.byBox[i][b == segment::kUnclassified ? n : size_t(b)];
        }
    }
    return ev;
}

TEST(VhfSlice, EllipsoidsBeatBoxesOnRealTissueColours) {
    CRYOATLAS_REQUIRE_REAL_DATA("vhf-slice/avf1432a.png");
    const AnyVolume any = ingest::readSliceStack({dataDir});
    const PolygonFile train = readPolygons(kExample / "train.polygons.json");
    const PolygonFile test = readPolygons(kExample / "test.polygons.json");
    // The outlines were drawn on this image: the source hash `cryoatlas ingest` records.
    ASSERT_EQ(hashVolume(any), train.sourceHash) << "the slice differs from the outlined one";
    ASSERT_EQ(test.sourceHash, train.sourceHash);
    const auto& rgb = std::get<Volume<Rgb8>>(any);
    ASSERT_EQ(rgb.dims(), (Dims{2048, 1216, 1}));
    ASSERT_GT(train.f, 0.0);
    const std::vector<std::string> labels{"fat", "muscle", "blood", "gel"};
    ASSERT_EQ(train.classes.size(), labels.size());
    ASSERT_EQ(test.classes.size(), labels.size());
    for (size_t i = 0; i < labels.size(); ++i) {
        ASSERT_EQ(train.classes[i].label, labels[i]);
        ASSERT_EQ(test.classes[i].label, labels[i]);
    }

    // Test pixels must not be training pixels, nor belong to two classes.
    std::set<int64_t> trainPixels, testPixels;
    for (const auto& c : train.classes)
        for (int64_t p : pixelsOf(c.outlines, rgb.dim(0), rgb.dim(1)))
            ASSERT_TRUE(trainPixels.insert(p).second) << "training outlines overlap at " << p;
    for (const auto& c : test.classes)
        for (int64_t p : pixelsOf(c.outlines, rgb.dim(0), rgb.dim(1))) {
            ASSERT_TRUE(testPixels.insert(p).second) << "test outlines overlap at " << p;
            ASSERT_FALSE(trainPixels.count(p)) << "test pixel " << p << " is a training pixel";
        }

    const Evaluation ev = evaluate(rgb, train, test, train.f);
    nlohmann::json figures;
    figures["f"] = train.f;
    for (size_t i = 0; i < labels.size(); ++i) {
        const segment::EllipsoidFit& fit = ev.fits[i];
        const segment::ColourBoxFit& box = ev.boxes[i];
        const glm::dvec3 m = fit.ellipsoid.centre(), a = fit.ellipsoid.semiAxes();
        std::printf(
            "%-7s %6zu training samples, ellipsoid keeps %d: centre (%.0f %.0f %.0f), "
            "semi-axes %.1f %.1f %.1f; box keeps %lld: r %d-%d g %d-%d b %d-%d\n",
            labels[i].c_str(), ev.trainSamples[i], fit.keptCount, m.x, m.y, m.z, a.x, a.y, a.z,
            (long long)box.keptCount, box.box.lo[0], box.box.hi[0], box.box.lo[1], box.box.hi[1],
            box.box.lo[2], box.box.hi[2]);
        EXPECT_GE(box.keptCount, fit.keptCount);  // the same budget
        figures["train_samples_" + labels[i]] = ev.trainSamples[i];
        figures["test_pixels_" + labels[i]] = ev.testPixels[i];
    }
    const Scores se = score(ev.byEllipsoid), sb = score(ev.byBox);
    printConfusion("ellipsoids", ev.byEllipsoid, labels);
    printConfusion("boxes", ev.byBox, labels);
    std::printf("%-14s %10s %10s\n", "accuracy", "ellipsoid", "box");
    for (size_t i = 0; i < labels.size(); ++i) {
        std::printf("%-14s %10.4f %10.4f\n", labels[i].c_str(), se.accuracy[i], sb.accuracy[i]);
        figures["ellipsoid_accuracy_" + labels[i]] = se.accuracy[i];
        figures["box_accuracy_" + labels[i]] = sb.accuracy[i];
        EXPECT_GE(se.accuracy[i], kEllipsoidClassBar) << labels[i];
    }
    std::printf("%-14s %10.4f %10.4f\n%-14s %10.4f %10.4f\n%-14s %10.4f %10.4f\n", "overall",
                se.overall, sb.overall, "mean of class", se.meanClass, sb.meanClass, "unclassified",
                se.unclassified, sb.unclassified);
    figures["ellipsoid_accuracy_overall"] = se.overall;
    figures["box_accuracy_overall"] = sb.overall;
    figures["ellipsoid_accuracy_mean_class"] = se.meanClass;
    figures["box_accuracy_mean_class"] = sb.meanClass;
    figures["ellipsoid_unclassified_fraction"] = se.unclassified;
    figures["box_unclassified_fraction"] = sb.unclassified;

    // The same comparison at other budgets: f changes both classifiers' kept counts alike.
    for (double f : {2.0, 4.0}) {
        const Evaluation other = evaluate(rgb, train, test, f);
        const Scores oe = score(other.byEllipsoid), ob = score(other.byBox);
        std::printf("f = %g: overall ellipsoid %.4f, box %.4f; unclassified %.4f, %.4f\n", f,
                    oe.overall, ob.overall, oe.unclassified, ob.unclassified);
        const std::string suffix = "_f" + std::to_string(int(f));
        figures["ellipsoid_accuracy_overall" + suffix] = oe.overall;
        figures["box_accuracy_overall" + suffix] = ob.overall;
        EXPECT_GE(oe.overall, ob.overall) << "f = " << f;
    }
    test::reportFigures("vhf_slice", figures);

    EXPECT_GE(se.overall, kEllipsoidOverallBar);
    EXPECT_LE(se.unclassified, kEllipsoidUnclassifiedBar);
    EXPECT_GE(se.overall, sb.overall);
    EXPECT_GE(se.meanClass, sb.meanClass);
}

}  // namespace
}  // namespace cryoatlas
