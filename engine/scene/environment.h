#pragma once
// Environment lights: an equirectangular HDR image (.hdr through stb_image, .exr through
// OpenEXR), a constant colour, or the neutral default of a scene without lights.
#include <string>

#include "scene/scene.h"

namespace rfpt {

// Reads an equirectangular image (rows from the zenith down). Throws InputError naming the file
// and the cause: unreadable, an unknown format, an impossible size, negative or non-finite texels.
Environment load_environment_image(const std::string& path);

// A constant environment of radiance `color`: a small image, so it is sampled like any other
// (its rows' sin(theta) weights make the sampling close to uniform over the sphere).
Environment constant_environment(const glm::vec3& color);

// Applies the options to a loaded scene: sets scene.environment, or the default (a uniform white
// environment of radiance 1, with a warning) when the scene has no light and no --env was given.
void apply_environment(Scene& scene, const EnvironmentOptions& options);

}  // namespace rfpt
