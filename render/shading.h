// Phong shading in linear light: ambient and diffuse terms scale the surface colour, a white
// specular highlight is added. The light is a direction (or a headlight along the ray), as the
// scene gives it; a headlight may fall off with the distance from the eye (the inverse square,
// softened to 1 at the eye: 1 / (1 + (d / attenuation)^2)), which is what makes depth read in
// virtual endoscopy, where the headlight is the only light. One function, so that the renderer and the peer benchmark shade identically.
#pragma once

#include <glm/glm.hpp>

#include "render/scene.h"

namespace cryoatlas::render {

/// The shaded linear colour of a surface with linear colour `albedo` and unit normal `n` (facing
/// the viewer), seen along the unit ray direction `dir` at `distanceMm` from the eye (which only
/// light.attenuationMm uses); clamped to [0, 1]. Pure.
glm::dvec3 shadePhong(const Light& light, const glm::dvec3& albedo, const glm::dvec3& n,
                      const glm::dvec3& dir, double distanceMm = 0.0);

}  // namespace cryoatlas::render
