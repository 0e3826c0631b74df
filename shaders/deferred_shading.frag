// Deferred shading of the G-buffers (sections 4 and 5 of Russ et al. 2010): Blinn-Phong with
// the light at the camera, Perlin mucosa, tri-planar vessels, ambient occlusion, translucent
// fluid, the reconstructed-area mask, polyp enhancement, the tint of the wall not yet seen and
// the MPR plane. Each effect is an
// `#if` block that the viewer keeps or drops, so a switched-off effect costs nothing.
uniform ivec2 u_viewport;
uniform vec3 u_eye;
uniform int u_view_mode;  // 0 shaded, else a G-buffer (Settings::buffer_view)
uniform float u_shininess;
uniform float u_specular;
uniform float u_attenuation;
uniform sampler2D u_ao;
uniform float u_bump;
uniform float u_noise_scale;
uniform sampler2D u_vessels;
uniform float u_vessel_scale;
uniform float u_fluid_density;
uniform sampler2D u_polyp_lookup;
uniform float u_polyp_range;  // the lookup covers k1, k2 in [-range, range]
uniform sampler3D u_volume;
uniform mat3 u_index_per_world;
uniform vec3 u_origin;
uniform vec3 u_volume_size;
uniform float u_value_scale;
uniform float u_value_offset;
uniform vec3 u_mpr_centre;
uniform vec3 u_mpr_normal;
uniform vec3 u_mpr_u;
uniform vec3 u_mpr_v;
uniform vec3 u_mpr_shape;   // half size, border width, cut depth (mm)
uniform vec2 u_mpr_window;  // width, level (HU)
uniform sampler3D u_unseen;  // share of each cell's wall not yet seen (WallCoverage::unseen_grid)
uniform vec3 u_unseen_origin;
uniform vec3 u_unseen_extent;  // mm
layout(location = 0) out vec4 o_colour;
layout(location = 1) out vec4 o_coverage;  // r: the MPR plane drawn here (for tests and tools)

const vec3 endocast_mucosa = vec3(0.86, 0.50, 0.44);
const vec3 endocast_vessel = vec3(0.55, 0.10, 0.12);
const vec3 endocast_fluid = vec3(0.80, 0.86, 0.95);
const vec3 endocast_mask = vec3(0.25, 0.55, 1.00);
const vec3 endocast_polyp = vec3(0.15, 0.85, 0.35);
const vec3 endocast_unseen = vec3(0.85, 0.20, 0.90);

float endocast_ambient(ivec2 px) {
  // 3 x 3 box over the occlusion buffer: the noise of the rotated spirals averages out
  float sum = 0.0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x)
      sum += texelFetch(u_ao, clamp(ivec2(px.x + x, u_size.y - 1 - px.y + y), ivec2(0), u_size - 1), 0).r;
  return sum / 9.0;
}

vec3 endocast_buffer_view(int i, ivec2 px) {
  float depth = endocast_gbuffer(i, ENDOCAST_SLOT_DEPTH);
  bool hit = !isinf(depth);
  if (u_view_mode == 1) return hit ? vec3(1.0 - clamp(depth / 80.0, 0.0, 1.0)) : vec3(0.0);
  if (u_view_mode == 2) {
    float d0 = endocast_gbuffer(i, ENDOCAST_SLOT_INITIAL_DEPTH);
    return isinf(d0) ? vec3(0.0) : vec3(1.0 - clamp(d0 / 80.0, 0.0, 1.0));
  }
  if (u_view_mode == 3) return vec3(clamp(endocast_gbuffer(i, ENDOCAST_SLOT_FLUID_DEPTH) / 20.0, 0.0, 1.0));
  if (u_view_mode == 4) return hit ? endocast_gbuffer3(i, ENDOCAST_SLOT_NORMAL) * 0.5 + 0.5 : vec3(0.0);
  if (u_view_mode == 5) return hit ? fract(endocast_gbuffer3(i, ENDOCAST_SLOT_POSITION) / 40.0) : vec3(0.0);
  if (u_view_mode == 6) return vec3(endocast_gbuffer(i, ENDOCAST_SLOT_HIGH_INTENSITY), 0.0, 0.0);
  if (u_view_mode == 7) return vec3(endocast_gbuffer(i, ENDOCAST_SLOT_RECONSTRUCTED));
  if (u_view_mode == 8)
    return hit ? vec3(clamp(0.5 + endocast_gbuffer(i, ENDOCAST_SLOT_K1) * 2.5, 0.0, 1.0), clamp(0.5 + endocast_gbuffer(i, ENDOCAST_SLOT_K2) * 2.5, 0.0, 1.0), 0.5)
               : vec3(0.0);
  return vec3(texelFetch(u_ao, ivec2(px.x, u_size.y - 1 - px.y), 0).r);
}

