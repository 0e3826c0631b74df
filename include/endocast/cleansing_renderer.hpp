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
#include <mutex>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "camera.hpp"
#include "cubic_bspline.hpp"
#include "cubic_bspline_batch.hpp"
#include "curvature.hpp"
#include "detail/parallel.hpp"
#include "error.hpp"
#include "hit_search.hpp"
#include "tagging.hpp"
#include "transition_classifier.hpp"
#include "volume.hpp"

namespace endocast {

/// Which material transition a pixel's final surface is.
enum class Transition : std::uint8_t {
  None = 0,            ///< the ray met no surface
  AirTissue = 1,       ///< the first surface, kept
  AirFluidTissue = 2,  ///< through the air-fluid layer to the fluid-tissue wall
  Reconstructed = 3,   ///< a surface the partial-volume pass rendered (thin tissue)
  FluidTissue = 4,     ///< the eye is in fluid: the fluid-tissue wall
  EyeInTissue = 5,     ///< the eye is inside tissue
  LeftVolume = 6       ///< the ray left the volume in fluid or in the partial-volume layer: no wall
                       ///< within the data (depth and position at the exit, marked reconstructed)
};

/// What a scene needs; unused parts are compiled out.
struct RenderPlan {
  bool fluid = true;      ///< tagged fluid present: classifier, partial-volume pass, second surface
  bool curvature = true;  ///< k1, k2 at the final surface (needs the Hessian)
};

/// Knobs of the ray program. Lengths in voxels of the mean spacing unless they say mm. A NaN
/// field is derived from the volume (`resolve_render_params`, docs/cleansing.md "Defaults");
/// `paper()` gives the paper's method with its fixed values.
struct RenderParams {
  static constexpr double derive = std::numeric_limits<double>::quiet_NaN();
  double iso_hu = derive;         ///< first surface: air -> soft tissue (derived: half way between the peaks)
  double second_iso_hu = derive;  ///< second surface: fluid -> soft tissue, falling (derived: half way
                                  ///< from the tissue peak to the pools' 10th percentile)
  bool half_maximum_wall = true;  ///< refine the second surface to the half maximum between the local
                                  ///< fluid and tissue (where the true wall lies whatever the fluid's HU)
  double tissue_hu = derive;      ///< soft tissue, for the half maximum (derived: the histogram's peak)
  double wall_cap_hu = 440.0;     ///< the half maximum is capped here: under bright fluid the wall's
                                  ///< surface stays below the intensity that marks tagged fluid (+450 HU)
  double edge_width_mm = derive;  ///< 10-90 % rise of an air-fluid edge (derived: measured, tagging.hpp)
  double step_voxels = 0.5;       ///< march step
  bool skip_empty_space = true;   ///< leave out the march samples the bricks prove cannot hold the
                                  ///< crossing (the same brackets either way; off: every grid sample)
  Refinement refinement = Refinement::Bisection;
  int refine_steps = 10;
  double max_distance_mm = 250.0;
  TransitionParams classifier;
  int k = 12;                     ///< partial-volume steps at normal incidence: s = floor(k |N.D|)
  double pv_step_voxels = 0.5;    ///< between tricubic samples of the partial-volume pass
  int subsamples = 4;             ///< linear sub-samples between successive tricubic samples
  double tf_centre_hu = 40.0;     ///< the 2D transfer function renders soft tissue ...
  double tf_half_width_hu = 250.0;
  double tf_gradient_lo = derive; ///< ... fading out between these gradient magnitudes (HU/mm)
  double tf_gradient_hi = derive;
  double tf_opacity_per_mm = 2.0; ///< opacity density at the transfer function's peak
  double full_opacity = 0.95;
  glm::dvec3 gravity{0.0, 1.0, 0.0};  ///< world (LPS) unit; +y posterior: supine (patient_frame.hpp)

  /// The paper's method: fixed thresholds (-500, +300 HU), the paper's classifier, no half maximum.
  static RenderParams paper() {
    RenderParams q;
    q.iso_hu = -500.0, q.second_iso_hu = 300.0;
    q.half_maximum_wall = false;
    q.tissue_hu = 40.0, q.edge_width_mm = 1.6;
    q.tf_gradient_lo = 150.0, q.tf_gradient_hi = 400.0;
    q.classifier = TransitionParams::paper();
    return q;
  }

  /// True when every derivable field is set (nothing left to derive from the volume).
  [[nodiscard]] bool resolved() const noexcept {
    for (double v : {iso_hu, second_iso_hu, tissue_hu, edge_width_mm, tf_gradient_lo, tf_gradient_hi, classifier.mip_lo_hu,
                     classifier.mip_hi_hu, classifier.gradient_lo, classifier.gradient_hi, classifier.mip_step_mm,
                     classifier.film_lo_hu, classifier.film_hi_hu})
      if (std::isnan(v)) return false;
    return true;
  }

