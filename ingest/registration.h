// Landmark registration: least-squares fit of a transform that maps landmark points of a moving
// volume onto the matching points of a fixed one, both in millimetres. Models:
//   translation-scale  x' = s x + tx, y' = s y + ty, z' = z + tz (one in-plane scale: what the
//                      Visible Human CT needed to meet the colour slices);
//   similarity         x' = s R x + t (Umeyama's closed form through an SVD);
//   affine             x' = A x + t (12 parameters, normal equations solved by QR).
// Too few landmarks, or landmarks that are coincident, collinear or coplanar where the model
// needs more, are refused with an InputError that says how many are needed and why.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace cryoatlas::ingest {

enum class TransformModel { TranslationScale, Similarity, Affine };

/// "translation-scale", "similarity", "affine"; InputError otherwise, naming the valid ones.
TransformModel parseTransformModel(std::string_view name);
std::string_view transformModelName(TransformModel model);

struct LandmarkPair {
    std::string name;
    glm::dvec3 moving{0.0};  ///< in the moving volume's frame
    glm::dvec3 fixed{0.0};   ///< in the fixed volume's frame
};

/// Units of landmark coordinates in a file: voxel indices of each volume, or millimetres.
enum class LandmarkUnits { Voxel, Millimetre };

struct LandmarkSet {
    LandmarkUnits units = LandmarkUnits::Voxel;
    std::vector<LandmarkPair> pairs;
};

/// Reads {"units": "voxel"|"mm", "pairs": [{"name": .., "moving": [x,y,z], "fixed": [x,y,z]}]}.
/// Throws InputError naming the file and the bad pair.
LandmarkSet readLandmarkFile(const std::filesystem::path& path);

struct RegistrationResult {
    TransformModel model = TransformModel::Affine;
    glm::dmat4 fixedFromMoving{1.0};
    std::vector<double> residualsMm;  ///< |T(moving_i) - fixed_i| per pair, mm
    double rmsMm = 0.0;
};

/// Fits the model to pairs given in millimetres. Pure, single-threaded.
RegistrationResult fitLandmarks(const std::vector<LandmarkPair>& pairsMm, TransformModel model);

}  // namespace cryoatlas::ingest