void main() {
  ivec2 px = endocast_gbuffer_pixel(u_viewport);
  int i = endocast_pixel_index(px);
  o_coverage = vec4(0.0);
  if (u_view_mode != 0) {
    o_colour = vec4(endocast_buffer_view(i, px), 1.0);
    return;
  }
  float depth = endocast_gbuffer(i, ENDOCAST_SLOT_DEPTH);
  vec3 dir = endocast_gbuffer3(i, ENDOCAST_SLOT_RAY_DIRECTION);
  vec3 colour = vec3(0.0);
  if (!isinf(depth) && depth > 0.0) {
    vec3 n = endocast_gbuffer3(i, ENDOCAST_SLOT_NORMAL);
    vec3 x = endocast_gbuffer3(i, ENDOCAST_SLOT_POSITION);
    vec3 to_light = -dir;  // the headlight: light and eye coincide, so the half vector is -dir
    vec3 albedo = endocast_mucosa;
#if ENDOCAST_PERLIN_COLOUR
    float c = endocast_fbm(x / (3.0 * u_noise_scale));
    albedo *= 0.9 + 0.35 * c;
    albedo = mix(albedo, vec3(0.93, 0.62, 0.52), clamp(endocast_perlin(x / (9.0 * u_noise_scale) + 5.0), 0.0, 1.0) * 0.5);
#endif
#if ENDOCAST_VESSELS
    vec3 w = pow(abs(n), vec3(4.0));
    w /= w.x + w.y + w.z;
    float vessel = w.x * texture(u_vessels, x.yz / u_vessel_scale).r + w.y * texture(u_vessels, x.zx / u_vessel_scale).r +
                   w.z * texture(u_vessels, x.xy / u_vessel_scale).r;
    albedo = mix(albedo, endocast_vessel, 0.75 * vessel);
#endif
#if ENDOCAST_POLYPS
    vec2 kk = clamp(vec2(endocast_gbuffer(i, ENDOCAST_SLOT_K1), endocast_gbuffer(i, ENDOCAST_SLOT_K2)) / (2.0 * u_polyp_range) + 0.5, 0.0, 1.0);
    albedo = mix(albedo, endocast_polyp, 0.6 * texture(u_polyp_lookup, kk).r);
#endif
#if ENDOCAST_MASK
    if (endocast_gbuffer(i, ENDOCAST_SLOT_RECONSTRUCTED) > 0.0) albedo = mix(albedo, endocast_mask, 0.45);
#endif
#if ENDOCAST_UNSEEN
    albedo = mix(albedo, endocast_unseen, 0.7 * texture(u_unseen, (x - u_unseen_origin) / u_unseen_extent).r);
#endif
#if ENDOCAST_PERLIN_NORMALS
    vec3 q = x / u_noise_scale;
    vec3 bump = vec3(endocast_perlin(q), endocast_perlin(q + vec3(31.4, 0.0, 0.0)), endocast_perlin(q + vec3(0.0, 47.2, 0.0)));
    n = normalize(n + u_bump * (bump - dot(bump, n) * n));
#endif
    float ambient_light = 1.0;
#if ENDOCAST_AO
    ambient_light = endocast_ambient(px);
#endif
    float ad = u_attenuation * depth;
    float attenuation = 1.0 / (1.0 + ad + 0.25 * ad * ad);
    float diffuse = max(dot(n, to_light), 0.0);
    float highlight = pow(max(dot(n, to_light), 0.0), u_shininess);
    colour = (albedo * (0.18 + 0.82 * diffuse) * ambient_light + vec3(u_specular * highlight)) * attenuation;
#if ENDOCAST_FLUID
    float fluid_depth = endocast_gbuffer(i, ENDOCAST_SLOT_FLUID_DEPTH);
    if (fluid_depth > 0.05) {
      float initial = endocast_gbuffer(i, ENDOCAST_SLOT_INITIAL_DEPTH);
      float ai = u_attenuation * initial;
      vec3 fluid = endocast_fluid * (0.35 + 0.65 * max(-dir.y, 0.3)) / (1.0 + ai + 0.25 * ai * ai);
      colour = mix(fluid, colour, exp(-u_fluid_density * fluid_depth));
    }
#endif
  }
#if ENDOCAST_MPR
  float facing = dot(dir, u_mpr_normal);
  if (abs(facing) > 1e-6 && dot(dir, dir) > 0.5) {
    float t = dot(u_mpr_centre - u_eye, u_mpr_normal) / facing;
    vec3 y = u_eye + dir * t;
    vec2 uv = vec2(dot(y - u_mpr_centre, u_mpr_u), dot(y - u_mpr_centre, u_mpr_v));
    float edge = max(abs(uv.x), abs(uv.y));
    if (t > 0.0 && edge < u_mpr_shape.x) {
      bool centre = edge < u_mpr_shape.x - u_mpr_shape.y;
      float surface = isinf(depth) ? 1e30 : depth;
      // the centre cuts into the surface by the cut depth; the border stays behind the surface
      if (t < surface + (centre ? u_mpr_shape.z : 0.0)) {
        vec3 index = u_index_per_world * (y - u_origin);
        float hu = texture(u_volume, (index + 0.5) / u_volume_size).r * u_value_scale + u_value_offset;
        float grey = clamp((hu - u_mpr_window.y) / u_mpr_window.x + 0.5, 0.0, 1.0);
        // air stays see-through, so the surface behind the lumen keeps its place in depth
        float alpha = (0.25 + 0.75 * smoothstep(-950.0, -600.0, hu)) *
                      (centre ? 1.0 : 0.45 * (u_mpr_shape.x - edge) / max(u_mpr_shape.y, 1e-3));
        colour = mix(colour, vec3(grey), alpha);
        o_coverage = vec4(1.0);
      }
    }
  }
#endif
  o_colour = vec4(colour, 1.0);
}
