#include "segment/logical.h"

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

template <typename Op>
void apply(uint64_t* a, const uint64_t* b, int64_t words, bool threaded, Op op) {
    parallelChunks(
        0, words, int64_t(1) << 16,
        [&](int64_t w0, int64_t w1) {
            for (int64_t i = w0; i < w1; ++i) a[i] = op(a[i], b[i]);
        },
        threaded);
}

}  // namespace

std::string logicalOpName(LogicalOp op) {
    switch (op) {
        case LogicalOp::Union:
            return "union";
        case LogicalOp::Intersect:
            return "intersect";
        case LogicalOp::Subtract:
            return "subtract";
    }
    return "unknown";
}

LogicalOp logicalOpFromName(const std::string& name) {
    for (LogicalOp op : {LogicalOp::Union, LogicalOp::Intersect, LogicalOp::Subtract})
        if (name == logicalOpName(op)) return op;
    throw InputError("logical operation '" + name +
                     "' is unknown; valid: union, intersect, subtract");
}

void combineInPlace(Mask& a, const Mask& b, LogicalOp op, bool threaded) {
    if (a.dims() != b.dims())
        throw InputError("logical " + logicalOpName(op) + " needs masks of equal dims, got " +
                         formatDims(a.dims()) + " and " + formatDims(b.dims()));
    const int64_t n = a.wordCount();
    switch (op) {
        case LogicalOp::Union:
            apply(a.words(), b.words(), n, threaded, [](uint64_t x, uint64_t y) { return x | y; });
            break;
        case LogicalOp::Intersect:
            apply(a.words(), b.words(), n, threaded, [](uint64_t x, uint64_t y) { return x & y; });
            break;
        case LogicalOp::Subtract:
            apply(a.words(), b.words(), n, threaded, [](uint64_t x, uint64_t y) { return x & ~y; });
            break;
    }
}

Mask combineMasks(const Mask& a, const Mask& b, LogicalOp op, bool threaded) {
    Mask out = a;
    combineInPlace(out, b, op, threaded);
    return out;
}

}  // namespace cryoatlas::segment
