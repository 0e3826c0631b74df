#pragma once
/// @file gpu_ray_program.hpp
/// @brief The GLSL of the whole cleansing ray program for a plan: one compute shader that
/// writes the G-buffers of `CleansingRenderer` (the CPU reference) into a storage buffer.
///
/// Why a compute shader: the program needs no rasterisation (one invocation per pixel),
/// writes seventeen values per pixel (more than a fragment shader's eight colour
/// attachments would hold without packing), and runs the same on a headless EGL context and in
/// a window. The kernels inside come from the shared sources through `emit_glsl()`, and so do
/// the ray program's decisions after the first hit (`emit_ray_decisions()`, the same source as
/// the CPU renderer's, render/ray_program.hpp). What is this backend's own: the camera ray, the
/// march through the bricks, the first hit's MIP and the buffer writes (slots of
/// render/gbuffers.hpp); tests/render/gl/gpu_ray_program_test.cpp proves the frames equal to
/// the CPU reference on real GL.
///
/// What the plan leaves out is absent from the source: without fluid there is no classifier,
/// no partial-volume pass and no second search; without curvature no Hessian. Counts that shape
/// loops are compile-time constants (`#define`); everything that changes per frame is a uniform.

#include <map>
#include <string>

#include "../kernels/glsl_emitter.hpp"
#include "bricks.hpp"
#include "camera.hpp"
#include "gbuffers.hpp"
#include "ray_program.hpp"

namespace endocast {

/// The ray program's types (GLSL), then `uniform EndocastRayParams endocast_q;`: what the
/// backend's own GLSL (march, refinement, field) may use, emitted before it.
inline std::string emit_ray_types() {
  return detail::to_glsl(detail::shared::RaySources::ray_types_glsl) + "uniform EndocastRayParams endocast_q;\n";
}

/// The ray program's decisions (GLSL) for a plan's features, after the backend's functions.
/// Needs the transition classifier's unit (emit_glsl) when `cleansing`, the G-buffer defines
/// (gbuffer_glsl_defines()) and ENDOCAST_SUBSAMPLES.
inline std::string emit_ray_decisions(bool cleansing, bool levels, bool half_maximum) {
  const std::map<std::string, bool> features = {
      {"cleansing", cleansing}, {"levels", cleansing && levels}, {"half_maximum", cleansing && half_maximum}};
  using S = detail::shared::RaySources;
  std::string out;
  for (const char* unit : {S::ray_common_glsl, cleansing && levels ? S::ray_shore_glsl : "", cleansing ? S::ray_cleansing_glsl : "",
                           cleansing && half_maximum ? S::ray_half_maximum_glsl : "", cleansing ? S::ray_left_volume_glsl : "",
                           cleansing && levels ? S::ray_junction_glsl : "", S::ray_trace_glsl})
    out += detail::to_glsl(detail::resolve_when(unit, features));
  return out;
}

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
  s += gbuffer_glsl_defines();
  s += "#define ENDOCAST_REFINE_STEPS " + std::to_string(plan.refine_steps) + "\n";
  s += "#define ENDOCAST_MIP_SAMPLES " + std::to_string(plan.mip_samples) + "\n";
  s += "#define ENDOCAST_SUBSAMPLES " + std::to_string(plan.subsamples) + "\n";
  s += "#define ENDOCAST_BRICK " + std::to_string(Bricks::edge) + ".0\n";
  s += emit_glsl(k);
  s += emit_ray_types();
  // this backend's side of the shared decisions (kernels/ray_program.inl names what it supplies)
  const char* backend = R"GLSL(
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
uniform float u_max_distance;
uniform float u_mip_step;
#if ENDOCAST_LEVELS
uniform sampler3D endocast_levels;  // level height (mm) per brick; below -1e29 where none
#endif
layout(std430, binding = 0) writeonly buffer EndocastPixels { float endocast_pixels[]; };

float endocast_inf() { return uintBitsToFloat(0x7f800000u); }

vec3 endocast_index_of(vec3 w) { return u_index_per_world * (w - u_origin); }
float endocast_field_w(vec3 w) { return endocast_gpu_value(endocast_index_of(w)); }
vec3 endocast_gradient_w(vec3 w) { return transpose(u_index_per_world) * endocast_gpu_gradient(endocast_index_of(w)); }
void endocast_sample_w(vec3 w, out float v, out vec3 g) {
  v = endocast_field_w(w);
  g = endocast_gradient_w(w);
}

float endocast_refine_w(vec3 eye, vec3 dir, float iso, float sign, float tlo, float thi, float glo, float ghi) {
  vec3 oi = endocast_index_of(eye);
  vec3 di = u_index_per_world * dir;
#if ENDOCAST_ILLINOIS
  return endocast_refine_illinois(oi, di, iso, sign, tlo, thi, glo, ghi, ENDOCAST_REFINE_STEPS);
#else
  return endocast_refine_bisection(oi, di, iso, sign, tlo, thi, ENDOCAST_REFINE_STEPS);
#endif
}

// fixed steps, a brick skipped whole where its bound proves it cannot hold the crossing, refined
bool endocast_march(vec3 eye, vec3 dir, float t0, float t1, float iso, float sign, out float t_hit) {
  t_hit = 0.0;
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
        if (next > t + 0.5 * endocast_q.step) {
          t = next;
          prev_t = t;
          prev = -1.0;
          prev_known = false;
          continue;
        }
      }
    }
    float tn = min(t + endocast_q.step, t1);
    float g = sign * (endocast_gpu_value(oi + di * tn) - iso);
    if (prev < 0.0 && g >= 0.0) {
      if (!prev_known) prev = min(sign * (endocast_gpu_value(oi + di * prev_t) - iso), -1e-6);
      t_hit = endocast_refine_w(eye, dir, iso, sign, prev_t, tn, prev, g);
      return true;
    }
    prev = g;
    prev_t = tn;
    t = tn;
    prev_known = true;
  }
  return false;
}

