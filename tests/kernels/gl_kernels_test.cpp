// The emitted GLSL kernels, run in a compute shader on Mesa's llvmpipe through a headless EGL
// context, against the same shared source compiled as C++: 12,000 points of the phantom
// uploaded as a real 3D texture (R16 and R32F).
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/detail/random.hpp>
#include <endocast/kernels/glsl_emitter.hpp>
#include <endocast/sampling/gpu_bspline.hpp>
#include <endocast/ray/hit_search.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/ray/transition_classifier.hpp>

#include <gtest/gtest.h>

#include <cstdio>

#include "headless_gl.hpp"
#include "../small_phantom.hpp"

using namespace endocast;
using namespace endocast::test;
using vec3 = glm::vec3;

namespace {

constexpr int kOut = 28;  // floats per point
constexpr float kThreshold = -400.0f;

const char* kMain = R"(
layout(std430, binding = 0) readonly buffer Points { vec4 points[]; };
layout(std430, binding = 1) readonly buffer Dirs { vec4 dirs[]; };
layout(std430, binding = 2) writeonly buffer Results { float results[]; };
uniform int count;
uniform float threshold;
void put(uint i, int k, float v) { results[i * 28u + uint(k)] = v; }
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(count)) return;
  vec3 p = points[i].xyz;
  vec3 d = dirs[i].xyz;
  float v; vec3 g; mat3 h;
  endocast_bspline_taps(p, v, g, h);
  put(i, 0, v);
  for (int c = 0; c < 3; ++c) put(i, 1 + c, g[c]);
  put(i, 4, h[0][0]); put(i, 5, h[1][0]); put(i, 6, h[2][0]); put(i, 7, h[1][1]); put(i, 8, h[2][1]); put(i, 9, h[2][2]);
  put(i, 10, endocast_gpu_value(p));
  vec3 gg = endocast_gpu_gradient(p);
  for (int c = 0; c < 3; ++c) put(i, 11 + c, gg[c]);
  mat3 hh = endocast_gpu_hessian(p);
  put(i, 14, hh[0][0]); put(i, 15, hh[1][0]); put(i, 16, hh[2][0]); put(i, 17, hh[1][1]); put(i, 18, hh[2][1]); put(i, 19, hh[2][2]);
  vec3 n; float k1; float k2; vec3 e1; vec3 e2;
  bool ok = endocast_curvature(g, h, 1.0, 1.0, n, k1, k2, e1, e2);
  put(i, 20, ok ? 1.0 : 0.0); put(i, 21, k1); put(i, 22, k2);
  float tlo; float thi; float glo; float ghi;
  bool hit = endocast_find_crossing(p, d, 0.0, 24.0, 0.5, threshold, 1.0, tlo, thi, glo, ghi);
  put(i, 23, hit ? endocast_refine_bisection(p, d, threshold, 1.0, tlo, thi, 10) : -1.0);
  put(i, 24, hit ? endocast_refine_illinois(p, d, threshold, 1.0, tlo, thi, glo, ghi, 6) : -1.0);
  float mip = endocast_max_along(p, d, 1.0, 5);
  put(i, 25, mip);
  put(i, 26, endocast_transition_probability(mip, length(g), d.y, 250.0, 450.0, 500.0, 900.0, 0.3, 0.9, 0.5, 0.5));
  put(i, 27, hit ? 1.0 : 0.0);
}
)";

struct Worst {
  double error = 0;
  int index = -1;
  void add(double e, int i) {
    if (e > error || (std::isnan(e) && index < 0)) error = std::isnan(e) ? INFINITY : e, index = i;
  }
};

}  // namespace

class GlKernels : public ::testing::TestWithParam<bool> {};

