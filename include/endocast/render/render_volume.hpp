#pragma once
/// @file render/render_volume.hpp
/// @brief What both ray programs (CPU and GPU) need of one volume: its view and geometry, the
/// index <-> world transform, the tricubic B-spline sampler, the skipping bricks, and its
/// tagging per gravity (measured once, cached), from which the derived render parameters come.
/// A temporary volume is refused at compile time: the view would outlive it.

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "../analysis/tagging.hpp"
#include "../sampling/cubic_bspline.hpp"
#include "../volume.hpp"
#include "bricks.hpp"
#include "params.hpp"

namespace endocast {

/// One volume as the ray programs read it (see the file comment). Thread-safe to share.
template <class T>
class RenderVolume {
public:
  template <class V>
  explicit RenderVolume(const V& volume, unsigned threads = 0) : view_(const_view(volume)), sampler_(view_) {
    view_.geometry().validate("volume", view_.type());
    geometry_ = view_.geometry();
    m_ = index_per_world<double>(geometry_);
    mean_spacing_ = (geometry_.spacing.x + geometry_.spacing.y + geometry_.spacing.z) / 3.0;
    bricks_ = Bricks(view_, threads);
  }
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(RenderVolume)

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
  /// A stored value in HU.
  [[nodiscard]] float to_hu(float stored) const noexcept {
    return float(view_.rescale().slope) * stored + float(view_.rescale().intercept);
  }
  [[nodiscard]] glm::dvec3 index_of(const glm::dvec3& world) const noexcept { return m_ * (world - geometry_.origin); }
  /// mm per voxel along the axis a tagging measured its levels on (the level tolerance's unit).
  [[nodiscard]] double levels_spacing(const TaggingMeasurement& m) const noexcept {
    return m.axis >= 0 ? geometry_.spacing[m.axis] : mean_spacing_;
  }

  [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] double mean_spacing() const noexcept { return mean_spacing_; }
  [[nodiscard]] const glm::dmat3& index_per_world_matrix() const noexcept { return m_; }
  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return view_; }
  [[nodiscard]] const CubicBSplineSampler<T, float>& sampler() const noexcept { return sampler_; }
  [[nodiscard]] const Bricks& bricks() const noexcept { return bricks_; }

private:
  struct TaggingCache {
    std::mutex mutex;
    std::vector<std::pair<glm::dvec3, std::unique_ptr<TaggingMeasurement>>> entries;
  };
  VolumeView<const T> view_;
  CubicBSplineSampler<T, float> sampler_;
  std::unique_ptr<TaggingCache> cache_ = std::make_unique<TaggingCache>();
  Geometry geometry_;
  glm::dmat3 m_{1.0};
  double mean_spacing_ = 1.0;
  Bricks bricks_;
};

}  // namespace endocast
