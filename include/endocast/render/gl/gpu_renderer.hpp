#pragma once
/// @file render/gl/gpu_renderer.hpp
/// @brief Runs the emitted ray program (gpu_ray_program.hpp) on the current OpenGL 4.5 context:
/// uploads the volume as a 3D texture (R16 for uint16, R32F otherwise) and the skipping bricks,
/// compiles one program per plan (cached), dispatches, and reads the G-buffers back.
/// A failing compile reports the log and the emitted source lines around the error.

#include <glad/gl.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "../../error.hpp"
#include "../gbuffers.hpp"
#include "../gpu_ray_program.hpp"
#include "../params.hpp"
#include "../ray_program.hpp"
#include "../render_volume.hpp"

namespace endocast::gl {

/// Compiles one shader stage; on failure throws `Error` naming `what`, with the log and the
/// source lines around each line the log names.
inline GLuint compile_shader(GLenum stage, const std::string& source, const std::string& what) {
  const GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    GLsizei written = 0;
    glGetShaderInfoLog(shader, length, &written, log.data());
    log.resize(static_cast<std::size_t>(std::max(written, 0)));  // no terminating NUL inside the message
    glDeleteShader(shader);
    std::vector<std::string> lines;
    std::istringstream in(source);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::string context;
    const std::regex where(R"((\d+)[:(](\d+))");  // Mesa, glslang "0:12", NVIDIA "0(12)"
    for (std::sregex_iterator it(log.begin(), log.end(), where), end; it != end; ++it) {
      const int line = std::stoi((*it)[2]);
      for (int k = std::max(1, line - 2); k <= std::min<int>(int(lines.size()), line + 2); ++k)
        context += std::to_string(k) + (k == line ? " > " : "   ") + lines[std::size_t(k - 1)] + "\n";
      context += "...\n";
      if (context.size() > 4000) break;
    }
    throw Error("GLSL", what + " does not compile:\n" + log + "\n" + context);
  }
  return shader;
}

/// Compiles and links a compute program; failures as compile_shader().
inline GLuint compile_compute(const std::string& source) {
  const GLuint shader = compile_shader(GL_COMPUTE_SHADER, source, "the emitted program");
  GLint ok = 0;
  const GLuint program = glCreateProgram();
  glAttachShader(program, shader);
  glLinkProgram(program);
  glDeleteShader(shader);
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    glDeleteProgram(program);
    throw Error("GLSL", "the emitted program does not link");
  }
  return program;
}

/// How long the last frame took, and how it was measured.
struct GpuTiming {
  double milliseconds = 0;
  bool timer_query = false;  ///< GL_TIME_ELAPSED (real GPUs) or wall clock around glFinish (llvmpipe)
};

