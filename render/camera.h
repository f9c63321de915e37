// The camera: a pinhole (perspective) or parallel (orthographic) projection placed by eye,
// look-at and up, or by a named anatomical view that frames a box. Pixel (x, y) has its centre at
// (x + 0.5, y + 0.5), rows top to bottom. Ray directions are unit vectors in world mm, so a ray's
// parameter t is a distance in mm: from the eye (perspective) or from the image plane through the
// eye (orthographic). A near plane (CameraSpec::nearMm) moves where rays start, not what t
// measures: each ray carries the t at which it meets the plane.
#pragma once

#include <glm/glm.hpp>

#include "render/scene.h"

namespace cryoatlas::render {

struct Ray {
    glm::dvec3 origin{0.0};  ///< mm
    glm::dvec3 dir{0.0, 0.0, 1.0};  ///< unit
    double tMin = 0.0;  ///< mm: where the ray starts (the camera's near plane), t >= tMin
};

/// An axis-aligned box in world mm (empty when min > max).
struct Box {
    glm::dvec3 min{0.0}, max{0.0};
    bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
};

class Camera {
public:
    /// Places the camera for an image of width x height pixels; named views (and orthographic
    /// height 0) frame `bounds` (the selected entries' world box) so it fits the image with a
    /// small margin. Throws InputError on a degenerate placement (eye at lookAt, up parallel to
    /// the view direction, fov out of range, empty bounds with a named view, a negative near).
    Camera(const CameraSpec& spec, const Box& bounds, int width, int height);

    /// The ray through image point (px, py), in pixels from the top-left corner. Pure.
    Ray ray(double px, double py) const;
    /// The inverse of ray(): the image point whose ray passes through world point `x`; false
    /// (and `pixel` untouched) when no ray does, x being on or behind the eye's plane
    /// (perspective) or the result not finite.
    bool project(const glm::dvec3& x, glm::dvec2& pixel) const;

    const glm::dvec3& eye() const { return mEye; }
    const glm::dvec3& forward() const { return mForward; }
    const glm::dvec3& right() const { return mRight; }
    const glm::dvec3& up() const { return mUp; }
    Projection projection() const { return mProjection; }

private:
    Projection mProjection = Projection::Perspective;
    glm::dvec3 mEye{0.0}, mForward{0.0, 1.0, 0.0}, mRight{1.0, 0.0, 0.0}, mUp{0.0, 0.0, 1.0};
    double mHalfHeight = 1.0;  ///< tan(fov / 2), or half the height in mm (orthographic)
    double mAspect = 1.0;
    double mNear = 0.0;  ///< mm along mForward
    int mWidth = 1, mHeight = 1;
};

}  // namespace cryoatlas::render