  /// Throws `Error` naming the first bad field; NaN (derive) fields pass.
  void validate() const {
    auto bad = [](const std::string& what) { throw Error("render parameters", what); };
    auto finite_or_derive = [](double v) { return std::isnan(v) || std::isfinite(v); };
    for (double v : {iso_hu, second_iso_hu, tissue_hu, tf_gradient_lo, tf_gradient_hi, classifier.mip_lo_hu, classifier.mip_hi_hu,
                     classifier.gradient_lo, classifier.gradient_hi, classifier.film_lo_hu, classifier.film_hi_hu})
      if (!finite_or_derive(v)) bad("thresholds and cue edges must be finite");
    if (!(std::isnan(edge_width_mm) || (edge_width_mm > 0 && edge_width_mm < 100))) bad("edge width must be in (0, 100) mm");
    if (!(std::isnan(classifier.mip_step_mm) || (classifier.mip_step_mm > 0 && classifier.mip_step_mm < 100)))
      bad("MIP step must be in (0, 100) mm");
    if (classifier.mip_samples < 1 || classifier.mip_samples > 64) bad("MIP samples n must be 1..64");
    if (!(classifier.level_tolerance_voxels > 0 && classifier.level_tolerance_voxels <= 16)) bad("level tolerance must be in (0, 16] voxels");
    if (!(classifier.decide_lo >= 0 && classifier.decide_hi <= 1 && classifier.decide_lo <= classifier.decide_hi))
      bad("decision ramp must satisfy 0 <= decide_lo <= decide_hi <= 1");
    for (double w : {classifier.w_gradient, classifier.w_gravity})
      if (!(w >= 0 && w <= 1)) bad("cue weights must be 0..1");
    if (!(step_voxels > 0.01 && step_voxels <= 4)) bad("step must be in (0.01, 4] voxels");
    if (!(pv_step_voxels > 0.01 && pv_step_voxels <= 4)) bad("partial-volume step must be in (0.01, 4] voxels");
    if (refine_steps < 0 || refine_steps > 60) bad("refinement steps must be 0..60");
    if (k < 0 || k > 256) bad("k must be 0..256");
    if (subsamples < 0 || subsamples > 64) bad("sub-samples must be 0..64");
    if (!(max_distance_mm > 0 && max_distance_mm < 1e5)) bad("maximum distance must be in (0, 1e5) mm");
    if (!(glm::length(gravity) > 0.5)) bad("gravity must be a non-zero vector");
  }
};

/// The G-buffers of one frame (Figure 8 of the paper and more), row 0 at the top.
struct RenderBuffers {
  std::uint32_t width = 0, height = 0;
  std::vector<float> high_intensity;   ///< p where tagged material was detected, else 0 (Fig. 8a)
  std::vector<float> reconstructed;    ///< 1 where the final surface is not the first one (8b)
  std::vector<float> initial_depth;    ///< distance from the eye to the first surface, mm (8c)
  std::vector<float> depth;            ///< distance to the final surface, mm; +inf where none (8d)
  std::vector<glm::vec3> normal;       ///< unit, towards the eye (8e)
  std::vector<glm::vec3> position;     ///< world mm (8f)
  std::vector<float> fluid_depth;      ///< final minus initial depth, mm
  std::vector<float> p;                ///< transition probability
  std::vector<float> k1, k2;           ///< principal curvatures at the final surface, 1/mm
  std::vector<std::uint8_t> transition;
  void resize(std::uint32_t w, std::uint32_t h) {
    width = w, height = h;
    const std::size_t n = std::size_t(w) * h;
    for (auto* b : {&high_intensity, &reconstructed, &initial_depth, &depth, &fluid_depth, &p, &k1, &k2})
      b->assign(n, 0.0f);
    normal.assign(n, glm::vec3(0.0f));
    position.assign(n, glm::vec3(0.0f));
    transition.assign(n, 0);
  }
};

/// Fills the NaN (derive) fields of `q` from a tagging measurement of the volume (tagging.hpp)
/// and its geometry; what the measurement lacks (no air peak, no pools) falls back to the
/// paper's values. The rules (docs/cleansing.md "Defaults"), with T the tissue peak, F10 and F50
/// the pools' 10th percentile and median, A the air peak, W the air-fluid edge's 10-90 % rise:
/// iso (A + T) / 2; second iso T + 0.35 (F10 - T); MIP edges T + 0.25 / 0.6 (F10 - T), film
/// edges T + 0.3 / 0.6 (MIP low edge - T), MIP step
/// half the mean spacing; cue gradient edges 0.45 / 0.75 and transfer-function gradient edges
/// 0.15 / 0.4 of (F50 - A) / W HU/mm.
inline RenderParams resolve_render_params(RenderParams q, const TaggingMeasurement& m, const Geometry& g) {
  const RenderParams paper = RenderParams::paper();
  const double mean_spacing = (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0;
  const double air = std::isfinite(m.air_hu) ? m.air_hu : -1000.0;
  const double tissue = std::isfinite(m.tissue_hu) ? m.tissue_hu : 40.0;
  const bool pools = m.has_levels() && std::isfinite(m.fluid_hu_p10) && m.fluid_hu_p10 > tissue + 150.0;
  const double f10 = m.fluid_hu_p10, f50 = m.fluid_hu;
  const double width = pools && std::isfinite(m.edge_width_mm) ? m.edge_width_mm : 2.2 * mean_spacing;
  const double slope = ((pools ? f50 : 800.0) - air) / width;  // HU/mm across an air-fluid edge
  auto set = [](double& field, double value) {
    if (std::isnan(field)) field = value;
  };
  set(q.iso_hu, std::round(0.5 * (air + tissue)));
  set(q.tissue_hu, tissue);
  set(q.edge_width_mm, width);
  set(q.second_iso_hu, pools ? std::round(tissue + 0.35 * (f10 - tissue)) : paper.second_iso_hu);
  set(q.classifier.mip_lo_hu, pools ? std::round(tissue + 0.25 * (f10 - tissue)) : paper.classifier.mip_lo_hu);
  set(q.classifier.mip_hi_hu, pools ? std::round(tissue + 0.6 * (f10 - tissue)) : paper.classifier.mip_hi_hu);
  set(q.classifier.gradient_lo, std::round(0.45 * slope));
  set(q.classifier.gradient_hi, std::round(0.75 * slope));
  set(q.classifier.mip_step_mm, 0.5 * mean_spacing);
  const double mip_lo = q.classifier.mip_lo_hu;
  set(q.classifier.film_lo_hu, std::round(tissue + 0.3 * (mip_lo - tissue)));
  set(q.classifier.film_hi_hu, std::round(tissue + 0.6 * (mip_lo - tissue)));
  set(q.tf_gradient_lo, std::round(0.15 * slope));
  set(q.tf_gradient_hi, std::round(0.4 * slope));
  return q;
}

/// Derives the plan from the volume's intensities: fluid when more than `min_fraction` of the
/// voxels reach the classifier's upper MIP edge (tagged material; +300 HU when that edge is
/// still to be derived), curvature as asked.
template <class V>
RenderPlan plan_from_histogram(const V& volume, const TransitionParams& classifier = {}, bool curvature = true,
                               double min_fraction = 1e-4) {
  const auto v = const_view(volume);
  const double stored = v.rescale().from_hu(std::isnan(classifier.mip_hi_hu) ? 300.0 : classifier.mip_hi_hu);
  std::uint64_t count = 0;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) count += double(v.data()[i]) >= stored;
  return {double(count) > min_fraction * double(v.voxel_count()), curvature};
}

/// The CPU cleansing renderer over a volume (see the file comment).
template <class T>
class CleansingRenderer {
public:
  static constexpr std::uint64_t brick = 4;

