#pragma once
/// @file cleansing_renderer.hpp
/// @brief The paper's cleansing ray program on the CPU (sections 3.1-3.4 of Russ et al. 2010):
/// the reference renderer with G-buffers.
///
/// Per ray, in world mm from the eye:
///  1. the first iso-surface at `iso_hu` (air -> soft tissue): a fixed-step march over the
///     approximating tricubic B-spline, skipping bricks whose dilated maximum is below the
///     threshold, then hitpoint refinement (bisection, 10 steps, by default);
///  2. the air/fluid transition probability p at the hit (MIP of n samples behind the surface,
///     gradient magnitude, alignment with gravity; transition_classifier.hpp);
///  3. where p > 0, the partial-volume pass: direct volume rendering through a parametric 2D
///     transfer function on intensity and gradient magnitude, s = floor(k |N.D|) tricubic
///     samples with `subsamples` linear sub-samples between successive ones, ending at full
///     opacity or after s steps;
///  4. then the second, inverted iso-surface (fluid -> tissue, falling through
///     `second_iso_hu`) from the last sample, with refinement;
///  5. composition: depth_c = A * depth_dvr + (1 - A) * depth_second (rule 1), final = p *
///     depth_c + (1 - p) * depth_initial (rule 2), and the reconstructed-area mask (rule 3).
/// An eye in fluid starts with step 4; an eye in tissue gives depth 0 and `EyeInTissue`.
/// A plan without fluid (`RenderPlan::fluid == false`) compiles steps 2-4 out.
/// Outputs do not depend on the number of threads: every pixel is computed by the same code.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../detail/parallel.hpp"
#include "../error.hpp"
#include "../ray/bisect_crossings.hpp"
#include "../ray/hit_search.hpp"
#include "../sampling/cubic_bspline.hpp"
#include "../sampling/cubic_bspline_batch.hpp"
#include "../sampling/curvature.hpp"
#include "../volume.hpp"
#include "camera.hpp"
#include "gbuffers.hpp"
#include "params.hpp"
#include "ray_program.hpp"
#include "render_volume.hpp"

namespace endocast {

/// The CPU cleansing renderer over a volume (see the file comment).
template <class T>
class CleansingRenderer {
public:
  static constexpr std::uint64_t brick = Bricks::edge;

  template <class V>
  explicit CleansingRenderer(const V& volume, unsigned threads = 0) : vol_(volume, threads) {}
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(CleansingRenderer)

  /// Renders a frame with cleansing (or, with `baseline`, the plain first iso-surface).
  [[nodiscard]] RenderBuffers render(const Camera& camera, std::uint32_t width, std::uint32_t height,
                                     const RenderParams& params, const RenderPlan& plan, bool baseline = false,
                                     unsigned threads = 0) const {
    camera.validate();
    params.validate();
    if (width == 0 || height == 0 || width > 16384 || height > 16384)
      throw Error("render", "image size " + std::to_string(width) + " x " + std::to_string(height) + " is invalid");
    Frame q;
    static_cast<RenderParams&>(q) = resolve(params);
    const bool second = plan.fluid && !baseline;
    if (q.skip_empty_space) {
      q.rising = brick_distances(float(q.iso_hu), Crossing::Rising);
      if (second) q.falling = brick_distances(float(q.second_iso_hu), Crossing::Falling);
    }
    const bool levels_mode = q.classifier.mode == ClassifierMode::Levels;
    const TaggingMeasurement* levels = second && levels_mode ? &tagging(q.gravity) : nullptr;
    RenderBuffers out;
    out.resize(width, height);
    if (!second) render_all<RayFeatures<false, false, false>>(camera, q, out, threads, plan.curvature, nullptr);
    else if (levels_mode && q.half_maximum_wall) render_all<RayFeatures<true, true, true>>(camera, q, out, threads, plan.curvature, levels);
    else if (levels_mode) render_all<RayFeatures<true, true, false>>(camera, q, out, threads, plan.curvature, levels);
    else if (q.half_maximum_wall) render_all<RayFeatures<true, false, true>>(camera, q, out, threads, plan.curvature, nullptr);
    else render_all<RayFeatures<true, false, false>>(camera, q, out, threads, plan.curvature, nullptr);
    return out;
  }

