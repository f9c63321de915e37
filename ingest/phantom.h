// The deterministic synthetic phantom: a torso-like body of analytic shapes (phantom_shapes.h)
// in a fixed 160 x 160 x 120 mm field of view, rendered as a colour cryosection volume with known
// labels, plus a CT of the same body on another grid with a known transform and landmarks. It
// gives every later stage (classification, morphology, registration, rendering) an exact answer.
//
// Colour: each voxel's tissue fractions come from supersample^3 sub-points (partial volume), but
// only where a surface may pass: 8^3 blocks, then single voxels, are tested against each shape
// with a conservative ball test, so most voxels are evaluated once. The colour is
// sum_t f_t (mean_t + L_t z) + sensorNoise n, where L_t is the Cholesky factor of the tissue
// covariance and z, n are standard-normal triples from a counter-based hash of (seed, voxel
// index). Nothing depends on the order or thread in which voxels are computed, so a threaded run
// equals a serial run bit for bit.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>

#include <nlohmann/json.hpp>

#include "atlas/core/progress.h"
#include "atlas/core/volume.h"
#include "ingest/phantom_shapes.h"
#include "ingest/registration.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

struct PhantomOptions {
    uint64_t seed = 1;
    Dims size{192, 192, 128};    ///< RGB grid voxels; the field of view is fixed in mm
    int supersample = 3;         ///< sub-points per axis for partial volume near boundaries
    double sensorNoise = 2.0;    ///< sigma, 8-bit units, iid per channel
    bool slabArtefacts = false;  ///< brightness steps between slabs along z
};

struct Phantom {
    Volume<Rgb8> rgb;            ///< spacing = fov / size, voxel centres span the FOV
    Volume<uint16_t> ct;         ///< HU + 1024 on its own grid (other spacing and extent)
    Volume<uint8_t> labels;      ///< on the RGB grid: object owning each voxel centre, 0 = gel
    nlohmann::json description;  ///< the content of phantom.json
    LandmarkSet ctLandmarks;     ///< moving = CT voxel index, fixed = RGB voxel index
};

/// The phantom's field of view in mm (x, y, z), centred on the world origin.
glm::dvec3 phantomFovMm();

/// The jittered objects of the phantom for a seed, in painting order (label = index + 1), in
/// world mm. makePhantom paints exactly these. Pure, thread-safe.
std::vector<PhantomObject> phantomObjects(uint64_t seed);

/// Builds the phantom. Pure function of the options; the threaded result equals the serial one
/// bit for bit. Throws UsageError naming the option when an option is out of range.
Phantom makePhantom(const PhantomOptions& options, Progress& progress = Progress::none(),
                    bool threaded = true);

struct PhantomColourModel;

/// The phantom's colour volume generated slab by slab, equal bit for bit to makePhantom's rgb
/// (and its labels to makePhantom's labels), so that a phantom of any size, the full-resolution
/// Visible Human's 2048 x 1216 x 5189 included, goes straight into an atlas with bounded
/// memory. `labels`, when given, receives each slab's labels (z0, then the slab) as it is made.
/// Slabs are read one at a time (read() is not reentrant).
/// Throws UsageError naming the option when an option is out of range.
class PhantomColourReader final : public SlabReader {
public:
    using LabelSink = std::function<void(int64_t z0, const Volume<uint8_t>& labels)>;
    explicit PhantomColourReader(const PhantomOptions& options, LabelSink labels = {});
    ~PhantomColourReader() override;
    VoxelType type() const override { return VoxelType::Rgb8; }
    const Dims& dims() const override;
    Geometry geometry() const override;
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) override;

private:
    std::unique_ptr<PhantomColourModel> mModel;
    LabelSink mLabels;
    Volume<uint8_t> mLabelBuffer;
};

/// Writes dir/rgb/NNNN.png, dir/ct/NNNN.png (16-bit grey), dir/labels.nrrd, dir/phantom.json and
/// dir/ct_landmarks.json, creating dir. Throws IoError when something cannot be written.
/// Threaded over slices.
void writePhantom(const Phantom& phantom, const std::filesystem::path& dir,
                  Progress& progress = Progress::none(), bool threaded = true);

/// The ct_landmarks.json document: {"units": "voxel", "pairs": [{name, moving, fixed}]}.
nlohmann::json landmarksToJson(const LandmarkSet& landmarks);

}  // namespace cryoatlas::ingest
