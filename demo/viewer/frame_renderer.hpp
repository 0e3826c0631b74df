#pragma once
// The viewer's frame on the current OpenGL 4.5 context: the library's GPU ray program fills the
// G-buffers (a storage buffer, read in place), then the ambient occlusion pass and the deferred
// shading pass draw into an offscreen colour texture that the window shows (or a PNG keeps).
// Each pass is timed. The shading programs are compiled per set of effects, so a switched-off
// effect is absent from the shader.

#include <glad/gl.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <endocast/mesh/wall_coverage.hpp>
#include <endocast/render/camera.hpp>
#include <endocast/render/gbuffers.hpp>
#include <endocast/render/params.hpp>
#include <endocast/volume.hpp>

#include "viewer_settings.hpp"

namespace endocast::viewer {

/// The ray program over one volume, whatever its voxel type.
class RayPass {
public:
  virtual ~RayPass() = default;
  virtual void dispatch(const Camera& camera, std::uint32_t w, std::uint32_t h, const RenderParams& q, const RenderPlan& plan,
                        bool baseline) = 0;
  [[nodiscard]] virtual GLuint pixel_buffer() const = 0;
  [[nodiscard]] virtual GLuint volume_texture() const = 0;
  [[nodiscard]] virtual float value_scale() const = 0;
  [[nodiscard]] virtual float value_offset() const = 0;
  [[nodiscard]] virtual double milliseconds() const = 0;
  [[nodiscard]] virtual bool timer_query() const = 0;
  [[nodiscard]] virtual const Geometry& geometry() const = 0;
  [[nodiscard]] virtual glm::mat3 index_per_world() const = 0;
  /// Field in HU at a world point (for collisions).
  [[nodiscard]] virtual float hu(const glm::dvec3& world) const = 0;
  [[nodiscard]] virtual RenderPlan plan(bool curvature) const = 0;
  /// The parameters with what is derived from the volume filled in (as the ray program takes them).
  [[nodiscard]] virtual RenderParams resolve(const RenderParams& q) const = 0;
  [[nodiscard]] virtual RenderBuffers read_back(std::uint32_t w, std::uint32_t h) const = 0;
};
std::unique_ptr<RayPass> make_ray_pass(const AnyVolume& volume);

/// Milliseconds per pass of the last frame: GL timer queries on a GPU, the wall clock around
/// glFinish on Mesa's llvmpipe (whose timer queries are wrong).
struct PassTimes {
  double ray = 0, ambient_occlusion = 0, shading = 0;
  bool ray_timer_query = false, screen_timer_query = false;
  bool ray_ran = false;  // false: the G-buffers of the previous frame were reused
};

class FrameRenderer {
public:
  explicit FrameRenderer(RayPass& rays);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  /// Renders a width x height frame. The ray program runs only when `rays_changed` or the
  /// G-buffer size changed; shading changes alone reuse the G-buffers.
  void render(const Camera& camera, const Settings& s, std::uint32_t width, std::uint32_t height, bool rays_changed);

  [[nodiscard]] GLuint framebuffer() const noexcept { return fbo_; }
  [[nodiscard]] const PassTimes& times() const noexcept { return times_; }
  [[nodiscard]] std::uint32_t gbuffer_width() const noexcept { return gw_; }
  [[nodiscard]] std::uint32_t gbuffer_height() const noexcept { return gh_; }
  /// The last frame as RGB rows from the top.
  [[nodiscard]] std::vector<std::uint8_t> read_colour() const;
  /// Where the last frame drew the MPR plane (255) as grey rows from the top.
  [[nodiscard]] std::vector<std::uint8_t> read_mpr_coverage() const;
  /// The G-buffers of the last frame, read back.
  [[nodiscard]] RenderBuffers read_gbuffers() const;
  /// The share of each cell's wall not yet seen, to tint (Settings::unseen_tint); nullptr: none,
  /// and the tint is left out of the shader.
  void set_unseen(const WallCoverage::UnseenGrid* grid);
  /// The volume the MPR plane shows instead of the ray program's while Settings::mpr_cleansed is
  /// on: HU per voxel on the ray pass's grid (x fastest).
  void set_mpr_volume(const std::vector<float>& hu);
  [[nodiscard]] bool has_mpr_volume() const noexcept { return mpr_volume_ != 0; }

private:
  GLuint program_for(const Settings& s, bool ambient_occlusion_pass);
  void resize(std::uint32_t w, std::uint32_t h, std::uint32_t gw, std::uint32_t gh);
  void upload_polyp_lookup(float min_curvature, float min_roundness);
  [[nodiscard]] double elapsed(int query, double wall_ms) const;

  RayPass& rays_;
  std::map<std::string, GLuint> programs_;
  GLuint vao_ = 0, fbo_ = 0, colour_ = 0, coverage_ = 0, ao_fbo_ = 0, ao_ = 0, vessels_ = 0, polyp_ = 0;
  GLuint queries_[2] = {0, 0};
  GLuint unseen_ = 0;
  GLuint mpr_volume_ = 0;  // the cleansed volume in HU (R16F), 0: none
  glm::ivec3 unseen_dims_{0};
  glm::vec3 unseen_origin_{0.0f}, unseen_extent_{1.0f};
  bool has_unseen_ = false;
  bool software_ = false;
  std::uint32_t width_ = 0, height_ = 0, gw_ = 0, gh_ = 0;
  float polyp_curvature_ = -1, polyp_roundness_ = -1;
  PassTimes times_;
};

}  // namespace endocast::viewer