/// The GPU ray program over one volume. Needs a current context (HeadlessContext or a window's).
template <class T>
class GpuRenderer {
public:
  template <class V>
  explicit GpuRenderer(const V& volume, unsigned threads = 0) : vol_(volume, threads) {
    if (!glDispatchCompute) throw Error("OpenGL", "no current OpenGL 4.5 context");
    const auto v = const_view(volume);
    const glm::u64vec3 n = v.size();
    GLint max3d = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3d);
    if (n.x > std::uint64_t(max3d) || n.y > std::uint64_t(max3d) || n.z > std::uint64_t(max3d))
      throw Error("OpenGL", "volume exceeds GL_MAX_3D_TEXTURE_SIZE (" + std::to_string(max3d) + ")");
    glCreateTextures(GL_TEXTURE_3D, 1, &volume_);
    const auto w = GLsizei(n.x), h = GLsizei(n.y), d = GLsizei(n.z);
    if constexpr (std::is_same_v<T, std::uint16_t>) {
      glTextureStorage3D(volume_, 1, GL_R16, w, h, d);
      glTextureSubImage3D(volume_, 0, 0, 0, 0, w, h, d, GL_RED, GL_UNSIGNED_SHORT, v.data());
      value_scale_ = 65535.0f * float(v.rescale().slope);
    } else {
      std::vector<float> f(static_cast<std::size_t>(v.voxel_count()));
      for (std::size_t i = 0; i < f.size(); ++i) f[i] = float(v.data()[i]);
      glTextureStorage3D(volume_, 1, GL_R32F, w, h, d);
      glTextureSubImage3D(volume_, 0, 0, 0, 0, w, h, d, GL_RED, GL_FLOAT, f.data());
      value_scale_ = float(v.rescale().slope);
    }
    value_offset_ = float(v.rescale().intercept);
    for (GLenum wrap : {GLenum(GL_TEXTURE_WRAP_S), GLenum(GL_TEXTURE_WRAP_T), GLenum(GL_TEXTURE_WRAP_R)}) glTextureParameteri(volume_, wrap, GL_CLAMP_TO_EDGE);
    glTextureParameteri(volume_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(volume_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    const Bricks& bricks = vol_.bricks();
    const glm::u64vec3 nb = bricks.grid();
    for (int k = 0; k < 2; ++k) {
      GLuint& tex = k == 0 ? brick_max_ : brick_min_;
      glCreateTextures(GL_TEXTURE_3D, 1, &tex);
      glTextureStorage3D(tex, 1, GL_R32F, GLsizei(nb.x), GLsizei(nb.y), GLsizei(nb.z));
      glTextureSubImage3D(tex, 0, 0, 0, 0, GLsizei(nb.x), GLsizei(nb.y), GLsizei(nb.z), GL_RED, GL_FLOAT,
                          (k == 0 ? bricks.max() : bricks.min()).data());
      glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    glCreateBuffers(1, &pixels_);
    glGenQueries(1, &query_);
    if (glGetError() != GL_NO_ERROR) throw Error("OpenGL", "uploading the volume failed (out of GPU memory?)");
  }
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(GpuRenderer)

  ~GpuRenderer() {
    for (auto& [key, program] : programs_) glDeleteProgram(program);
    if (levels_) glDeleteTextures(1, &levels_);
    glDeleteTextures(1, &volume_);
    glDeleteTextures(1, &brick_max_);
    glDeleteTextures(1, &brick_min_);
    glDeleteBuffers(1, &pixels_);
    glDeleteQueries(1, &query_);
  }
  GpuRenderer(const GpuRenderer&) = delete;
  GpuRenderer& operator=(const GpuRenderer&) = delete;

  /// Runs the ray program and leaves the G-buffers on the GPU, in `pixel_buffer()`:
  /// `gpu_pixel_floats` floats per pixel (slots: render/gbuffers.hpp), rows from the top.
  /// This is what a renderer that shades on the GPU (the viewer) calls; `render` reads back.
  void dispatch(const Camera& camera, std::uint32_t width, std::uint32_t height, const RenderParams& params,
                const RenderPlan& plan, bool baseline = false) {
    camera.validate();
    params.validate();
    const RenderParams q = vol_.resolve(params);  // the derived defaults, exactly as the CPU takes them
    if (width == 0 || height == 0 || width > 16384 || height > 16384)
      throw Error("render", "image size " + std::to_string(width) + " x " + std::to_string(height) + " is invalid");
    GpuPlan gp{plan.fluid, plan.curvature, baseline, camera.model, q.refinement, q.refine_steps, q.classifier.mip_samples,
               q.subsamples};
    gp.levels = q.classifier.mode == ClassifierMode::Levels;
    gp.half_maximum = q.half_maximum_wall;
    const bool levels = plan.fluid && !baseline && gp.levels;
    if (levels) upload_levels(q.gravity);
    const GLuint program = program_for(gp);
    const std::size_t n = std::size_t(width) * height;
    if (n != buffer_pixels_) {
      glNamedBufferData(pixels_, GLsizeiptr(n * gpu_pixel_floats * sizeof(float)), nullptr, GL_DYNAMIC_READ);
      buffer_pixels_ = n;
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, pixels_);
    glUseProgram(program);
    glBindTextureUnit(0, volume_);
    glBindTextureUnit(1, brick_max_);
    glBindTextureUnit(2, brick_min_);
    if (levels) glBindTextureUnit(3, levels_);
    auto loc = [&](const char* name) { return glGetUniformLocation(program, name); };
    glUniform1i(loc("endocast_volume"), 0);
    glUniform1i(loc("endocast_brick_max"), 1);
    glUniform1i(loc("endocast_brick_min"), 2);
    if (levels) glUniform1i(loc("endocast_levels"), 3);
    const double level_spacing = levels ? vol_.levels_spacing(vol_.tagging(q.gravity)) : vol_.mean_spacing();
    set_ray_params(program, ray_params<GpuRayParams>(q, vol_.mean_spacing(), level_spacing));
    glUniform1f(loc("endocast_value_scale"), value_scale_);
    glUniform1f(loc("endocast_value_offset"), value_offset_);
    const glm::vec3 f(glm::normalize(camera.direction));
    const glm::vec3 r = glm::normalize(glm::cross(f, glm::vec3(camera.up)));
    const glm::vec3 u = glm::cross(r, f);
    glUniform3fv(loc("u_eye"), 1, &glm::vec3(camera.eye)[0]);
    glUniform3fv(loc("u_forward"), 1, &f[0]);
    glUniform3fv(loc("u_right"), 1, &r[0]);
    glUniform3fv(loc("u_up"), 1, &u[0]);
    glUniform1f(loc("u_fov_half"), float(0.5 * camera.fov_degrees * 3.14159265358979323846 / 180.0));
    glUniform2i(loc("u_size"), GLint(width), GLint(height));
    const glm::mat3 m(vol_.index_per_world_matrix());
    glUniformMatrix3fv(loc("u_index_per_world"), 1, GL_FALSE, &m[0][0]);
    glUniform3fv(loc("u_origin"), 1, &glm::vec3(vol_.geometry().origin)[0]);
    const glm::vec3 hi = glm::vec3(vol_.geometry().size) - glm::vec3(1.0f);
    glUniform3fv(loc("u_box_hi"), 1, &hi[0]);
    glUniform1f(loc("u_max_distance"), float(q.max_distance_mm));
    glUniform1f(loc("u_mip_step"), float(q.classifier.mip_step_mm));
    glFinish();
    const auto t0 = std::chrono::steady_clock::now();
    glBeginQuery(GL_TIME_ELAPSED, query_);
    glDispatchCompute((width + 7) / 8, (height + 7) / 8, 1);
    glEndQuery(GL_TIME_ELAPSED);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    glFinish();
    const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    GLuint64 ns = 0;
    glGetQueryObjectui64v(query_, GL_QUERY_RESULT, &ns);
    // llvmpipe answers timer queries with wrong numbers: use the wall clock there
    const bool software = std::string(reinterpret_cast<const char*>(glGetString(GL_RENDERER))).find("llvmpipe") != std::string::npos;
    timing_ = software || ns == 0 ? GpuTiming{wall, false} : GpuTiming{double(ns) / 1e6, true};
    if (glGetError() != GL_NO_ERROR) throw Error("OpenGL", "the ray program failed to run");
  }

  /// The same frame as CleansingRenderer::render (render/cleansing_renderer.hpp), on the GPU.
  RenderBuffers render(const Camera& camera, std::uint32_t width, std::uint32_t height, const RenderParams& q,
                       const RenderPlan& plan, bool baseline = false) {
    dispatch(camera, width, height, q, plan, baseline);
    return read_back(width, height);
  }

  /// The G-buffers of the last `dispatch` of a width x height frame, read back.
  [[nodiscard]] RenderBuffers read_back(std::uint32_t width, std::uint32_t height) const {
    const std::size_t n = std::size_t(width) * height;
    if (n != buffer_pixels_) throw Error("OpenGL", "read_back: no frame of that size was dispatched");
    std::vector<float> raw(n * gpu_pixel_floats);
    glGetNamedBufferSubData(pixels_, 0, GLsizeiptr(raw.size() * sizeof(float)), raw.data());
    if (glGetError() != GL_NO_ERROR) throw Error("OpenGL", "reading the G-buffers back failed");
    RenderBuffers b;
    b.resize(width, height);
    auto at = [](GBufferSlot slot) { return std::size_t(slot); };
    for (std::size_t i = 0; i < n; ++i) {
      const float* o = &raw[i * gpu_pixel_floats];
      b.depth[i] = o[at(GBufferSlot::Depth)], b.initial_depth[i] = o[at(GBufferSlot::InitialDepth)];
      b.fluid_depth[i] = o[at(GBufferSlot::FluidDepth)], b.p[i] = o[at(GBufferSlot::P)];
      b.k1[i] = o[at(GBufferSlot::K1)], b.k2[i] = o[at(GBufferSlot::K2)];
      b.high_intensity[i] = o[at(GBufferSlot::HighIntensity)], b.reconstructed[i] = o[at(GBufferSlot::Reconstructed)];
      b.transition[i] = std::uint8_t(o[at(GBufferSlot::Transition)]);
      const float* nrm = o + at(GBufferSlot::Normal);
      const float* pos = o + at(GBufferSlot::Position);
      b.normal[i] = glm::vec3(nrm[0], nrm[1], nrm[2]);
      b.position[i] = glm::vec3(pos[0], pos[1], pos[2]);
    }
    return b;
  }

  [[nodiscard]] const GpuTiming& last_timing() const noexcept { return timing_; }
  /// The storage buffer `dispatch` writes (binding it is the caller's business).
  [[nodiscard]] GLuint pixel_buffer() const noexcept { return pixels_; }
  /// The volume as a 3D texture (R16 or R32F, linear filtering, clamped); stored value times
  /// `value_scale()` plus `value_offset()` is HU.
  [[nodiscard]] GLuint volume_texture() const noexcept { return volume_; }
  [[nodiscard]] float value_scale() const noexcept { return value_scale_; }
  [[nodiscard]] float value_offset() const noexcept { return value_offset_; }
  /// What this renderer reads of its volume: geometry, bricks, tagging, derived parameters.
  [[nodiscard]] const RenderVolume<T>& render_volume() const noexcept { return vol_; }

private:
  using GpuRayParams = detail::shared::RaySources::EndocastRayParams;

  // the shared decisions' knobs (kernels/ray_types.inl), as the uniform struct endocast_q
  static void set_ray_params(GLuint program, const GpuRayParams& p) {
    auto set = [&](const char* name, float v) { glUniform1f(glGetUniformLocation(program, (std::string("endocast_q.") + name).c_str()), v); };
    set("iso", p.iso), set("second_iso", p.second_iso), set("step", p.step), set("mean_spacing", p.mean_spacing);
    set("tissue", p.tissue), set("edge_width", p.edge_width), set("wall_cap", p.wall_cap);
    set("film_lo", p.film_lo), set("film_hi", p.film_hi), set("level_tolerance", p.level_tolerance);
    set("mip_lo", p.mip_lo), set("mip_hi", p.mip_hi), set("gradient_lo", p.gradient_lo), set("gradient_hi", p.gradient_hi);
    set("align_lo", p.align_lo), set("align_hi", p.align_hi), set("w_gradient", p.w_gradient), set("w_gravity", p.w_gravity);
    set("decide_lo", p.decide_lo), set("decide_hi", p.decide_hi);
    glUniform1i(glGetUniformLocation(program, "endocast_q.k"), p.k);
    set("pv_step", p.pv_step), set("tf_centre", p.tf_centre), set("tf_half_width", p.tf_half_width);
    set("tf_gradient_lo", p.tf_gradient_lo), set("tf_gradient_hi", p.tf_gradient_hi);
    set("tf_opacity", p.tf_opacity), set("full_opacity", p.full_opacity), set("level_sigma", p.level_sigma);
    set("junction_normals", p.junction_normals);
    glUniform3fv(glGetUniformLocation(program, "endocast_q.gravity_up"), 1, &p.gravity_up[0]);
  }

  // the level map of the tagging along `gravity`, uploaded once per gravity
  void upload_levels(const glm::dvec3& gravity) {
    const glm::dvec3 g = glm::normalize(gravity);
    if (levels_ && glm::length(g - levels_gravity_) < 1e-9) return;
    const TaggingMeasurement& m = vol_.tagging(g);
    std::vector<float> heights(m.brick_level_mm.size());
    for (std::size_t i = 0; i < heights.size(); ++i)
      heights[i] = std::isnan(m.brick_level_mm[i]) ? -3.0e38f : m.brick_level_mm[i];  // the program's "none"
    if (levels_) glDeleteTextures(1, &levels_);
    glCreateTextures(GL_TEXTURE_3D, 1, &levels_);
    const glm::u64vec3 nb = m.brick_grid;
    glTextureStorage3D(levels_, 1, GL_R32F, GLsizei(nb.x), GLsizei(nb.y), GLsizei(nb.z));
    glTextureSubImage3D(levels_, 0, 0, 0, 0, GLsizei(nb.x), GLsizei(nb.y), GLsizei(nb.z), GL_RED, GL_FLOAT, heights.data());
    glTextureParameteri(levels_, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(levels_, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    levels_gravity_ = g;
    if (glGetError() != GL_NO_ERROR) throw Error("OpenGL", "uploading the fluid level map failed");
  }

  GLuint program_for(const GpuPlan& plan) {
    const auto it = programs_.find(plan.key());
    if (it != programs_.end()) return it->second;
    return programs_[plan.key()] = compile_compute(emit_ray_program(plan));
  }

  RenderVolume<T> vol_;  // geometry, skipping bricks and tagging, as the CPU reference has them
  GLuint volume_ = 0, brick_max_ = 0, brick_min_ = 0, pixels_ = 0, query_ = 0, levels_ = 0;
  glm::dvec3 levels_gravity_{0.0};
  float value_scale_ = 1, value_offset_ = 0;
  std::size_t buffer_pixels_ = 0;
  std::map<std::string, GLuint> programs_;
  GpuTiming timing_;
};

}  // namespace endocast::gl
