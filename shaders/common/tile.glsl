// A pixel's place in the whole image when the dispatch renders one tile of it
// (FrameConstants::tile_origin, image_width, image_height): everything a pixel draws or aims
// (seeds, Sobol scrambles, jitter, the camera ray, its footprint) comes from its global coordinate,
// so it is the same pixel in every tiling; buffers stay indexed within the tile.
#ifndef RFPT_TILE_GLSL
#define RFPT_TILE_GLSL

uvec2 global_pixel(FrameConstants f, uvec2 tile_pixel) {
  return tile_pixel + uvec2(f.tile_origin & 0xffffu, f.tile_origin >> 16);
}
uint global_pixel_index(FrameConstants f, uvec2 gpix) { return gpix.y * f.image_width + gpix.x; }

// The pinhole camera ray through global pixel gpix at sub-pixel offset jitter.
vec3 camera_ray(FrameConstants f, uvec2 gpix, vec2 jitter) {
  vec2 ndc = (vec2(gpix) + jitter) / vec2(f.image_width, f.image_height) * 2.0 - 1.0;
  return normalize(f.camera_forward.xyz + ndc.x * f.camera_right.xyz - ndc.y * f.camera_up.xyz);
}

#endif
