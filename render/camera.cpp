// Camera placement and primary rays. A named anatomical view fixes the view direction and up
// (the atlas world is +x patient left, +y posterior, +z superior) and frames a box by its
// bounding sphere, which keeps the framing independent of the box's orientation to the view and
// is what a teacher expects when switching between views of one subset: the sphere of radius r
// fits both the vertical and the horizontal field of view with a 5% margin. Perspective places
// the eye at r * 1.05 / sin(half angle) from the centre, using the narrower of the two half
// angles (the horizontal one when the image is taller than wide); orthographic makes the image
// 2 r * 1.05 tall (wider if the image is taller than wide) and puts the eye plane 2 r in front of
// the centre so the whole box lies ahead of it. Zoom divides the distance or the height.
// The image basis is right = forward x up, so images are never mirrored: the anterior view shows
// the patient's left on the image's right, as when facing a person.
#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/text.h"

namespace cryoatlas::render {

namespace {

constexpr double kMargin = 1.05;

std::string vecText(const glm::dvec3& v) {
    return "[" + text::formatNumber(v.x) + ", " + text::formatNumber(v.y) + ", " +
           text::formatNumber(v.z) + "]";
}

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Unit vector along v, scaled first so that tiny components do not underflow; zero if v is.
glm::dvec3 safeNormalise(const glm::dvec3& v) {
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(m > 0.0)) return glm::dvec3(0.0);
    return glm::normalize(v / m);
}

struct ViewBasis {
    glm::dvec3 forward, up;
};

ViewBasis namedView(View v) {
    switch (v) {
        case View::Anterior:
            return {{0, 1, 0}, {0, 0, 1}};  // from the -y side
        case View::Posterior:
            return {{0, -1, 0}, {0, 0, 1}};  // from the +y side
        case View::Left:
            return {{-1, 0, 0}, {0, 0, 1}};  // from the patient's left, +x
        case View::Right:
            return {{1, 0, 0}, {0, 0, 1}};  // from the patient's right, -x
        case View::Superior:
            return {{0, 0, -1}, {0, -1, 0}};  // from above, anterior at the top
        case View::Inferior:
            return {{0, 0, 1}, {0, -1, 0}};  // from below, anterior at the top
        case View::None:
            break;
    }
    return {{0, 1, 0}, {0, 0, 1}};
}

}  // namespace