#if ENDOCAST_LEVELS
float endocast_level_height(vec3 w) {
  vec3 b = floor(endocast_index_of(w) / ENDOCAST_BRICK);
  ivec3 nb = textureSize(endocast_levels, 0);
  if (!(all(greaterThanEqual(b, vec3(0.0))) && all(lessThan(b, vec3(nb))))) return -3.0e38;
  return texelFetch(endocast_levels, ivec3(b), 0).r;
}
#endif

#if ENDOCAST_HALF_MAXIMUM
// the samples behind a wall, taken as they are asked for
void endocast_sample_behind(vec3 eye, vec3 dir, float t, float step, int count) {}
float endocast_behind(vec3 eye, vec3 dir, float t, float step, int j) { return endocast_field_w(eye + dir * (t - step * float(j))); }
#endif

void endocast_put(uint i, int k, float v) { endocast_pixels[i * uint(ENDOCAST_PIXEL_FLOATS) + uint(k)] = v; }
)GLSL";
  const char* main = R"GLSL(
void main() {
  ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
  if (pixel.x >= u_size.x || pixel.y >= u_size.y) return;
  uint i = uint(pixel.y * u_size.x + pixel.x);
  for (int k = 0; k < ENDOCAST_PIXEL_FLOATS; ++k) endocast_put(i, k, 0.0);
  endocast_put(i, ENDOCAST_SLOT_DEPTH, endocast_inf());
  endocast_put(i, ENDOCAST_SLOT_INITIAL_DEPTH, endocast_inf());
  // the camera ray (Camera::ray)
  float aspect = float(u_size.x) / float(u_size.y);
  float sx = (2.0 * (float(pixel.x) + 0.5) / float(u_size.x) - 1.0) * aspect;
  float sy = 1.0 - 2.0 * (float(pixel.y) + 0.5) / float(u_size.y);
#if ENDOCAST_FISHEYE
  float rho = sqrt(sx * sx + sy * sy);
  if (rho > 1.0) return;
  float theta = rho * u_fov_half;
  vec3 dir = rho < 1e-12 ? u_forward : normalize(u_forward * cos(theta) + (u_right * (sx / rho) + u_up * (sy / rho)) * sin(theta));
#else
  float sc = tan(u_fov_half);
  vec3 dir = normalize(u_forward + u_right * (sx * sc) + u_up * (sy * sc));
#endif
  for (int c = 0; c < 3; ++c) endocast_put(i, ENDOCAST_SLOT_RAY_DIRECTION + c, dir[c]);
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
  bool exits_box = t1 < u_max_distance;
  float eye_hu = t1 > t0 ? endocast_field_w(eye + dir * t0) : 0.0;
  // the first hit, for a ray that starts in air, with the field and (cleansing) the MIP there
  bool first_found = false;
  float t_first = 0.0;
  float v_first = 0.0;
  vec3 g_first = vec3(0.0);
  float mip = -3.0e38;
  if (t1 > t0 && endocast_start_of(eye_hu, t0) == endocast_start_air) {
    first_found = endocast_march(eye, dir, t0, t1, endocast_q.iso, 1.0, t_first);
    if (first_found) {
      vec3 x1 = eye + dir * t_first;
      endocast_sample_w(x1, v_first, g_first);
#if ENDOCAST_CLEANSING
      vec3 inward = -endocast_unit_normal(g_first, -1.0, dir);
      for (int m = 1; m <= ENDOCAST_MIP_SAMPLES; ++m) {
        float f = endocast_field_w(x1 + inward * (float(m) * u_mip_step));
        if (f > mip) mip = f;
      }
#endif
    }
  }
  EndocastPixel px;
  endocast_trace(eye, dir, t0, t1, exits_box, eye_hu, first_found, t_first, v_first, g_first, mip, px);
  endocast_put(i, ENDOCAST_SLOT_DEPTH, px.depth);
  endocast_put(i, ENDOCAST_SLOT_INITIAL_DEPTH, px.initial_depth);
  endocast_put(i, ENDOCAST_SLOT_FLUID_DEPTH, px.fluid_depth);
  endocast_put(i, ENDOCAST_SLOT_P, px.p);
  endocast_put(i, ENDOCAST_SLOT_HIGH_INTENSITY, px.high_intensity);
  endocast_put(i, ENDOCAST_SLOT_RECONSTRUCTED, px.reconstructed);
  endocast_put(i, ENDOCAST_SLOT_TRANSITION, float(px.transition));
  for (int c = 0; c < 3; ++c) {
    endocast_put(i, ENDOCAST_SLOT_NORMAL + c, px.normal[c]);
    endocast_put(i, ENDOCAST_SLOT_POSITION + c, px.position[c]);
  }
#if ENDOCAST_CURVATURE
  if (px.curvature) {
    vec3 ic = endocast_index_of(eye + dir * px.curvature_t);
    mat3 M = u_index_per_world;
    vec3 gw = transpose(M) * endocast_gpu_gradient(ic);
    mat3 hw = transpose(M) * endocast_gpu_hessian(ic) * M;
    vec3 cn; float k1; float k2; vec3 e1; vec3 e2;
    endocast_curvature(gw, hw, px.curvature_from_high ? -1.0 : 1.0, 1e-3, cn, k1, k2, e1, e2);
    endocast_put(i, ENDOCAST_SLOT_K1, k1);
    endocast_put(i, ENDOCAST_SLOT_K2, k2);
  }
#endif
}
)GLSL";
  s += detail::resolve_features(backend, features);
  s += emit_ray_decisions(cleansing, plan.levels, plan.half_maximum);
  return s + detail::resolve_features(main, features);
}

}  // namespace endocast