  /// The tagging of the volume along `gravity` (measured once per gravity, then cached; thread-safe).
  [[nodiscard]] const TaggingMeasurement& tagging(const glm::dvec3& gravity) const { return vol_.tagging(gravity); }
  /// `params` with every derive (NaN) field filled from this volume's tagging along params.gravity.
  [[nodiscard]] RenderParams resolve(const RenderParams& params) const { return vol_.resolve(params); }
  /// Field in HU at a world point (approximating tricubic B-spline).
  [[nodiscard]] float hu(const glm::dvec3& world) const noexcept { return vol_.hu(world); }
  [[nodiscard]] const Geometry& geometry() const noexcept { return vol_.geometry(); }
  /// The empty-space skipping bricks (render/bricks.hpp).
  [[nodiscard]] const Bricks& bricks() const noexcept { return vol_.bricks(); }
  [[nodiscard]] const glm::u64vec3& brick_grid() const noexcept { return bricks().grid(); }
  [[nodiscard]] const std::vector<float>& brick_max() const noexcept { return bricks().max(); }
  [[nodiscard]] const std::vector<float>& brick_min() const noexcept { return bricks().min(); }
  /// Bricks::distances(): per brick, the chessboard distance to the nearest brick that may hold
  /// a crossing of `iso_hu` (cached; thread-safe).
  [[nodiscard]] std::shared_ptr<const std::vector<std::uint8_t>> brick_distances(float iso_hu, Crossing crossing) const {
    return bricks().distances(iso_hu, crossing);
  }
  [[nodiscard]] double mean_spacing() const noexcept { return vol_.mean_spacing(); }
  [[nodiscard]] const glm::dmat3& index_per_world_matrix() const noexcept { return vol_.index_per_world_matrix(); }
  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return vol_.volume(); }
  /// What the renderer reads of its volume (shared with the GPU path's renderer).
  [[nodiscard]] const RenderVolume<T>& render_volume() const noexcept { return vol_; }

private:
  struct Hit {
    bool found = false;
    double t = 0;
  };
  /// A frame's resolved parameters and its bricks' distance maps (null: brick by brick).
  struct Frame : RenderParams {
    std::shared_ptr<const std::vector<std::uint8_t>> rising, falling;  // at iso_hu, second_iso_hu
    [[nodiscard]] const std::uint8_t* distances(double iso, Crossing crossing) const noexcept {
      if (crossing == Crossing::Rising) return rising && iso == iso_hu ? rising->data() : nullptr;
      return falling && iso == second_iso_hu ? falling->data() : nullptr;
    }
  };

  /// The CPU's side of the shared ray program (render/ray_program.hpp): the field, the march and
  /// the refinement in double world mm, the level map, and the half maximum's samples behind a
  /// wall taken in one batched call.
  struct CpuBackend {
    const CleansingRenderer& r;
    const Frame& q;
    const TaggingMeasurement* levels;
    double back[16];  // the field at t - step j, j = 0..count (sample_behind)

