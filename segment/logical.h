// Logical operations between two masks of equal dims: union, intersection and difference. Masks
// are bit-packed with zero padding, so each is one pass of whole 64-bit word operations over the
// buffers (a | b, a & b, a & ~b), which keep the padding zero; no per-voxel work at all. The
// result carries the first mask's geometry: masks of one source share it, and a recipe combines
// masks of the same source, so geometry is not compared.
#pragma once

#include <string>

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

enum class LogicalOp { Union, Intersect, Subtract };

/// "union", "intersect", "subtract" (and the inverse; InputError naming the valid names).
std::string logicalOpName(LogicalOp op);
LogicalOp logicalOpFromName(const std::string& name);

/// a op b voxel by voxel: Union a | b, Intersect a & b, Subtract a & !b. Throws InputError naming
/// both dims when they differ. Threaded over fixed word chunks; the result does not depend on it.
Mask combineMasks(const Mask& a, const Mask& b, LogicalOp op, bool threaded = true);

/// a = a op b in place. Errors and threading as combineMasks.
void combineInPlace(Mask& a, const Mask& b, LogicalOp op, bool threaded = true);

/// Shorthands for combineMasks.
inline Mask uniteMasks(const Mask& a, const Mask& b, bool threaded = true) {
    return combineMasks(a, b, LogicalOp::Union, threaded);
}
inline Mask intersectMasks(const Mask& a, const Mask& b, bool threaded = true) {
    return combineMasks(a, b, LogicalOp::Intersect, threaded);
}
inline Mask subtractMasks(const Mask& a, const Mask& b, bool threaded = true) {
    return combineMasks(a, b, LogicalOp::Subtract, threaded);
}

}  // namespace cryoatlas::segment
