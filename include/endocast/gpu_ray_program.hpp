#pragma once
/// @file gpu_ray_program.hpp
/// @brief The GLSL of the whole cleansing ray program for a plan: one compute shader that
/// writes the G-buffers of `CleansingRenderer` (the CPU reference) into a storage buffer.
///
/// Why a compute shader: the program needs no rasterisation (one invocation per pixel),
/// writes seventeen values per pixel (more than a fragment shader's eight colour
/// attachments would hold without packing), and runs the same on a headless EGL context and in
/// a window. The kernels inside come from the shared sources through `emit_glsl()`; the ray
/// program around them mirrors `CleansingRenderer::render_pixel` step for step, and
/// tests/gpu/gpu_ray_program_test.cpp proves the two equal on real GL.
///
/// What the plan leaves out is absent from the source: without fluid there is no classifier,
/// no partial-volume pass and no second search; without curvature no Hessian. Counts that shape
/// loops are compile-time constants (`#define`); everything that changes per frame is a uniform.

#include <algorithm>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cleansing_renderer.hpp"
#include "glsl_emitter.hpp"

namespace endocast {

/// What shapes the emitted program (the cache key of compiled programs).
struct GpuPlan {
  bool fluid = true;
  bool curvature = true;
  bool baseline = false;  ///< the plain first iso-surface (no cleansing: emitted as a plan without fluid)
  Camera::Model camera = Camera::Model::Fisheye;
  Refinement refinement = Refinement::Bisection;
  int refine_steps = 10;
  int mip_samples = 5;
  int subsamples = 4;
  bool levels = true;  ///< ClassifierMode::Levels: the level map, the film cue, the layer walk, the half maximum
  bool half_maximum = true;  ///< the second surface at the half maximum (RenderParams::half_maximum_wall)