    [[nodiscard]] double field_w(const glm::dvec3& w) const noexcept { return double(r.field(w)); }
    [[nodiscard]] glm::dvec3 gradient_w(const glm::dvec3& w) const noexcept {
      return glm::dvec3(r.world_derivatives(w, false).gradient);
    }
    void sample_w(const glm::dvec3& w, double& v, glm::dvec3& g) const noexcept {
      const Derivatives<float> d = r.world_derivatives(w, false);
      v = double(d.value), g = glm::dvec3(d.gradient);
    }
    [[nodiscard]] bool march(const glm::dvec3& eye, const glm::dvec3& dir, double t0, double t1, double iso, double sign,
                             double& t) const {
      const Hit h = r.march(eye, dir, t0, t1, iso, sign > 0 ? Crossing::Rising : Crossing::Falling, q);
      t = h.t;
      return h.found;
    }
    [[nodiscard]] double refine(const glm::dvec3& eye, const glm::dvec3& dir, double level, double sign, double t_lo,
                                double t_hi, double g_lo, double g_hi) const {
      return r.refine(eye, dir, float(level), sign > 0 ? Crossing::Rising : Crossing::Falling, {true, t_lo, t_hi, g_lo, g_hi}, q).t;
    }
    [[nodiscard]] double level_height(const glm::dvec3& w) const noexcept {
      const float level = level_at_index(*levels, r.index_of(w));
      return std::isnan(level) ? -3.0e38 : double(level);
    }
    void sample_behind(const glm::dvec3& eye, const glm::dvec3& dir, double t, double step, int count) {
      double xs[16], ys[16], zs[16];
      float values[16];
      for (int j = 0; j <= count; ++j) {
        const glm::dvec3 p = r.index_of(eye + dir * (t - step * j));
        xs[j] = p.x, ys[j] = p.y, zs[j] = p.z;
      }
      sample_values(r.sampler(), xs, ys, zs, std::size_t(count + 1), values);
      for (int j = 0; j <= count; ++j) back[j] = r.to_hu(values[j]);
    }
    [[nodiscard]] double behind(const glm::dvec3&, const glm::dvec3&, double, double, int j) const noexcept { return back[j]; }
  };
  template <class Features>
  using Program = detail::shared::RayProgram<double, CpuBackend, Features>;
  static_assert(detail::shared::RaySources::endocast_half_maximum_samples < 16, "CpuBackend::back holds the half maximum's samples");

  [[nodiscard]] const CubicBSplineSampler<T, float>& sampler() const noexcept { return vol_.sampler(); }
  [[nodiscard]] glm::dvec3 index_of(const glm::dvec3& world) const noexcept { return vol_.index_of(world); }
  [[nodiscard]] float to_hu(float stored) const noexcept { return vol_.to_hu(stored); }
  [[nodiscard]] float field(const glm::dvec3& world) const noexcept { return hu(world); }
  // which side of iso a stored value is on, in HU as to_hu() has it
  [[nodiscard]] CrossingTest crossing_test(float iso, Crossing crossing) const noexcept {
    return {float(volume().rescale().slope), float(volume().rescale().intercept), iso, float(static_cast<int>(crossing))};
  }
  /// The unit normal side * g / |g| turned towards the eye of a ray along `dir`; -dir where g is 0.
  [[nodiscard]] static glm::dvec3 unit_normal(const glm::dvec3& g, double side, const glm::dvec3& dir) noexcept {
    return Program<RayFeatures<false, false, false>>{}.endocast_unit_normal(g, side, dir);
  }

  /// The samples of a march along eye + t dir, t in [t0, t1] mm: the grid t0 + k step (the
  /// last clamped to t1). A grid sample is left out only where the bricks prove the field is
  /// still on the near side of iso there: the whole brick cannot hold the crossing (dilated
  /// maximum below a rising threshold, dilated minimum above a falling one), or the last
  /// sample's distance from iso exceeds what the brick's bound on the slope along the ray allows
  /// before that point. So the bracket found is the one every grid sample would give.
  struct Walk {
    glm::dvec3 oi, di, adi;  // index-space origin and direction (per mm)
    double t0, t1, step;
    glm::dvec3 inv_di;  // 1 / di, 0 where di is 0 (that axis has no exit)
    double inv_step;
    float iso, sign;
    const std::vector<float>* bound;
    bool skip;
    const std::uint8_t* distance;  // per brick, brick_distances() for this iso and crossing; null: brick by brick

