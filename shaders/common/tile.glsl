// A pixel's place in the whole image when the dispatch renders one tile of it
// (FrameConstants::tile_origin, image_width, image_height): everything a pixel draws or aims
// (seeds, Sobol scrambles, jitter, the camera ray, its footprint) comes from its global coordinate
// (the camera's film, CameraParameters, is the whole image),
// so it is the same pixel in every tiling; buffers stay indexed within the tile.
#ifndef RFPT_TILE_GLSL
#define RFPT_TILE_GLSL

uvec2 global_pixel(FrameConstants f, uvec2 tile_pixel) {
  return tile_pixel + uvec2(f.tile_origin & 0xffffu, f.tile_origin >> 16);
}
uint global_pixel_index(FrameConstants f, uvec2 gpix) { return gpix.y * f.image_width + gpix.x; }

#endif
