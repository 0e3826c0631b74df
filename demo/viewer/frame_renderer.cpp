#include "frame_renderer.hpp"

#include <chrono>
#include <initializer_list>
#include <string>
#include <cmath>
#include <variant>

#include <glm/geometric.hpp>

#include <endocast/error.hpp>
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gpu_ray_program.hpp>

#include "procedural_textures.hpp"
#include "shading_source.hpp"

namespace endocast::viewer {

namespace {

template <class T>
class RayPassOf final : public RayPass {
public:
  explicit RayPassOf(const Volume<T>& v) : gpu_(v), fluid_(plan_from_histogram(v).fluid) {}
  void dispatch(const Camera& camera, std::uint32_t w, std::uint32_t h, const RenderParams& q, const RenderPlan& plan,
                bool baseline) override {
    gpu_.dispatch(camera, w, h, q, plan, baseline);
  }
  GLuint pixel_buffer() const override { return gpu_.pixel_buffer(); }
  GLuint volume_texture() const override { return gpu_.volume_texture(); }
  float value_scale() const override { return gpu_.value_scale(); }
  float value_offset() const override { return gpu_.value_offset(); }
  double milliseconds() const override { return gpu_.last_timing().milliseconds; }
  bool timer_query() const override { return gpu_.last_timing().timer_query; }
  const Geometry& geometry() const override { return gpu_.render_volume().geometry(); }
  glm::mat3 index_per_world() const override { return glm::mat3(gpu_.render_volume().index_per_world_matrix()); }
  float hu(const glm::dvec3& world) const override { return gpu_.render_volume().hu(world); }
  RenderBuffers read_back(std::uint32_t w, std::uint32_t h) const override { return gpu_.read_back(w, h); }
  RenderPlan plan(bool curvature) const override { return {fluid_, curvature}; }
  RenderParams resolve(const RenderParams& q) const override { return gpu_.render_volume().resolve(q); }

private:
  gl::GpuRenderer<T> gpu_;
  bool fluid_;  // from the histogram, once: tagged material present
};

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

GLuint compile_stage(GLenum stage, const std::string& source) { return gl::compile_shader(stage, source, "a viewer shader"); }

}  // namespace

std::unique_ptr<RayPass> make_ray_pass(const AnyVolume& volume) {
  return std::visit([](const auto& v) -> std::unique_ptr<RayPass> {
    using T = typename std::decay_t<decltype(v)>::value_type;
    return std::make_unique<RayPassOf<T>>(v);
  }, volume);
}

FrameRenderer::FrameRenderer(RayPass& rays) : rays_(rays) {
  glCreateVertexArrays(1, &vao_);
  glGenQueries(2, queries_);
  software_ = std::string(reinterpret_cast<const char*>(glGetString(GL_RENDERER))).find("llvmpipe") != std::string::npos;
  constexpr int vessel_size = 512;
  const std::vector<std::uint8_t> v = vessel_texture(vessel_size);
  glCreateTextures(GL_TEXTURE_2D, 1, &vessels_);
  glTextureStorage2D(vessels_, 10, GL_R8, vessel_size, vessel_size);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(vessels_, 0, 0, 0, vessel_size, vessel_size, GL_RED, GL_UNSIGNED_BYTE, v.data());
  glGenerateTextureMipmap(vessels_);
  glTextureParameteri(vessels_, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTextureParameteri(vessels_, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTextureParameteri(vessels_, GL_TEXTURE_WRAP_T, GL_REPEAT);
  glCreateTextures(GL_TEXTURE_2D, 1, &polyp_);
  glTextureStorage2D(polyp_, 1, GL_R8, 64, 64);
  glTextureParameteri(polyp_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(polyp_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(polyp_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

FrameRenderer::~FrameRenderer() {
  for (auto& [key, p] : programs_) glDeleteProgram(p);
  glDeleteQueries(2, queries_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteFramebuffers(1, &fbo_);
  glDeleteFramebuffers(1, &ao_fbo_);
  for (GLuint t : {colour_, coverage_, ao_, vessels_, polyp_, unseen_, mpr_volume_}) glDeleteTextures(1, &t);
}

void FrameRenderer::set_mpr_volume(const std::vector<float>& hu) {
  const glm::u64vec3 n = rays_.geometry().size;
  if (hu.size() != n.x * n.y * n.z) throw Error("viewer", "the MPR plane's volume does not match the ray pass's grid");
  glDeleteTextures(1, &mpr_volume_);
  glCreateTextures(GL_TEXTURE_3D, 1, &mpr_volume_);
  glTextureStorage3D(mpr_volume_, 1, GL_R16F, GLsizei(n.x), GLsizei(n.y), GLsizei(n.z));
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTextureSubImage3D(mpr_volume_, 0, 0, 0, 0, GLsizei(n.x), GLsizei(n.y), GLsizei(n.z), GL_RED, GL_FLOAT, hu.data());
  glTextureParameteri(mpr_volume_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(mpr_volume_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (const GLenum wrap : std::initializer_list<GLenum>{GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTextureParameteri(mpr_volume_, wrap, GL_CLAMP_TO_EDGE);
}

void FrameRenderer::set_unseen(const WallCoverage::UnseenGrid* grid) {
  has_unseen_ = grid != nullptr && !grid->unseen.empty();
  if (!has_unseen_) return;
  if (grid->dims != unseen_dims_) {
    glDeleteTextures(1, &unseen_);
    glCreateTextures(GL_TEXTURE_3D, 1, &unseen_);
    glTextureStorage3D(unseen_, 1, GL_R8, grid->dims.x, grid->dims.y, grid->dims.z);
    glTextureParameteri(unseen_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(unseen_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (const GLenum wrap : std::initializer_list<GLenum>{GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTextureParameteri(unseen_, wrap, GL_CLAMP_TO_EDGE);
    unseen_dims_ = grid->dims;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage3D(unseen_, 0, 0, 0, 0, grid->dims.x, grid->dims.y, grid->dims.z, GL_RED, GL_UNSIGNED_BYTE, grid->unseen.data());
  unseen_origin_ = glm::vec3(grid->origin);
  unseen_extent_ = glm::vec3(grid->dims) * float(grid->cell_mm);
}

void FrameRenderer::upload_polyp_lookup(float min_curvature, float min_roundness) {
  if (min_curvature == polyp_curvature_ && min_roundness == polyp_roundness_) return;
  const std::vector<std::uint8_t> lookup = polyp_lookup(64, 4 * min_curvature, min_curvature, min_roundness);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(polyp_, 0, 0, 0, 64, 64, GL_RED, GL_UNSIGNED_BYTE, lookup.data());
  polyp_curvature_ = min_curvature;
  polyp_roundness_ = min_roundness;
}

GLuint FrameRenderer::program_for(const Settings& s, bool ambient_occlusion_pass) {
  const std::string key = shading_key(s, ambient_occlusion_pass);
  const auto it = programs_.find(key);
  if (it != programs_.end()) return it->second;
  const std::string source = shading_source(s, ambient_occlusion_pass);
  const GLuint vs = compile_stage(GL_VERTEX_SHADER, fullscreen_vertex_source());
  GLuint fs = 0;
  try {
    fs = compile_stage(GL_FRAGMENT_SHADER, source);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    glDeleteProgram(program);
    throw Error("GLSL", "a viewer shading program does not link");
  }
  return programs_[key] = program;
}

void FrameRenderer::resize(std::uint32_t w, std::uint32_t h, std::uint32_t gw, std::uint32_t gh) {
  if (w != width_ || h != height_) {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteTextures(1, &colour_);
    glDeleteTextures(1, &coverage_);
    glCreateTextures(GL_TEXTURE_2D, 1, &colour_);
    glTextureStorage2D(colour_, 1, GL_RGBA8, GLsizei(w), GLsizei(h));
    glCreateTextures(GL_TEXTURE_2D, 1, &coverage_);
    glTextureStorage2D(coverage_, 1, GL_R8, GLsizei(w), GLsizei(h));
    glCreateFramebuffers(1, &fbo_);
    glNamedFramebufferTexture(fbo_, GL_COLOR_ATTACHMENT0, colour_, 0);
    glNamedFramebufferTexture(fbo_, GL_COLOR_ATTACHMENT1, coverage_, 0);
    const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(fbo_, 2, both);
    if (glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("OpenGL", "the frame's framebuffer is incomplete");
    width_ = w, height_ = h;
  }
  if (gw != gw_ || gh != gh_) {
    glDeleteFramebuffers(1, &ao_fbo_);
    glDeleteTextures(1, &ao_);
    glCreateTextures(GL_TEXTURE_2D, 1, &ao_);
    glTextureStorage2D(ao_, 1, GL_R16F, GLsizei(gw), GLsizei(gh));
    glTextureParameteri(ao_, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(ao_, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glCreateFramebuffers(1, &ao_fbo_);
    glNamedFramebufferTexture(ao_fbo_, GL_COLOR_ATTACHMENT0, ao_, 0);
    if (glCheckNamedFramebufferStatus(ao_fbo_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("OpenGL", "the occlusion framebuffer is incomplete");
    gw_ = gw, gh_ = gh;
  }
}

double FrameRenderer::elapsed(int query, double wall_ms) const {
  if (software_) return wall_ms;
  GLuint64 ns = 0;
  glGetQueryObjectui64v(queries_[query], GL_QUERY_RESULT, &ns);
  return double(ns) / 1e6;
}

void FrameRenderer::render(const Camera& camera, const Settings& s, std::uint32_t width, std::uint32_t height,
                           bool rays_changed) {
  if (width == 0 || height == 0) return;
  const auto scaled = [&](std::uint32_t n) { return std::max<std::uint32_t>(1, std::uint32_t(std::lround(double(n) * double(s.render_scale)))); };
  const std::uint32_t gw = scaled(width), gh = scaled(height);
  const bool new_size = gw != gw_ || gh != gh_;
  resize(width, height, gw, gh);
  times_.ray_ran = rays_changed || new_size;
  if (times_.ray_ran) {
    rays_.dispatch(camera, gw, gh, s.render_params(), rays_.plan(true), !s.cleansing);
    times_.ray = rays_.milliseconds();
    times_.ray_timer_query = rays_.timer_query();
  }
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, rays_.pixel_buffer());
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  glBindVertexArray(vao_);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);

  const bool need_ao = s.ambient_occlusion || s.buffer_view == 9;
  double t0 = now_ms();
  if (need_ao) {
    const GLuint p = program_for(s, true);
    glUseProgram(p);
    glBindFramebuffer(GL_FRAMEBUFFER, ao_fbo_);
    glViewport(0, 0, GLsizei(gw), GLsizei(gh));
    glUniform2i(glGetUniformLocation(p, "u_size"), GLint(gw), GLint(gh));
    glUniform1f(glGetUniformLocation(p, "u_radius_mm"), s.ao_radius_mm);
    glUniform1f(glGetUniformLocation(p, "u_strength"), s.ao_strength);
    const double half = 0.5 * double(camera.fov_degrees) * 3.14159265358979323846 / 180.0;
    const double px_per_radian = camera.model == Camera::Model::Fisheye ? 0.5 * gh / half : 0.5 * gh / std::tan(half);
    glUniform1f(glGetUniformLocation(p, "u_px_per_radian"), float(px_per_radian));
    glBeginQuery(GL_TIME_ELAPSED, queries_[0]);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEndQuery(GL_TIME_ELAPSED);
    glFinish();
  }
  const double t1 = now_ms();
  times_.ambient_occlusion = need_ao ? elapsed(0, t1 - t0) : 0;

  upload_polyp_lookup(s.polyp_curvature_per_mm, s.polyp_roundness);
  Settings shading = s;
  shading.unseen_tint = s.unseen_tint && has_unseen_;  // nothing tracked: no tint in the shader
  const GLuint p = program_for(shading, false);
  glUseProgram(p);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, GLsizei(width), GLsizei(height));
  auto loc = [&](const char* name) { return glGetUniformLocation(p, name); };
  glUniform2i(loc("u_size"), GLint(gw), GLint(gh));
  glUniform2i(loc("u_viewport"), GLint(width), GLint(height));
  glUniform3fv(loc("u_eye"), 1, &glm::vec3(camera.eye)[0]);
  glUniform1i(loc("u_view_mode"), s.buffer_view);
  glUniform1f(loc("u_shininess"), s.shininess);
  glUniform1f(loc("u_specular"), s.specular);
  glUniform1f(loc("u_attenuation"), s.attenuation_per_mm);
  glUniform1f(loc("u_bump"), s.bump_strength);
  glUniform1f(loc("u_noise_scale"), s.noise_scale_mm);
  glUniform1f(loc("u_vessel_scale"), s.vessel_scale_mm);
  glUniform1f(loc("u_fluid_density"), s.fluid_density_per_mm);
  glUniform1f(loc("u_polyp_range"), 4 * s.polyp_curvature_per_mm);
  glBindTextureUnit(0, ao_);
  glBindTextureUnit(1, vessels_);
  glBindTextureUnit(2, polyp_);
  const bool cleansed_plane = s.mpr_plane && s.mpr_cleansed && mpr_volume_ != 0;  // in HU: no rescale
  glBindTextureUnit(3, cleansed_plane ? mpr_volume_ : rays_.volume_texture());
  glUniform1i(loc("u_ao"), 0);
  glUniform1i(loc("u_vessels"), 1);
  glUniform1i(loc("u_polyp_lookup"), 2);
  glUniform1i(loc("u_volume"), 3);
  if (shading.unseen_tint) {
    glBindTextureUnit(4, unseen_);
    glUniform1i(loc("u_unseen"), 4);
    glUniform3fv(loc("u_unseen_origin"), 1, &unseen_origin_[0]);
    glUniform3fv(loc("u_unseen_extent"), 1, &unseen_extent_[0]);
  }
  const Geometry& g = rays_.geometry();
  const glm::mat3 m = rays_.index_per_world();
  glUniformMatrix3fv(loc("u_index_per_world"), 1, GL_FALSE, &m[0][0]);
  glUniform3fv(loc("u_origin"), 1, &glm::vec3(g.origin)[0]);
  glUniform3fv(loc("u_volume_size"), 1, &glm::vec3(g.size)[0]);
  glUniform1f(loc("u_value_scale"), cleansed_plane ? 1.0f : rays_.value_scale());
  glUniform1f(loc("u_value_offset"), cleansed_plane ? 0.0f : rays_.value_offset());
  // the MPR plane in the camera's frame: pitch about right, then yaw about up
  const glm::dvec3 f = glm::normalize(camera.direction);
  const glm::dvec3 r = glm::normalize(glm::cross(f, camera.up));
  const glm::dvec3 u = glm::cross(r, f);
  const double pitch = s.mpr_pitch_degrees * 3.14159265358979323846 / 180.0, yaw = s.mpr_yaw_degrees * 3.14159265358979323846 / 180.0;
  const glm::dvec3 n0 = f * std::cos(pitch) + u * std::sin(pitch);
  const glm::dvec3 v0 = -f * std::sin(pitch) + u * std::cos(pitch);
  const glm::dvec3 normal = n0 * std::cos(yaw) + r * std::sin(yaw);
  const glm::dvec3 pu = glm::normalize(glm::cross(v0, normal)), pv = glm::cross(normal, pu);
  const glm::vec3 centre(camera.eye + f * double(s.mpr_distance_mm));
  glUniform3fv(loc("u_mpr_centre"), 1, &centre[0]);
  glUniform3fv(loc("u_mpr_normal"), 1, &glm::vec3(normal)[0]);
  glUniform3fv(loc("u_mpr_u"), 1, &glm::vec3(pu)[0]);
  glUniform3fv(loc("u_mpr_v"), 1, &glm::vec3(pv)[0]);
  glUniform3f(loc("u_mpr_shape"), s.mpr_size_mm, s.mpr_border_mm, s.mpr_cut_mm);
  glUniform2f(loc("u_mpr_window"), s.mpr_window_hu, s.mpr_level_hu);
  glBeginQuery(GL_TIME_ELAPSED, queries_[1]);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glEndQuery(GL_TIME_ELAPSED);
  glFinish();
  times_.shading = elapsed(1, now_ms() - t1);
  times_.screen_timer_query = !software_;
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (glGetError() != GL_NO_ERROR) throw Error("OpenGL", "drawing the frame failed");
}

std::vector<std::uint8_t> FrameRenderer::read_colour() const {
  std::vector<std::uint8_t> rgba(std::size_t(width_) * height_ * 4), rgb(std::size_t(width_) * height_ * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(colour_, 0, GL_RGBA, GL_UNSIGNED_BYTE, GLsizei(rgba.size()), rgba.data());
  for (std::uint32_t y = 0; y < height_; ++y)
    for (std::uint32_t x = 0; x < width_; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(std::size_t(y) * width_ + x) * 3 + std::size_t(c)] = rgba[(std::size_t(height_ - 1 - y) * width_ + x) * 4 + std::size_t(c)];
  return rgb;
}

std::vector<std::uint8_t> FrameRenderer::read_mpr_coverage() const {
  std::vector<std::uint8_t> raw(std::size_t(width_) * height_), out(raw.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(coverage_, 0, GL_RED, GL_UNSIGNED_BYTE, GLsizei(raw.size()), raw.data());
  for (std::uint32_t y = 0; y < height_; ++y)
    std::copy_n(&raw[std::size_t(height_ - 1 - y) * width_], width_, &out[std::size_t(y) * width_]);
  return out;
}

RenderBuffers FrameRenderer::read_gbuffers() const { return rays_.read_back(gw_, gh_); }

}  // namespace endocast::viewer