Camera::Camera(const CameraSpec& spec, const Box& bounds, int width, int height)
    : mProjection(spec.projection), mWidth(width), mHeight(height) {
    if (width < 1 || height < 1)
        throw InputError("image: the size must be at least 1x1 pixels, got " +
                         std::to_string(width) + "x" + std::to_string(height));
    mAspect = double(width) / double(height);
    const bool perspective = spec.projection == Projection::Perspective;
    if (perspective && !(spec.fovYDeg > 0.0 && spec.fovYDeg < 170.0))
        throw InputError("camera.fov_deg: " + text::formatNumber(spec.fovYDeg) +
                         " is outside (0, 170) degrees");
    if (!(spec.zoom > 0.0) || !std::isfinite(spec.zoom))
        throw InputError("camera.zoom: " + text::formatNumber(spec.zoom) +
                         " must be a finite number above 0");
    if (!(spec.heightMm >= 0.0) || !std::isfinite(spec.heightMm))
        throw InputError("camera.height_mm: " + text::formatNumber(spec.heightMm) +
                         " must be a finite number of mm, 0 or more (0 fits the entries)");
    if (!(spec.nearMm >= 0.0) || !(spec.nearMm <= 1e9))
        throw InputError("camera.near_mm: " + text::formatNumber(spec.nearMm) +
                         " must be a finite number of mm, 0 or more (0: rays start at the eye)");
    mNear = spec.nearMm;
    const double halfAngle = spec.fovYDeg * std::numbers::pi / 360.0;

    const bool haveBounds = !bounds.empty() && finite(bounds.min) && finite(bounds.max);
    const glm::dvec3 centre = haveBounds ? 0.5 * (bounds.min + bounds.max) : glm::dvec3(0.0);
    double radius = haveBounds ? 0.5 * glm::length(bounds.max - bounds.min) : 0.0;
    if (!(radius > 0.0)) radius = 1.0;  // a point: frame it as a 1 mm sphere

    glm::dvec3 upHint;
    if (spec.view != View::None) {
        if (!haveBounds)
            throw InputError(std::string("camera.view \"") + viewName(spec.view) +
                             "\": there is nothing to frame (the selected entries' bounds are "
                             "empty); give camera.eye and camera.look_at instead");
        const ViewBasis b = namedView(spec.view);
        mForward = b.forward;
        upHint = b.up;
        double distance;
        if (perspective) {
            const double tanV = std::tan(halfAngle);
            const double fit = std::min(halfAngle, std::atan(tanV * mAspect));
            distance = kMargin * radius / std::sin(fit) / spec.zoom;
        } else {
            distance = 2.0 * radius;
        }
        mEye = centre - mForward * distance;
    } else {
        if (!finite(spec.eye) || !finite(spec.lookAt) || !finite(spec.up))
            throw InputError("camera: eye " + vecText(spec.eye) + ", look_at " +
                             vecText(spec.lookAt) + " and up " + vecText(spec.up) +
                             " must be finite");
        const glm::dvec3 d = spec.lookAt - spec.eye;
        const double scale = std::max({1.0, glm::length(spec.eye), glm::length(spec.lookAt)});
        if (glm::length(d) <= 1e-12 * scale)
            throw InputError("camera.look_at: equals camera.eye " + vecText(spec.eye) +
                             "; the camera must look at another point");
        mForward = safeNormalise(d);
        mEye = spec.eye;
        upHint = spec.up;
    }

    const glm::dvec3 side = glm::cross(mForward, safeNormalise(upHint));
    if (glm::length(side) < 1e-9)
        throw InputError("camera.up: " + vecText(upHint) + " is parallel to the view direction " +
                         vecText(mForward) + "; give an up vector across it");
    mRight = glm::normalize(side);
    mUp = glm::cross(mRight, mForward);

    if (perspective) {
        mHalfHeight = std::tan(halfAngle);
    } else if (spec.heightMm > 0.0) {
        mHalfHeight = 0.5 * spec.heightMm;
    } else if (spec.view != View::None) {
        mHalfHeight = kMargin * radius / std::min(1.0, mAspect) / spec.zoom;
    } else {
        // An explicit orthographic camera with height 0 fits the box as seen along its own axis.
        if (!haveBounds)
            throw InputError(
                "camera.height_mm: 0 fits the entries, but their bounds are empty; "
                "give a height in mm above 0");
        double half = 0.0;
        for (int i = 0; i < 8; ++i) {
            const glm::dvec3 p((i & 1) ? bounds.max.x : bounds.min.x,
                               (i & 2) ? bounds.max.y : bounds.min.y,
                               (i & 4) ? bounds.max.z : bounds.min.z);
            const glm::dvec3 q = p - mEye;
            half = std::max(
                {half, std::abs(glm::dot(q, mUp)), std::abs(glm::dot(q, mRight)) / mAspect});
        }
        if (!(half > 0.0)) half = 1.0;
        mHalfHeight = kMargin * half / spec.zoom;
    }
}

Ray Camera::ray(double px, double py) const {
    const double sx = (2.0 * px / mWidth - 1.0) * mHalfHeight * mAspect;
    const double sy = (1.0 - 2.0 * py / mHeight) * mHalfHeight;
    Ray r;
    if (mProjection == Projection::Perspective) {
        r.origin = mEye;
        r.dir = glm::normalize(mForward + sx * mRight + sy * mUp);
        // A plane, not a sphere: the ray meets it at near / cos(angle to the view direction).
        if (mNear > 0.0) r.tMin = mNear / glm::dot(r.dir, mForward);
    } else {
        r.origin = mEye + sx * mRight + sy * mUp;
        r.dir = mForward;
        r.tMin = mNear;
    }
    return r;
}

bool Camera::project(const glm::dvec3& x, glm::dvec2& pixel) const {
    const glm::dvec3 v = x - mEye;
    double sx = glm::dot(v, mRight), sy = glm::dot(v, mUp);
    if (mProjection == Projection::Perspective) {
        const double depth = glm::dot(v, mForward);
        if (!(depth > 0.0)) return false;
        sx /= depth;
        sy /= depth;
    }
    const glm::dvec2 p((sx / (mHalfHeight * mAspect) + 1.0) * 0.5 * mWidth,
                       (1.0 - sy / mHalfHeight) * 0.5 * mHeight);
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
    pixel = p;
    return true;
}

}  // namespace cryoatlas::render
