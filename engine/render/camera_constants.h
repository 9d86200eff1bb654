#pragma once
// The pinhole camera as the shaders read it.
#include <cstdint>

#include "scene/scene.h"
#include "shaders/shared.h"

namespace rfpt {

// The camera of a width x height image; untiled (tile origin 0, image size = width x height).
gpu::FrameConstants make_frame_constants(const Camera& cam, uint32_t width, uint32_t height);
// The same camera as gpu::TemporalConstants holds it (reprojection, the record ring).
gpu::ViewCamera view_camera(const Camera& cam, uint32_t width, uint32_t height);

}  // namespace rfpt