    [[nodiscard]] double grid_t(std::int64_t k) const noexcept { return std::min(t0 + step * double(k), t1); }
    [[nodiscard]] bool done(std::int64_t k) const noexcept { return !(grid_t(k) < t1); }
    // the first grid index at or past t
    [[nodiscard]] std::int64_t grid_after(double t) const noexcept {
      return std::int64_t(std::ceil((t - t0) * inv_step - 1e-9));
    }
    [[nodiscard]] glm::dvec3 index_at(double t) const noexcept { return oi + di * t; }
    // the brick of the last sample, kept while the walk stays before its exit
    double brick_exit = -1.0;
    bool brick_empty = false;  // it cannot hold the crossing
    double brick_slope = 0;    // |dHU/dt| along the ray there, at most

    /// The sample after k, whose signed distance from iso (negative: the near side) is g.
    [[nodiscard]] std::int64_t next(std::int64_t k, float g, const CleansingRenderer& r) noexcept {
      std::int64_t n = k + 1;
      const double t = grid_t(k);
      if (skip && !(g >= 0.0f) && !(t < brick_exit)) {
        const glm::dvec3 bf = glm::floor(index_at(t) * (1.0 / double(Bricks::edge)));
        const bool inside = bf.x >= 0 && bf.y >= 0 && bf.z >= 0 && bf.x < double(r.bricks().grid().x) && bf.y < double(r.bricks().grid().y) &&
                            bf.z < double(r.bricks().grid().z);
        brick_exit = -1.0;
        if (inside) {
          const std::uint64_t b = std::uint64_t(bf.x) + r.bricks().grid().x * (std::uint64_t(bf.y) + r.bricks().grid().y * std::uint64_t(bf.z));
          // an empty brick at distance d: the cube of bricks within d - 1 of it is empty too
          const std::uint8_t d = distance ? distance[b] : std::uint8_t(sign * ((*bound)[b] - iso) < 0.0f);
          brick_empty = d > 0;
          const double reach = brick_empty ? double(d) : 1.0;
          double exit = std::numeric_limits<double>::infinity();
          for (int a = 0; a < 3; ++a) {
            if (di[a] > 1e-12) exit = std::min(exit, ((bf[a] + reach) * double(Bricks::edge) - oi[a]) * inv_di[a]);
            else if (di[a] < -1e-12) exit = std::min(exit, ((bf[a] + 1 - reach) * double(Bricks::edge) - oi[a]) * inv_di[a]);
          }
          brick_exit = std::max(exit, t);
          if (!brick_empty) {
            const glm::vec3& s = r.bricks().slope()[b];
            brick_slope = adi.x * double(s.x) + adi.y * double(s.y) + adi.z * double(s.z);
          }
        }
      }
      if (skip && !(g >= 0.0f) && t < brick_exit) {
        double safe = t;  // the field is proven on the near side of iso before this
        if (brick_empty) safe = brick_exit + 1e-9 * step;  // the bricks, their exit faces included, cannot hold it
        else if (g < 0.0f && brick_slope > 0 && std::isfinite(brick_slope)) safe = std::min(brick_exit, t - double(g) / brick_slope);
        n = std::max(n, grid_after(safe));
      }
      if (grid_t(n) >= t1) n = std::max(k + 1, grid_after(t1));
      return n;
    }
  };
  [[nodiscard]] Walk walk(const glm::dvec3& eye, const glm::dvec3& dir, double t0, double t1, double iso_hu,
                          Crossing crossing, const Frame& q) const noexcept {
    const glm::dvec3 di = index_per_world_matrix() * dir;
    const bool rising = crossing == Crossing::Rising;
    const double step = q.step_voxels * mean_spacing();
    glm::dvec3 inv(0.0);
    for (int a = 0; a < 3; ++a) inv[a] = std::abs(di[a]) > 1e-12 ? 1.0 / di[a] : 0.0;
    return {index_of(eye), di, glm::abs(di), t0, t1, step, inv, 1.0 / step, float(iso_hu), rising ? 1.0f : -1.0f,
            rising ? &bricks().max() : &bricks().min(), q.skip_empty_space, q.distances(iso_hu, crossing)};
  }