  [[nodiscard]] std::string key() const {
    return std::to_string(fluid) + std::to_string(curvature) + std::to_string(baseline) + std::to_string(levels) +
           std::to_string(half_maximum) +
           std::to_string(int(camera)) + std::to_string(int(refinement)) + "_" + std::to_string(refine_steps) + "_" +
           std::to_string(mip_samples) + "_" + std::to_string(subsamples);
  }
};

namespace detail {

/// Keeps the lines of `#if FEATURE` / `#else` / `#endif` blocks that the plan's features select
/// and drops the rest, so that the emitted source holds only what the plan needs.
inline std::string resolve_features(const std::string& text, const std::map<std::string, bool>& features) {
  std::string out, line;
  std::vector<bool> keep;
  std::istringstream in(text);
  auto active = [&] { return std::all_of(keep.begin(), keep.end(), [](bool k) { return k; }); };
  while (std::getline(in, line)) {
    if (line.rfind("#if ", 0) == 0) {
      const auto it = features.find(line.substr(4));
      if (it == features.end()) throw Error("GLSL", "unknown feature in the ray program template: " + line);
      keep.push_back(it->second);
    } else if (line.rfind("#else", 0) == 0 && !keep.empty()) {
      keep.back() = !keep.back();
    } else if (line.rfind("#endif", 0) == 0 && !keep.empty()) {
      keep.pop_back();
    } else if (active()) {
      out += line + "\n";
    }
  }
  return out;
}

}  // namespace detail

/// Floats per pixel in the output buffer: depth, initial depth, fluid depth, p, k1, k2, high
/// intensity, reconstructed, transition, normal (3), position (3), ray direction (3; zero
/// outside a fisheye's image circle), and 2 unused.
inline constexpr int gpu_pixel_floats = 20;

/// The compute shader (GLSL 4.50, local size 8 x 8) for a plan.
inline std::string emit_ray_program(const GpuPlan& plan) {
  const bool cleansing = plan.fluid && !plan.baseline;
  GlslRequest k;
  k.gpu_value = true;
  k.gpu_gradient = true;
  k.gpu_hessian = plan.curvature;
  k.curvature = plan.curvature;
  k.hit_search = true;
  k.transition_classifier = cleansing;
  k.field = GlslField::CubicBSpline;
 const std::map<std::string, bool> features = {{"ENDOCAST_CLEANSING", cleansing},
                                                 {"ENDOCAST_LEVELS", cleansing && plan.levels},
                                                 {"ENDOCAST_HALF_MAXIMUM", cleansing && plan.half_maximum},
                                                 {"ENDOCAST_CURVATURE", plan.curvature},
                                                 {"ENDOCAST_FISHEYE", plan.camera == Camera::Model::Fisheye},
                                                 {"ENDOCAST_ILLINOIS", plan.refinement == Refinement::Illinois}};
  std::string s = "#version 450\nlayout(local_size_x = 8, local_size_y = 8) in;\n";
  s += "#define ENDOCAST_REFINE_STEPS " + std::to_string(plan.refine_steps) + "\n";
  s += "#define ENDOCAST_MIP_SAMPLES " + std::to_string(plan.mip_samples) + "\n";
  s += "#define ENDOCAST_SUBSAMPLES " + std::to_string(plan.subsamples) + "\n";
  s += "#define ENDOCAST_BRICK " + std::to_string(CleansingRenderer<float>::brick) + ".0\n";
  s += emit_glsl(k);
  std::string program = R"GLSL(
uniform sampler3D endocast_brick_max;
uniform sampler3D endocast_brick_min;
uniform vec3 u_eye;
uniform vec3 u_forward;
uniform vec3 u_right;
uniform vec3 u_up;
uniform float u_fov_half;
uniform ivec2 u_size;
uniform mat3 u_index_per_world;
uniform vec3 u_origin;
uniform vec3 u_box_hi;
uniform float u_iso;
uniform float u_second_iso;
uniform float u_step;
uniform float u_mean_spacing;
uniform float u_max_distance;
uniform vec4 u_classifier0;  // mip lo, mip hi, gradient lo, gradient hi
uniform vec4 u_classifier1;  // align lo, align hi, w gradient, w gravity
uniform float u_mip_step;
uniform int u_k;
uniform float u_pv_step;
uniform vec4 u_tf;           // centre, half width, gradient lo, gradient hi
uniform float u_tf_opacity;
uniform float u_full_opacity;
uniform vec3 u_gravity_up;
#if ENDOCAST_LEVELS
uniform sampler3D endocast_levels;  // level height (mm) per brick; below -1e29 where none
uniform float u_level_tolerance;    // mm
uniform vec2 u_film;                // film edges, HU
uniform vec2 u_decide;
#endif
#if ENDOCAST_CLEANSING
uniform float u_tissue;
uniform float u_edge_width;
uniform float u_wall_cap;
#endif
layout(std430, binding = 0) writeonly buffer EndocastPixels { float endocast_pixels[]; };

float endocast_inf() { return uintBitsToFloat(0x7f800000u); }

vec3 endocast_index_of(vec3 w) { return u_index_per_world * (w - u_origin); }
float endocast_field_w(vec3 w) { return endocast_gpu_value(endocast_index_of(w)); }
vec3 endocast_gradient_w(vec3 w) { return transpose(u_index_per_world) * endocast_gpu_gradient(endocast_index_of(w)); }

struct EndocastHit { bool found; float t; bool from_air; };

EndocastHit endocast_refine_w(vec3 eye, vec3 dir, float iso, float sign, float tlo, float thi, float glo, float ghi) {
  vec3 oi = endocast_index_of(eye);
  vec3 di = u_index_per_world * dir;
#if ENDOCAST_ILLINOIS
  float t = endocast_refine_illinois(oi, di, iso, sign, tlo, thi, glo, ghi, ENDOCAST_REFINE_STEPS);
#else
  float t = endocast_refine_bisection(oi, di, iso, sign, tlo, thi, ENDOCAST_REFINE_STEPS);
#endif
  return EndocastHit(true, t, false);
}

// mirrors CleansingRenderer::march: fixed steps, bricks skipped by their bound, then refined
EndocastHit endocast_march(vec3 eye, vec3 dir, float t0, float t1, float iso, float sign) {
  vec3 oi = endocast_index_of(eye);
  vec3 di = u_index_per_world * dir;
  ivec3 nb = textureSize(endocast_brick_max, 0);
  float prev_t = t0;
  float prev = sign * (endocast_gpu_value(oi + di * t0) - iso);
  bool prev_known = true;
  float t = t0;
  for (int guard = 0; guard < 1048576 && t < t1; ++guard) {
    vec3 p = oi + di * t;
    vec3 bf = floor(p / ENDOCAST_BRICK);
    bool inside = all(greaterThanEqual(bf, vec3(0.0))) && all(lessThan(bf, vec3(nb)));
    if (inside && !(prev >= 0.0)) {
      float bound = sign > 0.0 ? texelFetch(endocast_brick_max, ivec3(bf), 0).r : texelFetch(endocast_brick_min, ivec3(bf), 0).r;
      if (sign * (bound - iso) < 0.0) {
        float exit_t = endocast_inf();
        for (int a = 0; a < 3; ++a) {
          if (di[a] > 1e-12) exit_t = min(exit_t, ((bf[a] + 1.0) * ENDOCAST_BRICK - oi[a]) / di[a]);
          else if (di[a] < -1e-12) exit_t = min(exit_t, (bf[a] * ENDOCAST_BRICK - oi[a]) / di[a]);
        }
        float next = min(t1, max(exit_t, t) + 1e-6);
        if (next > t + 0.5 * u_step) {
          t = next;
          prev_t = t;
          prev = -1.0;
          prev_known = false;
          continue;
        }
      }
    }
    float tn = min(t + u_step, t1);
    float g = sign * (endocast_gpu_value(oi + di * tn) - iso);
    if (prev < 0.0 && g >= 0.0) {
      if (!prev_known) prev = min(sign * (endocast_gpu_value(oi + di * prev_t) - iso), -1e-6);
      return endocast_refine_w(eye, dir, iso, sign, prev_t, tn, prev, g);
    }
    prev = g;
    prev_t = tn;
    t = tn;
    prev_known = true;
  }
  return EndocastHit(false, 0.0, false);
}

#if ENDOCAST_CLEANSING
// mirrors CleansingRenderer::refine for a bracket of signed values
EndocastHit endocast_refine_bracket(vec3 eye, vec3 dir, float level, float sign, float tlo, float thi, float glo, float ghi) {
  return endocast_refine_w(eye, dir, level, sign, tlo, thi, glo, ghi);
}

EndocastHit endocast_second_hit(vec3 eye, vec3 dir, float t0, float t1) {
#if ENDOCAST_LEVELS
  if (endocast_field_w(eye + dir * t0) < u_second_iso) {
    float step = u_step;
    float dwell = 2.0 * u_edge_width;
    float near_tissue = u_tissue - 0.25 * (u_tissue - u_iso);
    float enter = u_film.y;
    float t = t0;
    float t_tissue = -1.0;
    float prev_t = t0;
    float peak = -endocast_inf();
    float prev = endocast_field_w(eye + dir * t0);
    for (int guard = 0; guard < 1048576 && t < t1; ++guard) {
      t = min(t + step, t1);
      float f = endocast_field_w(eye + dir * t);
      if (f >= u_second_iso) break;
      if (f < u_iso) {
        EndocastHit a = endocast_march(eye, dir, t, t1, u_iso, 1.0);
        a.from_air = true;
        return a;
      }
      peak = max(peak, f);
      if (peak >= enter) {
        float level = min(0.5 * (peak + u_tissue), u_wall_cap);
        if (f < level && prev >= level) return endocast_refine_bracket(eye, dir, level, -1.0, prev_t, t, level - prev, level - f);
      } else {
        bool plateau = f >= near_tissue && length(endocast_gradient_w(eye + dir * t)) < u_tf.w;
        if (!plateau) t_tissue = -1.0;
        if (plateau && t_tissue < 0.0) {
          t_tissue = t;
          if (prev < near_tissue) t_tissue = endocast_refine_bracket(eye, dir, near_tissue, 1.0, prev_t, t, prev - near_tissue, f - near_tissue).t;
        }
        if (t_tissue >= 0.0 && t - t_tissue > dwell) return EndocastHit(true, t_tissue, true);
      }
      prev = f;
      prev_t = t;
    }
    t0 = t;
    if (!(t0 < t1)) return EndocastHit(false, 0.0, false);
  }
#endif
#if ENDOCAST_LEVELS
  float settle = max(2.0 * u_mean_spacing, 1.5 * u_edge_width);
#else
  float settle = 2.0 * u_mean_spacing;
#endif
  for (int layer = 0; layer < 4; ++layer) {
    EndocastHit h = endocast_march(eye, dir, t0, t1, u_second_iso, -1.0);
    if (!h.found) return EndocastHit(false, 0.0, false);
    float probe = h.t + settle;
    if (!(probe < t1) || !(endocast_field_w(eye + dir * probe) < u_iso)) return h;
    EndocastHit a = endocast_march(eye, dir, probe, t1, u_iso, 1.0);
    if (!a.found) return EndocastHit(false, 0.0, false);
    if (!(endocast_field_w(eye + dir * (a.t + settle)) >= u_second_iso)) {
      a.from_air = true;
      return a;
    }
    t0 = a.t;
  }
  return EndocastHit(false, 0.0, false);
}

#if ENDOCAST_HALF_MAXIMUM
// mirrors CleansingRenderer::half_maximum
float endocast_half_maximum(vec3 eye, vec3 dir, float t, float t_min) {
  float w = u_edge_width;
  float fluid = -endocast_inf();
  float t_fluid = t;
  for (int j = 1; j <= 12; ++j) {
    float tj = t - 0.25 * w * float(j);
    if (tj < t_min) break;
    float v = endocast_field_w(eye + dir * tj);
    if (v > fluid) {
      fluid = v;
      t_fluid = tj;
    }
  }
  float level = min(0.5 * (fluid + u_tissue), u_wall_cap);
  if (!(level > u_second_iso)) return t;
  float t_hi = t;
  for (int j = 1; j <= 12; ++j) {
    float tj = t - 0.25 * w * float(j);
    if (tj < t_min || tj < t_fluid - 1e-9) break;
    float v = endocast_field_w(eye + dir * tj);
    if (v >= level) {
      float g_lo = level - v;
      float g_hi = level - endocast_field_w(eye + dir * t_hi);
      if (!(g_hi > 0.0)) return t;
      return endocast_refine_bracket(eye, dir, level, -1.0, tj, t_hi, g_lo, g_hi).t;
    }
    t_hi = tj;
  }
  return t;
}
#endif

#if ENDOCAST_LEVELS
float endocast_level_height(vec3 w) {
  vec3 b = floor(endocast_index_of(w) / ENDOCAST_BRICK);
  ivec3 nb = textureSize(endocast_levels, 0);
  if (!(all(greaterThanEqual(b, vec3(0.0))) && all(lessThan(b, vec3(nb))))) return -3.0e38;
  return texelFetch(endocast_levels, ivec3(b), 0).r;
}
#endif

float endocast_tf_density(float hu, float gradient) {
  float tent = max(0.0, 1.0 - abs(hu - u_tf.x) / u_tf.y);
  float g = clamp((gradient - u_tf.z) / max(u_tf.w - u_tf.z, 1e-9), 0.0, 1.0);
  return u_tf_opacity * tent * (1.0 - g);
}
#endif

vec3 endocast_unit_normal(vec3 g, float side, vec3 dir) {
  float l = length(g);
  vec3 n = l > 0.0 ? g * (side / l) : -dir;
  return dot(n, dir) > 0.0 ? -n : n;
}

void endocast_put(uint i, int k, float v) { endocast_pixels[i * 20u + uint(k)] = v; }

#if ENDOCAST_CLEANSING
// mirrors the left_volume rule of CleansingRenderer::render_pixel: the ray ran out of the data in
// fluid or in a level's layer, with no wall; it ends at the exit as LeftVolume (6)
bool endocast_left_volume(uint i, vec3 eye, vec3 dir, float t1, bool exits_box, float t_initial_hit, float p_hit) {
  vec3 exit_w = eye + dir * t1;
  float exit_hu = endocast_field_w(exit_w);
  bool in_layer = false;
#if ENDOCAST_LEVELS
  if (exit_hu >= u_iso) {
    float level = endocast_level_height(exit_w);
    in_layer = level > -1.0e29 && abs(dot(exit_w, u_gravity_up) - level) < 2.0 * u_level_tolerance;
  }
#endif
  if (!exits_box || !(exit_hu >= u_second_iso || in_layer)) return false;
  endocast_put(i, 0, t1);
  endocast_put(i, 1, t_initial_hit);
  endocast_put(i, 2, t1 - t_initial_hit);
  endocast_put(i, 3, p_hit);
  endocast_put(i, 7, 1.0);
  endocast_put(i, 8, 6.0);
  for (int c = 0; c < 3; ++c) {
    endocast_put(i, 9 + c, -dir[c]);
    endocast_put(i, 12 + c, exit_w[c]);
  }
  return true;
}
#endif

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= u_size.x || px.y >= u_size.y) return;
  uint i = uint(px.y * u_size.x + px.x);
  for (int k = 0; k < 20; ++k) endocast_put(i, k, 0.0);
  endocast_put(i, 0, endocast_inf());
  endocast_put(i, 1, endocast_inf());
  // the camera ray (Camera::ray)
  float aspect = float(u_size.x) / float(u_size.y);
  float sx = (2.0 * (float(px.x) + 0.5) / float(u_size.x) - 1.0) * aspect;
  float sy = 1.0 - 2.0 * (float(px.y) + 0.5) / float(u_size.y);
#if ENDOCAST_FISHEYE
  float rho = sqrt(sx * sx + sy * sy);
  if (rho > 1.0) return;
  float theta = rho * u_fov_half;
  vec3 dir = rho < 1e-12 ? u_forward : normalize(u_forward * cos(theta) + (u_right * (sx / rho) + u_up * (sy / rho)) * sin(theta));
#else
  float sc = tan(u_fov_half);
  vec3 dir = normalize(u_forward + u_right * (sx * sc) + u_up * (sy * sc));
#endif
  for (int c = 0; c < 3; ++c) endocast_put(i, 15 + c, dir[c]);
  vec3 eye = u_eye;
  // clip the ray to the volume's box
  vec3 oi = endocast_index_of(eye);
  vec3 di = u_index_per_world * dir;
  float t0 = 0.0;
  float t1 = u_max_distance;
  for (int a = 0; a < 3; ++a) {
    if (abs(di[a]) < 1e-15) {
      if (oi[a] < 0.0 || oi[a] > u_box_hi[a]) t1 = -1.0;
      continue;
    }
    float ta = (0.0 - oi[a]) / di[a];
    float tb = (u_box_hi[a] - oi[a]) / di[a];
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  if (!(t1 > t0)) return;
  bool exits_box = t1 < u_max_distance;
  float eye_hu = endocast_field_w(eye + dir * t0);
  int kind = 1;
  float t_initial = 0.0;
  float t_final = 0.0;
  float p = 0.0;
  vec3 n_first = vec3(0.0);
  vec3 n_second = vec3(0.0);
  float t_second_surface = -1.0;
  bool second_from_air = false;
  bool eye_in_tissue = eye_hu >= u_iso && t0 == 0.0;
#if ENDOCAST_CLEANSING
  eye_in_tissue = eye_in_tissue && eye_hu < u_second_iso;
#endif
  if (eye_in_tissue) {
    endocast_put(i, 0, 0.0);
    endocast_put(i, 1, 0.0);
    endocast_put(i, 8, 5.0);
    for (int c = 0; c < 3; ++c) {
      endocast_put(i, 9 + c, -dir[c]);
      endocast_put(i, 12 + c, eye[c]);
    }
    return;
  }
  bool eye_in_fluid = false;
#if ENDOCAST_CLEANSING
  if (eye_hu >= u_second_iso && t0 == 0.0) {
    EndocastHit h = endocast_second_hit(eye, dir, 0.0, t1);
    if (!h.found) {
      endocast_left_volume(i, eye, dir, t1, exits_box, 0.0, 1.0);
      return;
    }
#if ENDOCAST_HALF_MAXIMUM
    if (!h.from_air) h.t = endocast_half_maximum(eye, dir, h.t, 0.0);
#endif
    t_initial = h.t;
    t_final = h.t;
    vec3 g = endocast_gradient_w(eye + dir * h.t);
    if (h.from_air) {
      n_first = endocast_unit_normal(g, -1.0, dir);
      kind = 1;
    } else {
      t_second_surface = h.t;
      n_second = endocast_unit_normal(g, 1.0, dir);
      kind = 4;
      p = 1.0;
    }
    eye_in_fluid = true;
  }
#endif
  if (!eye_in_fluid) {
    EndocastHit h = endocast_march(eye, dir, t0, t1, u_iso, 1.0);
    if (!h.found) return;
    t_initial = h.t;
    t_final = h.t;
    vec3 x1 = eye + dir * h.t;
    vec3 g1 = endocast_gradient_w(x1);
    n_first = endocast_unit_normal(g1, -1.0, dir);
#if ENDOCAST_CLEANSING
    float glen = length(g1);
    float mip = -3.0e38;
    for (int m = 1; m <= ENDOCAST_MIP_SAMPLES; ++m) {
      float f = endocast_field_w(x1 - n_first * (float(m) * u_mip_step));
      if (f > mip) mip = f;
    }
    p = endocast_transition_probability(mip, glen, dot(n_first, u_gravity_up), u_classifier0.x, u_classifier0.y,
                                        u_classifier0.z, u_classifier0.w, u_classifier1.x, u_classifier1.y,
                                        u_classifier1.z, u_classifier1.w);
    bool level_hit = false;
#if ENDOCAST_LEVELS
    float level = endocast_level_height(x1);
    float distance = level < -1.0e29 ? -1.0 : abs(dot(x1, u_gravity_up) - level);
    float evidence = endocast_level_evidence(mip, u_film.x, u_film.y, distance, u_level_tolerance, dot(n_first, u_gravity_up),
                                             u_classifier1.x, u_classifier1.y);
    p = endocast_level_probability(p, evidence, u_decide.x, u_decide.y);
    level_hit = evidence >= 0.5;
#endif
    endocast_put(i, 6, p);
    if (p > 0.0) {
      int s = level_hit ? 0 : int(floor(float(u_k) * abs(dot(n_first, dir))));
      float step = u_pv_step;
      float alpha = 0.0;
      float t_acc = 0.0;
      float t_last = h.t;
      vec3 n_acc = vec3(0.0);
      float prev_v = endocast_field_w(x1);
      vec3 prev_g = g1;
      for (int j = 1; j <= s && alpha < u_full_opacity; ++j) {
        float tj = h.t + step * float(j);
        if (tj > t1) break;
        vec3 xj = eye + dir * tj;
        float cur_v = endocast_field_w(xj);
        vec3 cur_g = endocast_gradient_w(xj);
        float g0 = length(prev_g);
        float gj = length(cur_g);
        const int subs = ENDOCAST_SUBSAMPLES + 1;
        for (int q = 1; q <= subs && alpha < u_full_opacity; ++q) {
          float u = float(q) / float(subs);
          float v = (1.0 - u) * prev_v + u * cur_v;
          float gm = (1.0 - u) * g0 + u * gj;
          float a = 1.0 - exp(-endocast_tf_density(v, gm) * step / float(subs));
          if (!(a >= 0.0)) a = 0.0;
          float w = (1.0 - alpha) * a;
          t_acc += w * (tj - step * (1.0 - u));
          n_acc += w * mix(prev_g, cur_g, u);
          alpha += w;
        }
        prev_v = cur_v;
        prev_g = cur_g;
        t_last = tj;
      }
      float t_dvr = alpha > 0.0 ? t_acc / alpha : t_last;
      float t_c = t_dvr;
      float aa = min(alpha / u_full_opacity, 1.0);
      vec3 n_c = endocast_unit_normal(-n_acc, 1.0, dir);
      bool second = false;
      if (alpha < u_full_opacity) {
        EndocastHit h2 = endocast_second_hit(eye, dir, t_last, t1);
        if (!h2.found && p >= 0.5 && endocast_left_volume(i, eye, dir, t1, exits_box, h.t, p)) return;
#if ENDOCAST_HALF_MAXIMUM
        if (h2.found && !h2.from_air) h2.t = endocast_half_maximum(eye, dir, h2.t, t_last);
#endif
        if (h2.found) {
          second = true;
          t_second_surface = h2.t;
          second_from_air = h2.from_air;
          n_second = endocast_unit_normal(endocast_gradient_w(eye + dir * h2.t), h2.from_air ? -1.0 : 1.0, dir);
          t_c = aa * t_dvr + (1.0 - aa) * h2.t;
          n_c = normalize(aa * n_c + (1.0 - aa) * n_second);
        }
      }
      t_final = p * t_c + (1.0 - p) * h.t;
      n_second = n_c;
      kind = second && aa < 0.5 ? 2 : (alpha > 0.05 ? 3 : 1);
      if (abs(t_final - h.t) > 0.25 * u_mean_spacing) endocast_put(i, 7, 1.0);
    }
#endif
  }
  vec3 x = eye + dir * t_final;
  vec3 n = p > 0.0 && length(n_second) > 0.0 ? p * n_second + (1.0 - p) * n_first : n_first;
  n = length(n) > 0.0 ? normalize(n) : -dir;
  endocast_put(i, 0, t_final);
  endocast_put(i, 1, t_initial);
  endocast_put(i, 2, t_final - t_initial);
  endocast_put(i, 3, p);
  endocast_put(i, 8, float(kind));
  for (int c = 0; c < 3; ++c) {
    endocast_put(i, 9 + c, n[c]);
    endocast_put(i, 12 + c, x[c]);
  }
#if ENDOCAST_CURVATURE
  bool use_second = p >= 0.5 && t_second_surface >= 0.0;
  vec3 xc = eye + dir * (use_second ? t_second_surface : t_initial);
  vec3 ic = endocast_index_of(xc);
  mat3 M = u_index_per_world;
  vec3 gw = transpose(M) * endocast_gpu_gradient(ic);
  mat3 hw = transpose(M) * endocast_gpu_hessian(ic) * M;
  vec3 cn; float k1; float k2; vec3 e1; vec3 e2;
  endocast_curvature(gw, hw, use_second && !second_from_air ? -1.0 : 1.0, 1e-3, cn, k1, k2, e1, e2);
  endocast_put(i, 4, k1);
  endocast_put(i, 5, k2);
#endif
}
)GLSL";
  return s + detail::resolve_features(program, features);
}

}  // namespace endocast