TEST_P(GlKernels, EmittedKernelsMatchTheCpuOnThePhantom) {
  const bool float_texture = GetParam();
  PhantomParams params = small_phantom_params();
  const Phantom phantom(params);
  const Volume<std::uint16_t> volume = phantom.generate();
  Volume<float> hu(volume.geometry());
  for (std::uint64_t i = 0; i < hu.voxel_count(); ++i) hu.data()[i] = float(volume.data()[i]) - 1024.0f;

  HeadlessGl gl;
  std::printf("renderer: %s, texture %s\n", HeadlessGl::renderer().c_str(), float_texture ? "R32F" : "R16");
  GlslRequest request;
  request.bspline_taps = request.gpu_value = request.gpu_gradient = request.gpu_hessian = true;
  request.curvature = request.hit_search = request.transition_classifier = true;
  const std::string source = "#version 450\nlayout(local_size_x = 64) in;\n" + emit_glsl(request) + kMain;
  const GLuint program = compile_compute(source);

  const auto n = volume.size();
  GLuint texture = 0;
  glCreateTextures(GL_TEXTURE_3D, 1, &texture);
  glTextureStorage3D(texture, 1, float_texture ? GL_R32F : GL_R16, GLsizei(n.x), GLsizei(n.y), GLsizei(n.z));
  if (float_texture)
    glTextureSubImage3D(texture, 0, 0, 0, 0, GLsizei(n.x), GLsizei(n.y), GLsizei(n.z), GL_RED, GL_FLOAT, hu.data());
  else
    glTextureSubImage3D(texture, 0, 0, 0, 0, GLsizei(n.x), GLsizei(n.y), GLsizei(n.z), GL_RED, GL_UNSIGNED_SHORT, volume.data());
  for (GLenum wrap : {GLenum(GL_TEXTURE_WRAP_S), GLenum(GL_TEXTURE_WRAP_T), GLenum(GL_TEXTURE_WRAP_R)}) glTextureParameteri(texture, wrap, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glBindTextureUnit(0, texture);

  // points: near the colon wall (where surfaces are), anywhere, at half-voxel positions, and
  // beyond the borders
  detail::Random rng(21);
  const int count = 12000;
  std::vector<glm::vec4> points, dirs;
  for (int i = 0; i < count; ++i) {
    glm::dvec3 p;
    if (i % 4 == 0) {
      p = glm::dvec3(rng.uniform(-3, double(n.x) + 2), rng.uniform(-3, double(n.y) + 2), rng.uniform(-3, double(n.z) + 2));
    } else {
      const glm::dvec3 c = phantom.centreline(rng.uniform(0.05, 0.95));
      p = volume.geometry().world_to_index(c + glm::dvec3(rng.uniform(-25, 25), rng.uniform(-25, 25), rng.uniform(-5, 5)));
    }
    if (i % 10 == 1) p = glm::floor(p) + 0.5;
    points.emplace_back(glm::vec3(p), 0.0f);
    const glm::dvec3 d = glm::normalize(glm::dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    dirs.emplace_back(glm::vec3(d), 0.0f);
  }
  const GLuint pb = storage_buffer(points, 0), db = storage_buffer(dirs, 1);
  const GLuint rb = storage_buffer(std::vector<float>(std::size_t(count) * kOut, -7.0f), 2);
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "endocast_volume"), 0);
  glUniform1f(glGetUniformLocation(program, "endocast_value_scale"), float_texture ? 1.0f : 65535.0f);
  glUniform1f(glGetUniformLocation(program, "endocast_value_offset"), float_texture ? 0.0f : -1024.0f);
  glUniform1i(glGetUniformLocation(program, "count"), count);
  glUniform1f(glGetUniformLocation(program, "threshold"), kThreshold);
  glDispatchCompute(GLuint((count + 63) / 64), 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  const std::vector<float> r = read_buffer<float>(rb, std::size_t(count) * kOut);
  ASSERT_EQ(glGetError(), GLenum(GL_NO_ERROR));

  const CubicBSplineSampler<float, float> taps(hu);
  const GpuBSplineSampler<float, float> gpu(hu, 0);
  auto field = [&](const vec3& q) { return gpu.value(q); };
  Worst value, gradient, hessian, gpu_value, gpu_gradient, gpu_hessian, k, t_bisect, t_illinois, mip, prob;
  int hit_mismatch = 0, curvature_mismatch = 0, curvature_compared = 0;
  for (int i = 0; i < count; ++i) {
    const float* o = &r[std::size_t(i) * kOut];
    const vec3 p = vec3(points[std::size_t(i)]), d = vec3(dirs[std::size_t(i)]);
    const auto c = taps.derivatives(p);
    const auto gd = gpu.sample(p);
    const float scale = 1.0f;  // errors in HU (per voxel, per voxel^2)
    value.add(std::abs(o[0] - c.value) / scale, i);
    gpu_value.add(std::abs(o[10] - gd.value) / scale, i);
    const float hs[6] = {c.hessian[0][0], c.hessian[1][0], c.hessian[2][0], c.hessian[1][1], c.hessian[2][1], c.hessian[2][2]};
    const float gs[6] = {gd.hessian[0][0], gd.hessian[1][0], gd.hessian[2][0], gd.hessian[1][1], gd.hessian[2][1], gd.hessian[2][2]};
    for (int a = 0; a < 3; ++a) {
      gradient.add(std::abs(o[1 + a] - c.gradient[a]) / scale, i);
      gpu_gradient.add(std::abs(o[11 + a] - gd.gradient[a]) / scale, i);
    }
    for (int a = 0; a < 6; ++a) {
      hessian.add(std::abs(o[4 + a] - hs[a]) / scale, i);
      gpu_hessian.add(std::abs(o[14 + a] - gs[a]) / scale, i);
    }
    const auto kc = curvature(c.gradient, c.hessian, Orientation::FromLow, 1.0f);
    if (kc.valid != (o[20] > 0.5f)) ++curvature_mismatch;
    if (kc.valid && glm::length(c.gradient) > 20.0f) {
      ++curvature_compared;
      k.add(std::max(std::abs(o[21] - kc.k1), std::abs(o[22] - kc.k2)), i);
    }
    const auto b = find_crossing(field, p, d, 0.0f, 24.0f, 0.5f, kThreshold, Crossing::Rising);
    if (b.found != (o[27] > 0.5f)) {
      ++hit_mismatch;
    } else if (b.found) {
      t_bisect.add(std::abs(o[23] - refine_crossing(field, p, d, kThreshold, Crossing::Rising, b, Refinement::Bisection, 10)), i);
      t_illinois.add(std::abs(o[24] - refine_crossing(field, p, d, kThreshold, Crossing::Rising, b, Refinement::Illinois, 6)), i);
    }
    const float m = max_along(field, p, d, 1.0f, 5);
    mip.add(std::abs(o[25] - m), i);
    prob.add(std::abs(o[26] - transition_probability(m, glm::length(c.gradient), d.y, TransitionParams::paper())), i);
  }
  auto report = [&](const char* name, const Worst& w, double tolerance) {
    std::printf("  %-24s worst %.3g (point %d), tolerance %.3g\n", name, w.error, w.index, tolerance);
    EXPECT_LE(w.error, tolerance) << name << " at point " << w.index << " (" << points[std::size_t(std::max(w.index, 0))].x
                                  << ", " << points[std::size_t(std::max(w.index, 0))].y << ", "
                                  << points[std::size_t(std::max(w.index, 0))].z << ")";
  };
  // Tolerances in HU (per voxel, per voxel^2), against intensities up to about 2000 HU:
  // - taps: float sums of 64 terms in another order: about 1e-7 of 2000 HU per term;
  // - GPU formulation: llvmpipe turns (p + 0.5) / n into texture coordinates in float, which
  //   moves each fetch by up to n * 2^-24 voxel, times gradients of up to 1000 HU per voxel;
  // - bisection: where a midpoint lies within rounding of the threshold the two sides may keep
  //   different halves once: at most the final bracket, 0.5 / 2^10 voxel;
  // - p: a linear function of the cues in float.
  report("taps value (HU)", value, 2e-3);
  report("taps gradient", gradient, 2e-3);
  report("taps hessian", hessian, 3e-3);
  report("gpu value (HU)", gpu_value, 1e-2);
  report("gpu gradient", gpu_gradient, 1e-2);
  report("gpu hessian", gpu_hessian, 3e-2);
  report("curvature k1, k2 (1/voxel)", k, 1e-4);
  report("hit t, bisection (voxel)", t_bisect, 0.5 / 1024 + 1e-5);
  report("hit t, illinois (voxel)", t_illinois, 1e-3);
  report("max along (HU)", mip, 1e-2);
  report("transition p", prob, 1e-4);
  std::printf("  curvature compared at %d points, validity differs at %d; hit found differs on %d of %d rays\n",
              curvature_compared, curvature_mismatch, hit_mismatch, count);
  EXPECT_LE(curvature_mismatch, count / 1000);  // |g| within rounding of the threshold
  EXPECT_LE(hit_mismatch, count / 200);         // a sample within rounding of the threshold
  glDeleteBuffers(1, &pb);
  glDeleteBuffers(1, &db);
  glDeleteBuffers(1, &rb);
  glDeleteTextures(1, &texture);
  glDeleteProgram(program);
}

INSTANTIATE_TEST_SUITE_P(Textures, GlKernels, ::testing::Values(false, true),
                         [](const auto& test_info) { return test_info.param ? std::string("R32F") : std::string("R16"); });