  /// The first crossing of `iso` along eye + t dir, t in [t0, t1] mm, rising (air -> tissue) or
  /// falling (fluid -> tissue), refined; sampled as `Walk` says.
  [[nodiscard]] Hit march(const glm::dvec3& eye, const glm::dvec3& dir, double t0, double t1, double iso_hu,
                          Crossing crossing, const Frame& q) const {
    Walk w = walk(eye, dir, t0, t1, iso_hu, crossing, q);
    auto g_at = [&](double t) { return w.sign * (field(eye + dir * t) - w.iso); };
    std::int64_t k = 0;  // the last sample, g at grid_t(k)
    float g = g_at(t0);
    while (!w.done(k)) {
      const std::int64_t next = w.next(k, g, *this);
      const float g_next = g_at(w.grid_t(next));
      if (g_next >= 0.0f && !(g >= 0.0f)) {
        // the grid sample before `next` is on the near side: sampled, or proven so
        const float g_prev = next == k + 1 ? g : std::min(g_at(w.grid_t(next - 1)), -1e-6f);
        if (g_prev < 0.0f)
          return refine(eye, dir, w.iso, crossing, {true, w.grid_t(next - 1), w.grid_t(next), double(g_prev), double(g_next)}, q);
      }
      g = g_next;
      k = next;
    }
    return {};
  }

  /// The first hits (rising crossings of iso_hu) of a tile's rays, marched as packets: up to
  /// `packet` rays advance together, their samples taken by one batched call
  /// (cubic_bspline_batch.hpp) in float index space; a ray that ends makes room for the next.
  /// The samples and brackets are march()'s (Walk), from the field at each ray's start
  /// (`start_hu`); only the sample's rounding differs (float index points against march()'s
  /// double world points, a few 1e-5 voxels). The brackets are bisected together at the end
  /// (`bisect_crossings()`, hit_search.inl's endocast_refine_bisection step for step).
  void first_hits(const glm::dvec3& eye, const std::vector<glm::dvec3>& dirs, const std::vector<glm::dvec2>& spans,
                  const std::vector<float>& start_hu, const Frame& q, std::vector<Hit>& hits) const {
    constexpr std::size_t packet = 64;
    struct Slot {
      std::size_t ray;
      Walk w;
      std::int64_t k, next;
      float g, g_next;
      bool before_crossing;  // sampling the grid point before a crossing found after a skip
    };
    const bool bisect = q.refinement == Refinement::Bisection && q.refine_steps > 0;
    std::vector<glm::dvec3> origins, directions;
    std::vector<double> lo, hi;
    std::vector<std::uint32_t> bracketed_rays;
    // a bracket found: queued for the bisection, or refined on its own (Illinois)
    auto bracketed = [&](const Slot& sl, double t_lo, double t_hi, float g_lo, float g_hi) {
      if (bisect) {
        origins.push_back(sl.w.oi), directions.push_back(sl.w.di), lo.push_back(t_lo), hi.push_back(t_hi);
        bracketed_rays.push_back(std::uint32_t(sl.ray));
      } else {
        hits[sl.ray] = refine(eye, dirs[sl.ray], sl.w.iso, Crossing::Rising, {true, t_lo, t_hi, double(g_lo), double(g_hi)}, q);
      }
    };
    std::vector<Slot> slots;
    slots.reserve(packet);
    float xs[packet], ys[packet], zs[packet], values[packet];
    std::size_t next_ray = 0;
    auto fill = [&] {
      while (slots.size() < packet && next_ray < dirs.size()) {
        const std::size_t r = next_ray++;
        if (!(spans[r].y > spans[r].x)) continue;  // not marched
        Slot sl{r, walk(eye, dirs[r], spans[r].x, spans[r].y, q.iso_hu, Crossing::Rising, q), 0, 0, 0.0f, 0.0f, false};
        sl.g = sl.w.sign * (start_hu[r] - sl.w.iso);
        if (!sl.w.done(0)) slots.push_back(sl);
      }
    };
    fill();
    while (!slots.empty()) {
      for (std::size_t j = 0; j < slots.size(); ++j) {
        Slot& sl = slots[j];
        double t;
        if (sl.before_crossing) {
          t = sl.w.grid_t(sl.next - 1);
        } else {
          sl.next = sl.w.next(sl.k, sl.g, *this);
          t = sl.w.grid_t(sl.next);
        }
        const glm::dvec3 p = sl.w.index_at(t);
        xs[j] = float(p.x), ys[j] = float(p.y), zs[j] = float(p.z);
      }
      sample_values(sampler(), xs, ys, zs, slots.size(), values);
      // backwards, so that a ray that ends takes the last slot, already updated, in its place
      for (std::size_t j = slots.size(); j-- > 0;) {
        Slot& sl = slots[j];
        const float g = sl.w.sign * (to_hu(values[j]) - sl.w.iso);
        bool ended = false;
        if (!sl.before_crossing) {
          if (g >= 0.0f && !(sl.g >= 0.0f)) {
            if (sl.next == sl.k + 1) bracketed(sl, sl.w.grid_t(sl.k), sl.w.grid_t(sl.next), sl.g, g), ended = true;
            else sl.g_next = g, sl.before_crossing = true;
          } else {
            sl.g = g, sl.k = sl.next;
          }
        } else {
          const float g_prev = std::min(g, -1e-6f);
          if (g_prev < 0.0f) bracketed(sl, sl.w.grid_t(sl.next - 1), sl.w.grid_t(sl.next), g_prev, sl.g_next), ended = true;
          else sl.g = sl.g_next, sl.k = sl.next, sl.before_crossing = false;
        }
        if (!ended && !sl.before_crossing && sl.w.done(sl.k)) ended = true;  // no crossing: hits[ray] stays not found
        if (ended) {
          if (j + 1 != slots.size()) sl = slots.back();
          slots.pop_back();
        }
      }
      fill();
    }
    if (bracketed_rays.empty()) return;
    const std::vector<int> steps(bracketed_rays.size(), q.refine_steps);
    bisect_crossings(sampler(), origins.data(), directions.data(), lo.data(), hi.data(), steps.data(), steps.size(),
                     crossing_test(float(q.iso_hu), Crossing::Rising));
    for (std::size_t i = 0; i < bracketed_rays.size(); ++i) hits[bracketed_rays[i]] = {true, 0.5 * (lo[i] + hi[i])};
  }