  template <class V>
  explicit CleansingRenderer(const V& volume, unsigned threads = 0) : view_(const_view(volume)), sampler_(view_) {
    view_.geometry().validate("volume", view_.type());
    geometry_ = view_.geometry();
    m_ = index_per_world<double>(geometry_);
    mean_spacing_ = (geometry_.spacing.x + geometry_.spacing.y + geometry_.spacing.z) / 3.0;
    build_bricks(threads);
  }
  /// A temporary volume would be gone while this still reads it: refused at compile time (keep
  /// the volume in a variable, or pass a view of one that lives).
  template <class U>
  explicit CleansingRenderer(Volume<U>&&, unsigned = 0) = delete;
  template <class U>
  explicit CleansingRenderer(const Volume<U>&&, unsigned = 0) = delete;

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
    const TaggingMeasurement* levels = second && q.classifier.mode == ClassifierMode::Levels ? &tagging(q.gravity) : nullptr;
    RenderBuffers out;
    out.resize(width, height);
    if (baseline) render_all<false, false>(camera, q, out, threads, plan.curvature, nullptr);
    else if (plan.fluid) render_all<true, true>(camera, q, out, threads, plan.curvature, levels);
    else render_all<false, true>(camera, q, out, threads, plan.curvature, nullptr);
    return out;
  }

  /// The tagging of the volume along `gravity` (measured once per gravity, then cached; thread-safe).
  [[nodiscard]] const TaggingMeasurement& tagging(const glm::dvec3& gravity) const {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    const glm::dvec3 g = glm::normalize(gravity);
    for (const auto& entry : cache_->entries)
      if (glm::length(entry.first - g) < 1e-9) return *entry.second;
    cache_->entries.emplace_back(g, std::make_unique<TaggingMeasurement>(measure_tagging(view_, g)));
    return *cache_->entries.back().second;
  }
  /// `params` with every derive (NaN) field filled from this volume's tagging along params.gravity.
  [[nodiscard]] RenderParams resolve(const RenderParams& params) const {
    if (params.resolved()) return params;
    return resolve_render_params(params, tagging(params.gravity), geometry_);
  }

  /// Field in HU at a world point (approximating tricubic B-spline).
  [[nodiscard]] float hu(const glm::dvec3& world) const noexcept {
    return to_hu(sampler_.template sample<NeedValue>(index_of(world)).value);  // the fraction taken in double
  }
  [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }
  /// The empty-space skipping bricks (for the GPU path): grid size and, per brick in x-fastest
  /// order, the maximum and minimum of the field over the brick's B-spline support, in HU.
  [[nodiscard]] const glm::u64vec3& brick_grid() const noexcept { return nb_; }
  [[nodiscard]] const std::vector<float>& brick_max() const noexcept { return bricks_; }
  [[nodiscard]] const std::vector<float>& brick_min() const noexcept { return brick_min_; }
  /// Per brick (x fastest), the chessboard distance in bricks, capped at 255, to the nearest
  /// brick that may hold a crossing of `iso_hu` (rising: its dilated maximum reaches iso; falling:
  /// its dilated minimum does; a NaN voxel in its support: it may): 0 for those bricks. Every
  /// brick closer than that to an empty one is empty too, so a ray in an empty brick at distance
  /// d passes the cube of 2d - 1 bricks around it unsampled. Computed once per threshold and
  /// crossing (the last 8 are kept; thread-safe).
  [[nodiscard]] std::shared_ptr<const std::vector<std::uint8_t>> brick_distances(float iso_hu, Crossing crossing) const {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    for (const auto& entry : cache_->distances)
      if (entry.iso == iso_hu && entry.crossing == crossing) return entry.distances;
    if (cache_->distances.size() >= 8) cache_->distances.erase(cache_->distances.begin());
    cache_->distances.push_back({iso_hu, crossing, std::make_shared<const std::vector<std::uint8_t>>(chessboard_distances(iso_hu, crossing))});
    return cache_->distances.back().distances;
  }
  [[nodiscard]] double mean_spacing() const noexcept { return mean_spacing_; }
  [[nodiscard]] const glm::dmat3& index_per_world_matrix() const noexcept { return m_; }
  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return view_; }

