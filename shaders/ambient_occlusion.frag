// Screen-space ambient occlusion from the depth buffer (distance along the ray, mm).
// ENDOCAST_AO_HALO: the alternative parameterisation without the range check, so that a
// surface far in front still occludes: dark halos appear around depth discontinuities.
uniform float u_radius_mm;
uniform float u_strength;
uniform float u_px_per_radian;  // image scale at the centre of the view
layout(location = 0) out vec4 o_ao;

float endocast_depth(ivec2 p) { return endocast_gbuffer(endocast_pixel_index(p), ENDOCAST_SLOT_DEPTH); }

void main() {
  ivec2 px = endocast_gbuffer_pixel(u_size);
  float d = endocast_depth(px);
  if (isinf(d) || d <= 0.0) {
    o_ao = vec4(1.0);
    return;
  }
  float radius_px = clamp(u_radius_mm / d * u_px_per_radian, 2.0, 48.0);
  // interleaved gradient noise: a different rotation of the spiral per pixel
  float angle = 6.2831853 * fract(52.9829189 * fract(dot(vec2(px), vec2(0.06711056, 0.00583715))));
  const int samples = 16;
  float occlusion = 0.0;
  for (int s = 0; s < samples; ++s) {
    float r = radius_px * (float(s) + 0.5) / float(samples);
    float a = angle + 2.3999632 * float(s);
    float dq = endocast_depth(px + ivec2(round(vec2(cos(a), sin(a)) * r)));
    float closer = d - dq;  // > 0: the neighbour lies in front
    if (!(closer > 0.05 * u_radius_mm)) continue;
#if ENDOCAST_AO_HALO
    float range = 1.0;
#else
    float range = 1.0 - smoothstep(u_radius_mm, 3.0 * u_radius_mm, closer);
#endif
    occlusion += range * min(closer / u_radius_mm, 1.0);
  }
  o_ao = vec4(vec3(clamp(1.0 - u_strength * occlusion / float(samples), 0.0, 1.0)), 1.0);
}