  [[nodiscard]] Hit refine(const glm::dvec3& eye, const glm::dvec3& dir, float iso, Crossing crossing,
                           const Bracket<double>& b, const RenderParams& q) const {
    auto f = [&](const glm::dvec3& t) { return double(field(eye + dir * t.x)); };
    return {true, refine_crossing(f, glm::dvec3(0.0), glm::dvec3(1.0, 0.0, 0.0), double(iso), crossing, b, q.refinement,
                                  q.refine_steps)};
  }

  /// World-frame derivatives at a point.
  [[nodiscard]] Derivatives<float> world_derivatives(const glm::dvec3& world, bool hessian) const noexcept {
    const glm::dvec3 pi = index_of(world);  // the fraction taken in double, the sums in float
    return world_of(hessian ? sampler().template sample<NeedAll>(pi) : sampler().template sample<NeedValue | NeedGradient>(pi));
  }
  /// Index-space derivatives in the world frame, in HU.
  [[nodiscard]] Derivatives<float> world_of(const Derivatives<float>& d) const noexcept {
    Derivatives<float> w = to_world(d, glm::mat3(vol_.index_per_world_matrix()));
    const float s = float(vol_.volume().rescale().slope);
    w.value = to_hu(d.value);
    w.gradient *= s;
    w.hessian *= s;
    return w;
  }