private:
  struct Hit {
    bool found = false;
    double t = 0;
    bool from_air = false;  // a second search that left the fluid into air found tissue from there
  };
  struct DistanceEntry {
    float iso;
    Crossing crossing;
    std::shared_ptr<const std::vector<std::uint8_t>> distances;
  };
  struct TaggingCache {
    std::mutex mutex;
    std::vector<std::pair<glm::dvec3, std::unique_ptr<TaggingMeasurement>>> entries;
    std::vector<DistanceEntry> distances;
  };
  /// A frame's resolved parameters and its bricks' distance maps (null: brick by brick).
  struct Frame : RenderParams {
    std::shared_ptr<const std::vector<std::uint8_t>> rising, falling;  // at iso_hu, second_iso_hu
    [[nodiscard]] const std::uint8_t* distances(double iso, Crossing crossing) const noexcept {
      if (crossing == Crossing::Rising) return rising && iso == iso_hu ? rising->data() : nullptr;
      return falling && iso == second_iso_hu ? falling->data() : nullptr;
    }
  };

  // brick_distances(): two raster passes of the 26-neighbour chamfer with unit weights, which
  // is exactly the chessboard distance
  [[nodiscard]] std::vector<std::uint8_t> chessboard_distances(float iso, Crossing crossing) const {
    const float sign = crossing == Crossing::Rising ? 1.0f : -1.0f;
    const std::vector<float>& bound = crossing == Crossing::Rising ? bricks_ : brick_min_;
    std::vector<std::uint8_t> d(bound.size());
    for (std::size_t b = 0; b < d.size(); ++b) d[b] = sign * (bound[b] - iso) < 0.0f ? 255 : 0;
    const auto nx = std::int64_t(nb_.x), ny = std::int64_t(nb_.y), nz = std::int64_t(nb_.z);
    auto pass = [&](int dir) {
      for (std::int64_t zi = 0; zi < nz; ++zi)
        for (std::int64_t yi = 0; yi < ny; ++yi)
          for (std::int64_t xi = 0; xi < nx; ++xi) {
            const std::int64_t z = dir > 0 ? zi : nz - 1 - zi, y = dir > 0 ? yi : ny - 1 - yi, x = dir > 0 ? xi : nx - 1 - xi;
            std::uint8_t& m = d[std::size_t(x + nx * (y + ny * z))];
            if (m == 0) continue;
            int best = m;
            // the 13 neighbours this pass has already visited
            for (std::int64_t dz = -1; dz <= 0; ++dz)
              for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dx = -1; dx <= 1; ++dx) {
                  if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;
                  const std::int64_t u = x + dir * dx, v = y + dir * dy, w = z + dir * dz;
                  if (u < 0 || v < 0 || w < 0 || u >= nx || v >= ny || w >= nz) continue;
                  best = std::min(best, int(d[std::size_t(u + nx * (v + ny * w))]) + 1);
                }
            m = std::uint8_t(std::min(best, 255));
          }
    };
    pass(1);
    pass(-1);
    return d;
  }

  [[nodiscard]] glm::dvec3 index_of(const glm::dvec3& world) const noexcept { return m_ * (world - geometry_.origin); }
  [[nodiscard]] float to_hu(float stored) const noexcept {
    return float(view_.rescale().slope) * stored + float(view_.rescale().intercept);
  }
  [[nodiscard]] float field(const glm::dvec3& world) const noexcept { return hu(world); }
  // which side of iso a stored value is on, in HU as to_hu() has it
  [[nodiscard]] CrossingTest crossing_test(float iso, Crossing crossing) const noexcept {
    return {float(view_.rescale().slope), float(view_.rescale().intercept), iso, float(static_cast<int>(crossing))};
  }

  void build_bricks(unsigned threads) {
    const glm::u64vec3 n = view_.size();
    nb_ = (n + glm::u64vec3(brick - 1)) / glm::u64vec3(brick);
    bricks_.assign(nb_.x * nb_.y * nb_.z, 0.0f);
    brick_min_.assign(nb_.x * nb_.y * nb_.z, 0.0f);
    brick_slope_.assign(nb_.x * nb_.y * nb_.z, glm::vec3(0.0f));
    const float hu_per_stored = float(std::abs(view_.rescale().slope));
    constexpr float inf = std::numeric_limits<float>::infinity();
    // The field inside a brick reads voxels up to 2 beyond it (B-spline support, clamped); its
    // derivative along an axis is a convex combination of the differences of neighbouring voxels
    // there along that axis, so the largest of those bounds it. Each brick's window of 9 voxels
    // per axis is reduced along x for every row, then along z into one plane per brick slab,
    // then along y: the same maxima and minima as visiting every window, for a fraction of the
    // loads. NaN: the maximum and slopes are infinite, the minimum minus infinite (never skipped).
    auto c = [](std::int64_t i, std::uint64_t size) { return std::uint64_t(std::clamp<std::int64_t>(i, 0, std::int64_t(size) - 1)); };
    enum { Max, Min, Sx, Sy, Sz, Quantities };
    detail::parallel_for(nb_.z, threads, [&](std::uint64_t bz) {
      // per quantity, a plane of (bx, y): the window's reduction over x and this slab's z
      std::vector<float> plane(std::size_t(Quantities) * nb_.x * n.y);
      for (std::size_t i = 0; i < plane.size(); ++i) plane[i] = (i / (nb_.x * n.y)) == Min ? inf : (i / (nb_.x * n.y)) == Max ? -inf : 0.0f;
      auto at = [&](int quantity, std::uint64_t bx, std::uint64_t y) -> float& {
        return plane[(std::size_t(quantity) * n.y + y) * nb_.x + bx];
      };
      for (std::int64_t z = std::int64_t(bz * brick) - 2; z <= std::int64_t(bz * brick + brick) + 2; ++z) {
        const std::uint64_t cz = c(z, n.z), cz1 = c(z + 1, n.z);
        for (std::uint64_t y = 0; y < n.y; ++y) {
          const std::uint64_t cy1 = c(std::int64_t(y) + 1, n.y);
          for (std::uint64_t bx = 0; bx < nb_.x; ++bx) {
            float m = at(Max, bx, y), lo = at(Min, bx, y), sx = at(Sx, bx, y), sy = at(Sy, bx, y), sz = at(Sz, bx, y);
            for (std::int64_t x = std::int64_t(bx * brick) - 2; x <= std::int64_t(bx * brick + brick) + 2; ++x) {
              const std::uint64_t cx = c(x, n.x);
              const float v = float(view_(cx, y, cz));
              m = std::isnan(v) ? inf : std::max(m, v);
              lo = std::isnan(v) ? -inf : std::min(lo, v);
              const float dx = v - float(view_(c(x + 1, n.x), y, cz)), dy = v - float(view_(cx, cy1, cz)),
                          dz = v - float(view_(cx, y, cz1));
              sx = std::isnan(dx) ? inf : std::max(sx, std::abs(dx));
              sy = std::isnan(dy) ? inf : std::max(sy, std::abs(dy));
              sz = std::isnan(dz) ? inf : std::max(sz, std::abs(dz));
            }
            at(Max, bx, y) = m, at(Min, bx, y) = lo, at(Sx, bx, y) = sx, at(Sy, bx, y) = sy, at(Sz, bx, y) = sz;
          }
        }
      }
      for (std::uint64_t by = 0; by < nb_.y; ++by)
        for (std::uint64_t bx = 0; bx < nb_.x; ++bx) {
          float m = -inf, lo = inf;
          glm::vec3 slope(0.0f);
          for (std::int64_t y = std::int64_t(by * brick) - 2; y <= std::int64_t(by * brick + brick) + 2; ++y) {
            const std::uint64_t cy = c(y, n.y);
            m = std::max(m, at(Max, bx, cy));
            lo = std::min(lo, at(Min, bx, cy));
            slope = glm::max(slope, glm::vec3(at(Sx, bx, cy), at(Sy, bx, cy), at(Sz, bx, cy)));
          }
          const std::uint64_t b = bx + nb_.x * (by + nb_.y * bz);
          bricks_[b] = to_hu(m);
          brick_min_[b] = to_hu(lo);
          brick_slope_[b] = slope * hu_per_stored;
        }
    });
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
        const glm::dvec3 bf = glm::floor(index_at(t) * (1.0 / double(brick)));
        const bool inside = bf.x >= 0 && bf.y >= 0 && bf.z >= 0 && bf.x < double(r.nb_.x) && bf.y < double(r.nb_.y) &&
                            bf.z < double(r.nb_.z);
        brick_exit = -1.0;
        if (inside) {
          const std::uint64_t b = std::uint64_t(bf.x) + r.nb_.x * (std::uint64_t(bf.y) + r.nb_.y * std::uint64_t(bf.z));
          // an empty brick at distance d: the cube of bricks within d - 1 of it is empty too
          const std::uint8_t d = distance ? distance[b] : std::uint8_t(sign * ((*bound)[b] - iso) < 0.0f);
          brick_empty = d > 0;
          const double reach = brick_empty ? double(d) : 1.0;
          double exit = std::numeric_limits<double>::infinity();
          for (int a = 0; a < 3; ++a) {
            if (di[a] > 1e-12) exit = std::min(exit, ((bf[a] + reach) * double(brick) - oi[a]) * inv_di[a]);
            else if (di[a] < -1e-12) exit = std::min(exit, ((bf[a] + 1 - reach) * double(brick) - oi[a]) * inv_di[a]);
          }
          brick_exit = std::max(exit, t);
          if (!brick_empty) {
            const glm::vec3& s = r.brick_slope_[b];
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
    const glm::dvec3 di = m_ * dir;
    const bool rising = crossing == Crossing::Rising;
    const double step = q.step_voxels * mean_spacing_;
    glm::dvec3 inv(0.0);
    for (int a = 0; a < 3; ++a) inv[a] = std::abs(di[a]) > 1e-12 ? 1.0 / di[a] : 0.0;
    return {index_of(eye), di, glm::abs(di), t0, t1, step, inv, 1.0 / step, float(iso_hu), rising ? 1.0f : -1.0f,
            rising ? &bricks_ : &brick_min_, q.skip_empty_space, q.distances(iso_hu, crossing)};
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
      sample_values(sampler_, xs, ys, zs, slots.size(), values);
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
    bisect_crossings(sampler_, origins.data(), directions.data(), lo.data(), hi.data(), steps.data(), steps.size(),
                     crossing_test(float(q.iso_hu), Crossing::Rising));
    for (std::size_t i = 0; i < bracketed_rays.size(); ++i) hits[bracketed_rays[i]] = {true, 0.5 * (lo[i] + hi[i])};
  }

  [[nodiscard]] Hit refine(const glm::dvec3& eye, const glm::dvec3& dir, float iso, Crossing crossing,
                           const Bracket<double>& b, const RenderParams& q) const {
    auto f = [&](const glm::dvec3& t) { return double(field(eye + dir * t.x)); };
    return {true, refine_crossing(f, glm::dvec3(0.0), glm::dvec3(1.0, 0.0, 0.0), double(iso), crossing, b, q.refinement,
                                  q.refine_steps)};
  }

  /// The fluid-tissue wall beyond t0: the first falling crossing of `second_iso_hu`. If the
  /// field goes on falling to air there (the underside of the fluid level, seen from the fluid
  /// or through a thin layer of it), the search continues in air for the air-tissue wall.
  [[nodiscard]] Hit second_hit(const glm::dvec3& eye, const glm::dvec3& dir, double t0, double t1,
                               const Frame& q) const {
    if (q.classifier.mode == ClassifierMode::Levels && field(eye + dir * t0) < q.second_iso_hu) {
      // still in the air-fluid layer (a level hit skips the partial-volume pass; a grazing ray
      // leaves it early): walk on until the ray enters the fluid (then march to its wall),
      // passes a shallow pool (its wall at the half maximum of the pool's peak and tissue),
      // goes back to air (the wall seen from there), or dwells at tissue intensities (the wall
      // at the fluid line, met before any fluid)
      const double step = q.step_voxels * mean_spacing_, dwell = 2.0 * q.edge_width_mm;
      const double near_tissue = q.tissue_hu - 0.25 * (q.tissue_hu - q.iso_hu);
      const double enter = q.classifier.film_hi_hu;  // a peak above this is fluid, however shallow
      double t = t0, t_tissue = -1, prev_t = t0, peak = -std::numeric_limits<double>::infinity();
      float prev = field(eye + dir * t0);
      while (t < t1) {
        t = std::min(t + step, t1);
        const float f = field(eye + dir * t);
        if (f >= q.second_iso_hu) break;  // in the fluid: its wall follows
        if (f < q.iso_hu) {                // back in air: the wall seen from there
          Hit a = march(eye, dir, t, t1, q.iso_hu, Crossing::Rising, q);
          a.from_air = true;
          return a;
        }
        peak = std::max(peak, double(f));
        if (peak >= enter) {
          const double level = std::min(0.5 * (peak + q.tissue_hu), q.wall_cap_hu);
          if (f < level && prev >= level) {
            const Bracket<double> b{true, prev_t, t, level - double(prev), level - double(f)};
            return refine(eye, dir, float(level), Crossing::Falling, b, q);
          }
        } else {
          // tissue is a plateau: a grazing ray crossing the layer slowly sees tissue
          // intensities too, but on the layer's steep gradient
          const bool plateau = f >= near_tissue && glm::length(glm::dvec3(world_derivatives(eye + dir * t, false).gradient)) <
                                                       q.tf_gradient_hi;
          if (!plateau) t_tissue = -1;
          if (plateau && t_tissue < 0) {
            t_tissue = t;
            if (prev < near_tissue) {  // refine where the field reached tissue
              const Bracket<double> b{true, prev_t, t, double(prev) - near_tissue, double(f) - near_tissue};
              t_tissue = refine(eye, dir, float(near_tissue), Crossing::Rising, b, q).t;
            }
          }
          if (t_tissue >= 0 && t - t_tissue > dwell) return {true, t_tissue, true};
        }
        prev = f, prev_t = t;
      }
      t0 = t;
      if (!(t0 < t1)) return {};
    }
    // how far past a crossing the field has settled: two voxels, or (levels) one and a half
    // measured edge widths, since a blurred scan's fluid-air edge is wider than two voxels
    const double settle = q.classifier.mode == ClassifierMode::Levels ? std::max(2.0 * mean_spacing_, 1.5 * q.edge_width_mm)
                                                                      : 2.0 * mean_spacing_;
    for (int layer = 0; layer < 4; ++layer) {
      const Hit h = march(eye, dir, t0, t1, q.second_iso_hu, Crossing::Falling, q);
      if (!h.found) return {};
      const double probe = h.t + settle;
      if (!(probe < t1) || !(field(eye + dir * probe) < q.iso_hu)) return h;
      Hit a = march(eye, dir, probe, t1, q.iso_hu, Crossing::Rising, q);
      if (!a.found) return {};
      if (!(field(eye + dir * (a.t + settle)) >= q.second_iso_hu)) {
        a.from_air = true;  // tissue seen from air
        return a;
      }
      t0 = a.t;  // back into fluid (a pool further on): look for its wall again
    }
    return {};
  }

  /// Moves a fluid-tissue hit at t (falling through second_iso_hu) back to the half maximum
  /// between the fluid in front of it and the tissue: the wall's true place whatever the
  /// fluid's local HU. Looks up to 3 edge widths back along the ray for the fluid's level; keeps
  /// t where the fluid in front is not above the threshold (nothing to move to).
  [[nodiscard]] double half_maximum(const glm::dvec3& eye, const glm::dvec3& dir, double t, double t_min,
                                    const RenderParams& q) const {
    const double w = q.edge_width_mm;
    double fluid = -std::numeric_limits<double>::infinity(), t_fluid = t;
    double back[13];  // the field at t - 0.25 w j (j = 0: at t), sampled once, in one batched call
    int sampled = 0;
    {
      double xs[13], ys[13], zs[13];
      float values[13];
      for (int j = 0; j <= 12; ++j) {
        const double tj = t - 0.25 * w * j;
        if (j > 0 && tj < t_min) break;
        const glm::dvec3 p = index_of(eye + dir * tj);
        xs[j] = p.x, ys[j] = p.y, zs[j] = p.z, sampled = j;
      }
      sample_values(sampler_, xs, ys, zs, std::size_t(sampled + 1), values);
      for (int j = 0; j <= sampled; ++j) back[j] = to_hu(values[j]);
    }
    for (int j = 1; j <= sampled; ++j)
      if (back[j] > fluid) fluid = back[j], t_fluid = t - 0.25 * w * j;
    const double level = std::min(0.5 * (fluid + q.tissue_hu), q.wall_cap_hu);
    if (!(level > q.second_iso_hu)) return t;
    // the crossing next to the wall: back from t to the first sample above the level (a brighter
    // blob further back, stool in faint fluid, must not pull the wall into the fluid between)
    double t_hi = t;
    for (int j = 1; j <= sampled; ++j) {
      const double tj = t - 0.25 * w * j;
      if (tj < t_fluid - 1e-9) break;
      const double v = back[j];
      if (v >= level) {
        // signed as the march signs a falling crossing: negative in the fluid, positive past the wall
        const double g_lo = level - v, g_hi = level - back[j - 1];
        if (!(g_hi > 0)) return t;
        return refine(eye, dir, float(level), Crossing::Falling, {true, tj, t_hi, g_lo, g_hi}, q).t;
      }
      t_hi = tj;
    }
    return t;
  }

  /// World-frame derivatives at a point.
  [[nodiscard]] Derivatives<float> world_derivatives(const glm::dvec3& world, bool hessian) const noexcept {
    const glm::dvec3 pi = index_of(world);  // the fraction taken in double, the sums in float
    return world_of(hessian ? sampler_.template sample<NeedAll>(pi) : sampler_.template sample<NeedValue | NeedGradient>(pi));
  }
  /// Index-space derivatives in the world frame, in HU.
  [[nodiscard]] Derivatives<float> world_of(const Derivatives<float>& d) const noexcept {
    Derivatives<float> w = to_world(d, glm::mat3(m_));
    const float s = float(view_.rescale().slope);
    w.value = to_hu(d.value);
    w.gradient *= s;
    w.hessian *= s;
    return w;
  }

  /// Opacity per mm of the 2D transfer function at (intensity, gradient magnitude).
  [[nodiscard]] static double tf_density(double hu, double gradient, const RenderParams& q) noexcept {
    const double tent = std::max(0.0, 1.0 - std::abs(hu - q.tf_centre_hu) / q.tf_half_width_hu);
    const double g = std::clamp((gradient - q.tf_gradient_lo) / std::max(q.tf_gradient_hi - q.tf_gradient_lo, 1e-9), 0.0, 1.0);
    return q.tf_opacity_per_mm * tent * (1.0 - g);
  }

  /// The unit normal side * g / |g| turned towards the eye of a ray along `dir`; -dir where g is 0.
  [[nodiscard]] static glm::dvec3 facing_normal(const glm::dvec3& g, double side, const glm::dvec3& dir) noexcept {
    const double l = glm::length(g);
    const glm::dvec3 n = l > 0 ? g * (side / l) : -dir;
    return glm::dot(n, dir) > 0 ? -n : n;
  }

  /// The ray's span [t0, t1] mm inside the volume's box (index space, voxel centres 0..n-1)
  /// and max_distance_mm; empty (t1 <= t0) where it misses.
  void clip(const glm::dvec3& eye, const glm::dvec3& dir, const RenderParams& q, double& t0, double& t1) const noexcept {
    const glm::dvec3 oi = index_of(eye), di = m_ * dir;
    t0 = 0, t1 = q.max_distance_mm;
    for (int a = 0; a < 3; ++a) {
      const double lo = 0.0, hi = double(geometry_.size[a] - 1);
      if (std::abs(di[a]) < 1e-15) {
        if (oi[a] < lo || oi[a] > hi) t1 = -1;
        continue;
      }
      double ta = (lo - oi[a]) / di[a], tb = (hi - oi[a]) / di[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
  }
  /// Where the ray starts, by the field there (eye_hu at t0): in tissue, in fluid (cleansing
  /// only: the inverted wall alone), or in air (the first hit is searched).
  enum class Start { Air, Tissue, Fluid };
  template <bool Fluid, bool Cleansing>
  [[nodiscard]] static Start start_of(float eye_hu, double t0, const RenderParams& q) noexcept {
    if (eye_hu >= q.iso_hu && t0 == 0.0 && (!Fluid || !Cleansing || eye_hu < q.second_iso_hu)) return Start::Tissue;
    if (Fluid && Cleansing && eye_hu >= q.second_iso_hu && t0 == 0.0) return Start::Fluid;
    return Start::Air;
  }

  /// A ray's span in the volume (`clip`) and the field where it starts.
  struct RaySpan {
    double t0 = 0, t1 = 0;
    float eye_hu = 0;
  };

  /// One pixel, from its span and its first hit (found by `first_hits` for the rays that start
  /// in air; not found for the others) with the field's world derivatives there and (cleansing)
  /// the MIP behind it (`mips`).
  template <bool Fluid, bool Cleansing>
  void render_pixel(const Camera& cam, const glm::dvec3& dir, std::size_t i, const Frame& q, bool curvature,
                    const TaggingMeasurement* levels, RenderBuffers& out, const RaySpan& span, const Hit& first,
                    const Derivatives<float>& at_first, double mip_first) const {
    const glm::dvec3 eye = cam.eye;
    const glm::dvec3 up = -glm::normalize(q.gravity);
    out.depth[i] = std::numeric_limits<float>::infinity();
    out.initial_depth[i] = std::numeric_limits<float>::infinity();
    const double t0 = span.t0, t1 = span.t1;
    if (!(t1 > t0)) return;
    const bool exits_box = t1 < q.max_distance_mm;
    // a ray that runs out of the data in fluid or in the air-fluid layer meets no wall: it ends
    // at the exit with its own transition (no fake floor at the border)
    auto left_volume = [&](double t_initial_hit, double p_hit) {
      const glm::dvec3 exit = eye + dir * t1;
      const float exit_hu = field(exit);
      bool in_layer = false;
      if (levels && exit_hu >= q.iso_hu) {
        const float level = level_at_index(*levels, index_of(exit));
        in_layer = !std::isnan(level) && std::abs(glm::dot(exit, up) - double(level)) <
                                             2.0 * q.classifier.level_tolerance_voxels * levels_spacing(*levels);
      }
      if (!exits_box || !(exit_hu >= q.second_iso_hu || in_layer)) return false;
      out.depth[i] = float(t1);
      out.initial_depth[i] = float(t_initial_hit);
      out.fluid_depth[i] = float(t1 - t_initial_hit);
      out.position[i] = glm::vec3(eye + dir * t1);
      out.normal[i] = glm::vec3(-dir);
      out.p[i] = float(p_hit);
      out.reconstructed[i] = 1.0f;
      out.transition[i] = std::uint8_t(Transition::LeftVolume);
      return true;
    };
    const float eye_hu = span.eye_hu;
    Transition kind = Transition::AirTissue;
    double t_initial = 0, t_final = 0, p = 0;
    // the surfaces the final one is made of: the first (seen from its low side) and, under
    // fluid, the second (seen from its high side) or the partial-volume reconstruction
    glm::dvec3 n_first(0.0), n_second(0.0);
    double t_second_surface = -1;
    bool second_from_air = false;  // the second search left the tagged material into air and met the wall there
    const Start start = start_of<Fluid, Cleansing>(eye_hu, t0, q);
    if (start == Start::Tissue) {
      out.depth[i] = out.initial_depth[i] = 0.0f;
      out.position[i] = glm::vec3(eye);
      out.normal[i] = glm::vec3(-dir);
      out.transition[i] = std::uint8_t(Transition::EyeInTissue);
      return;
    }
    auto unit_normal = [&](const glm::dvec3& g, double side) { return facing_normal(g, side, dir); };
    bool eye_in_fluid = false;
    if constexpr (Fluid && Cleansing) {
      if (start == Start::Fluid) {  // the eye is in fluid: only the inverted wall
        Hit h = second_hit(eye, dir, 0.0, t1, q);
        if (!h.found) {
          left_volume(0.0, 1.0);
          return;
        }
        if (!h.from_air && q.half_maximum_wall) h.t = half_maximum(eye, dir, h.t, 0.0, q);
        t_initial = t_final = h.t;
        const glm::dvec3 g(world_derivatives(eye + dir * h.t, false).gradient);
        if (h.from_air) {  // up through the fluid level, then the wall in air
          n_first = unit_normal(g, -1.0);
          kind = Transition::AirTissue;
        } else {
          t_second_surface = h.t;
          n_second = unit_normal(g, 1.0);
          kind = Transition::FluidTissue;
          p = 1;
        }
        eye_in_fluid = true;
      }
    }
    if (!eye_in_fluid) {
      const Hit& h = first;
      if (!h.found) return;
      t_initial = t_final = h.t;
      const glm::dvec3 x1 = eye + dir * h.t;
      const Derivatives<float>& d = at_first;
      n_first = unit_normal(glm::dvec3(d.gradient), -1.0);
      if constexpr (Fluid && Cleansing) {
        const double glen = glm::length(glm::dvec3(d.gradient));
        const double mip = mip_first;
        bool level_hit = false;
        p = transition_probability(mip, glen, glm::dot(n_first, up), q.classifier);
        if (levels) {
          const float level = level_at_index(*levels, index_of(x1));
          const double distance = std::isnan(level) ? -1.0 : std::abs(glm::dot(x1, up) - double(level));
          const double tolerance = q.classifier.level_tolerance_voxels * levels_spacing(*levels);
          const double evidence = level_evidence(mip, distance, tolerance, glm::dot(n_first, up), q.classifier);
          p = level_probability(p, evidence, q.classifier);
          level_hit = evidence >= 0.5;
        }
        out.high_intensity[i] = float(p);
        if (p > 0) {
          // partial-volume pass: s tricubic steps, linear sub-samples between them
          const int s = level_hit ? 0 : int(std::floor(double(q.k) * std::abs(glm::dot(n_first, dir))));
          const double step = q.pv_step_voxels * mean_spacing_;
          double alpha = 0, t_acc = 0, t_last = h.t;
          glm::dvec3 n_acc(0.0);
          Derivatives<float> prev = d;
          for (int j = 1; j <= s && alpha < q.full_opacity; ++j) {
            const double tj = h.t + step * j;
            if (tj > t1) break;
            const Derivatives<float> cur = world_derivatives(eye + dir * tj, false);
            const double g0 = glm::length(glm::dvec3(prev.gradient)), g1 = glm::length(glm::dvec3(cur.gradient));
            const int subs = q.subsamples + 1;
            for (int k = 1; k <= subs && alpha < q.full_opacity; ++k) {
              const double u = double(k) / subs;
              const double v = (1 - u) * prev.value + u * cur.value, g = (1 - u) * g0 + u * g1;
              double a = 1.0 - std::exp(-tf_density(v, g, q) * step / subs);
              if (!(a >= 0.0)) a = 0.0;  // NaN voxels add no opacity
              const double w = (1 - alpha) * a;
              t_acc += w * (tj - step * (1 - u));
              n_acc += w * glm::mix(glm::dvec3(prev.gradient), glm::dvec3(cur.gradient), u);
              alpha += w;
            }
            prev = cur;
            t_last = tj;
          }
          const double t_dvr = alpha > 0 ? t_acc / alpha : t_last;
          // second, inverted surface from the last sample (rule 1 blends it with the DVR result)
          double t_c = t_dvr;
          const double a = std::min(alpha / q.full_opacity, 1.0);
          glm::dvec3 n_c = unit_normal(-n_acc, 1.0);
          bool second = false;
          if (alpha < q.full_opacity) {
            Hit h2 = second_hit(eye, dir, t_last, t1, q);
            if (!h2.found && p >= 0.5 && left_volume(h.t, p)) return;
            if (h2.found && !h2.from_air && q.half_maximum_wall) h2.t = half_maximum(eye, dir, h2.t, t_last, q);
            if (h2.found) {
              second = true;
              t_second_surface = h2.t;
              second_from_air = h2.from_air;
              n_second = unit_normal(glm::dvec3(world_derivatives(eye + dir * h2.t, false).gradient), h2.from_air ? -1.0 : 1.0);
              t_c = a * t_dvr + (1 - a) * h2.t;
              n_c = glm::normalize(a * n_c + (1 - a) * n_second);
            }
          }
          t_final = p * t_c + (1 - p) * h.t;  // rule 2
          n_second = n_c;
          kind = second && a < 0.5 ? Transition::AirFluidTissue : (alpha > 0.05 ? Transition::Reconstructed : Transition::AirTissue);
          if (std::abs(t_final - h.t) > 0.25 * mean_spacing_) out.reconstructed[i] = 1.0f;  // rule 3
        }
      }
    }
    const glm::dvec3 x = eye + dir * t_final;
    glm::dvec3 n = p > 0 && glm::length(n_second) > 0 ? p * n_second + (1 - p) * n_first : n_first;
    n = glm::length(n) > 0 ? glm::normalize(n) : -dir;
    out.depth[i] = float(t_final);
    out.initial_depth[i] = float(t_initial);
    out.fluid_depth[i] = float(t_final - t_initial);
    out.position[i] = glm::vec3(x);
    out.normal[i] = glm::vec3(n);
    out.p[i] = float(p);
    out.transition[i] = std::uint8_t(kind);
    if (curvature) {
      // at the true surface that dominates the pixel, seen from its side
      const bool use_second = p >= 0.5 && t_second_surface >= 0;
      const Derivatives<float> d = world_derivatives(eye + dir * (use_second ? t_second_surface : t_initial), true);
      const Orientation side = use_second && !second_from_air ? Orientation::FromHigh : Orientation::FromLow;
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
      const glm::dvec3 x1 = eye + dirs[r] * hits[r].t, inward = -facing_normal(glm::dvec3(at_hits[j++].gradient), -1.0, dirs[r]);
      for (std::size_t i = 1; i <= n; ++i) {
        const glm::dvec3 p = index_of(x1 + inward * (double(i) * q.classifier.mip_step_mm));
        xs.push_back(p.x), ys.push_back(p.y), zs.push_back(p.z);
      }
    }
    std::vector<float> values(xs.size());
    sample_values(sampler_, xs.data(), ys.data(), zs.data(), xs.size(), values.data());
    std::vector<double> out(at_hits.size(), -3.0e38);
    for (std::size_t j = 0; j < out.size(); ++j)
      for (std::size_t i = 0; i < n; ++i) {
        const double f = to_hu(values[j * n + i]);
        if (f > out[j]) out[j] = f;
      }
    return out;
  }

  /// mm per voxel along the axis the levels were measured on (the level tolerance's unit)
  [[nodiscard]] double levels_spacing(const TaggingMeasurement& m) const noexcept {
    return m.axis >= 0 ? geometry_.spacing[m.axis] : mean_spacing_;
  }

  template <bool Fluid, bool Cleansing>
  void render_all(const Camera& cam, const Frame& q, RenderBuffers& out, unsigned threads, bool curvature,
                  const TaggingMeasurement* levels) const {
    constexpr std::uint32_t tile = 16;
    const std::uint32_t tx = (out.width + tile - 1) / tile, ty = (out.height + tile - 1) / tile;
    const float eye_hu = field(cam.eye);  // where every ray that starts at the eye starts (t0 = 0)
    detail::parallel_for(std::uint64_t(tx) * ty, threads, [&](std::uint64_t t) {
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
          const bool air = span.t1 > span.t0 && start_of<Fluid, Cleansing>(span.eye_hu, span.t0, q) == Start::Air;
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
      sample_many<NeedValue | NeedGradient>(sampler_, at.data(), at.size(), first.data());
      for (auto& d : first) d = world_of(d);
      std::vector<double> mip;
      if constexpr (Fluid && Cleansing) mip = mips(cam.eye, dirs, hits, first, q);
      for (std::size_t r = 0, j = 0; r < pixels.size(); ++r) {
        const bool hit = hits[r].found;
        render_pixel<Fluid, Cleansing>(cam, dirs[r], pixels[r], q, curvature, levels, out, spans[r], hits[r],
                                       hit ? first[j] : Derivatives<float>{}, hit && !mip.empty() ? mip[j] : 0.0);
        j += hit;
      }
    });
  }

  VolumeView<const T> view_;
  CubicBSplineSampler<T, float> sampler_;
  std::unique_ptr<TaggingCache> cache_ = std::make_unique<TaggingCache>();
  Geometry geometry_;
  glm::dmat3 m_{1.0};
  double mean_spacing_ = 1.0;
  glm::u64vec3 nb_{0};
  std::vector<float> bricks_;     // dilated maximum per brick, HU
  std::vector<float> brick_min_;  // dilated minimum per brick, HU
  std::vector<glm::vec3> brick_slope_;  // per brick, the largest difference of neighbouring voxels along x, y, z there, HU
};

}  // namespace endocast
