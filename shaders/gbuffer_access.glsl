// The G-buffers of the ray program (include/endocast/render/gpu_ray_program.hpp), read in place
// from its storage buffer: ENDOCAST_PIXEL_FLOATS floats per pixel, rows from the top, in the
// slots ENDOCAST_SLOT_* (include/endocast/render/gbuffers.hpp writes the defines).
layout(std430, binding = 0) readonly buffer EndocastPixels { float endocast_pixels[]; };
uniform ivec2 u_size;  // G-buffer size in pixels

int endocast_pixel_index(ivec2 p) {
  p = clamp(p, ivec2(0), u_size - 1);
  return p.y * u_size.x + p.x;
}
float endocast_gbuffer(int i, int k) { return endocast_pixels[i * ENDOCAST_PIXEL_FLOATS + k]; }
vec3 endocast_gbuffer3(int i, int k) {
  return vec3(endocast_gbuffer(i, k), endocast_gbuffer(i, k + 1), endocast_gbuffer(i, k + 2));
}
// the G-buffer pixel under this fragment (the framebuffer's rows run from the bottom)
ivec2 endocast_gbuffer_pixel(ivec2 viewport) {
  ivec2 p = ivec2(gl_FragCoord.xy * vec2(u_size) / vec2(viewport));
  return ivec2(p.x, u_size.y - 1 - p.y);
}