  /// The ray's span [t0, t1] mm inside the volume's box (index space, voxel centres 0..n-1)
  /// and max_distance_mm; empty (t1 <= t0) where it misses.
  void clip(const glm::dvec3& eye, const glm::dvec3& dir, const RenderParams& q, double& t0, double& t1) const noexcept {
    const glm::dvec3 oi = index_of(eye), di = index_per_world_matrix() * dir;
    t0 = 0, t1 = q.max_distance_mm;
    for (int a = 0; a < 3; ++a) {
      const double lo = 0.0, hi = double(geometry().size[a] - 1);
      if (std::abs(di[a]) < 1e-15) {
        if (oi[a] < lo || oi[a] > hi) t1 = -1;
        continue;
      }
      double ta = (lo - oi[a]) / di[a], tb = (hi - oi[a]) / di[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
  }
  /// A ray's span in the volume (`clip`) and the field where it starts.
  struct RaySpan {
    double t0 = 0, t1 = 0;
    float eye_hu = 0;
  };

  /// One pixel, from its span and its first hit (found by `first_hits` for the rays that start
  /// in air; not found for the others) with the field's world derivatives there and (cleansing)
  /// the MIP behind it (`mips`): the shared decisions (kernels/ray_program.inl), then the
  /// buffer writes and the curvature at the surface they name.
  template <class P>
  void render_pixel(P& program, const glm::dvec3& eye, const glm::dvec3& dir, std::size_t i, bool curvature, RenderBuffers& out,
                    const RaySpan& span, const Frame& q, const Hit& first, const Derivatives<float>& at_first, double mip_first) const {
    typename P::EndocastPixel px;
    program.endocast_trace(eye, dir, span.t0, span.t1, span.t1 < q.max_distance_mm, double(span.eye_hu), first.found, first.t,
                           double(at_first.value), glm::dvec3(at_first.gradient), mip_first, px);
    out.depth[i] = float(px.depth);
    out.initial_depth[i] = float(px.initial_depth);
    out.fluid_depth[i] = float(px.fluid_depth);
    out.position[i] = glm::vec3(px.position);
    out.normal[i] = glm::vec3(px.normal);
    out.p[i] = float(px.p);
    out.high_intensity[i] = float(px.high_intensity);
    out.reconstructed[i] = float(px.reconstructed);
    out.transition[i] = std::uint8_t(px.transition);
    if (curvature && px.curvature) {
      // at the true surface that dominates the pixel, seen from its side
      const Derivatives<float> d = world_derivatives(eye + dir * px.curvature_t, true);
      const Orientation side = px.curvature_from_high ? Orientation::FromHigh : Orientation::FromLow;
      const auto c = endocast::principal_curvatures(d.gradient, d.hessian, side, 1e-3f);
      out.k1[i] = c.k1, out.k2[i] = c.k2;
    }
  }

  /// Per first hit (in `hits` order), the classifier's MIP: the maximum of mip_samples samples
  /// mip_step_mm apart into the wall along the normal (hit_search.hpp's max_along: NaN samples
  /// skipped, -3e38 if all are NaN), every hit's samples in one batched call.
  [[nodiscard]] std::vector<double> mips(const glm::dvec3& eye, const std::vector<glm::dvec3>& dirs, const std::vector<Hit>& hits,
                                         const std::vector<Derivatives<float>>& at_hits, const RenderParams& q) const {
    const auto n = std::size_t(std::max(q.classifier.mip_samples, 0));
    std::vector<double> xs, ys, zs;
    for (std::size_t r = 0, j = 0; r < hits.size(); ++r) {
      if (!hits[r].found) continue;
      const glm::dvec3 x1 = eye + dirs[r] * hits[r].t, inward = -unit_normal(glm::dvec3(at_hits[j++].gradient), -1.0, dirs[r]);
      for (std::size_t i = 1; i <= n; ++i) {
        const glm::dvec3 p = index_of(x1 + inward * (double(i) * q.classifier.mip_step_mm));
        xs.push_back(p.x), ys.push_back(p.y), zs.push_back(p.z);
      }
    }
    std::vector<float> values(xs.size());
    sample_values(sampler(), xs.data(), ys.data(), zs.data(), xs.size(), values.data());
    std::vector<double> out(at_hits.size(), -3.0e38);
    for (std::size_t j = 0; j < out.size(); ++j)
      for (std::size_t i = 0; i < n; ++i) {
        const double f = to_hu(values[j * n + i]);
        if (f > out[j]) out[j] = f;
      }
    return out;
  }

  template <class Features>
  void render_all(const Camera& cam, const Frame& q, RenderBuffers& out, unsigned threads, bool curvature,
                  const TaggingMeasurement* levels) const {
    constexpr std::uint32_t tile = 16;
    const std::uint32_t tx = (out.width + tile - 1) / tile, ty = (out.height + tile - 1) / tile;
    const float eye_hu = field(cam.eye);  // where every ray that starts at the eye starts (t0 = 0)
    using RayParams = typename Program<Features>::EndocastRayParams;
    const RayParams rp = ray_params<RayParams>(q, mean_spacing(), levels ? vol_.levels_spacing(*levels) : mean_spacing());
    detail::parallel_for(std::uint64_t(tx) * ty, threads, [&](std::uint64_t t) {
      CpuBackend backend{*this, q, levels, {}};
      Program<Features> program;
      program.endocast_q = rp;
      program.subsamples = q.subsamples;
      program.backend = &backend;
      const std::uint32_t x0 = std::uint32_t(t % tx) * tile, y0 = std::uint32_t(t / tx) * tile;
      std::vector<std::size_t> pixels;
      std::vector<glm::dvec3> dirs;
      std::vector<RaySpan> spans;
      std::vector<glm::dvec2> marched;  // the spans of the rays that start in air, else empty
      for (std::uint32_t y = y0; y < std::min(y0 + tile, out.height); ++y)
        for (std::uint32_t x = x0; x < std::min(x0 + tile, out.width); ++x) {
          const auto dir = cam.ray(x, y, out.width, out.height);
          const std::size_t i = std::size_t(y) * out.width + x;
          if (!dir) {
            out.depth[i] = out.initial_depth[i] = std::numeric_limits<float>::infinity();
            continue;
          }
          RaySpan span;
          clip(cam.eye, *dir, q, span.t0, span.t1);
          if (span.t1 > span.t0) span.eye_hu = span.t0 == 0.0 ? eye_hu : field(cam.eye + *dir * span.t0);
          const bool air = span.t1 > span.t0 && program.endocast_start_of(double(span.eye_hu), span.t0) == program.endocast_start_air;
          pixels.push_back(i);
          dirs.push_back(*dir);
          spans.push_back(span);
          marched.emplace_back(span.t0, air ? span.t1 : span.t0);
        }
      std::vector<Hit> hits(pixels.size());
      std::vector<float> start_hu(spans.size());
      for (std::size_t r = 0; r < spans.size(); ++r) start_hu[r] = spans[r].eye_hu;
      first_hits(cam.eye, dirs, marched, start_hu, q, hits);
      // the value and gradient at the hits, in one batched call
      std::vector<glm::dvec3> at;
      at.reserve(hits.size());
      for (std::size_t r = 0; r < hits.size(); ++r)
        if (hits[r].found) at.push_back(index_of(cam.eye + dirs[r] * hits[r].t));
      std::vector<Derivatives<float>> first(at.size());
      sample_many<NeedValue | NeedGradient>(sampler(), at.data(), at.size(), first.data());
      for (auto& d : first) d = world_of(d);
      std::vector<double> mip;
      if constexpr (Features::cleansing) mip = mips(cam.eye, dirs, hits, first, q);
      for (std::size_t r = 0, j = 0; r < pixels.size(); ++r) {
        const bool hit = hits[r].found;
        render_pixel(program, cam.eye, dirs[r], pixels[r], curvature, out, spans[r], q, hits[r],
                                       hit ? first[j] : Derivatives<float>{}, hit && !mip.empty() ? mip[j] : 0.0);
        j += hit;
      }
    });
  }

  RenderVolume<T> vol_;
};

}  // namespace endocast
