#pragma once
/// @file render/bricks.hpp
/// @brief The empty-space skipping bricks of a volume, shared by the CPU and GPU ray programs:
/// per brick of `Bricks::edge`^3 voxels (x fastest), the maximum and minimum of the tricubic
/// B-spline field over the brick's support (HU), a bound on its slope along each axis
/// (HU per voxel), and, per threshold, each brick's chessboard distance to the nearest brick
/// that may hold the crossing.
///
/// Degenerate cases: a NaN voxel in a brick's support makes its maximum and slopes +inf and its
/// minimum -inf, so that brick is never skipped.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "../detail/parallel.hpp"
#include "../ray/hit_search.hpp"
#include "../volume.hpp"

namespace endocast {

/// The skipping bricks of one volume (see the file comment).
class Bricks {
public:
  static constexpr std::uint64_t edge = 4;  ///< voxels per brick along each axis

  Bricks() = default;
  template <class T>
  Bricks(const VolumeView<const T>& view, unsigned threads) {
    build(view, threads);
  }

  /// Bricks along x, y, z.
  [[nodiscard]] const glm::u64vec3& grid() const noexcept { return grid_; }
  /// Per brick, the maximum of the field over its B-spline support, HU.
  [[nodiscard]] const std::vector<float>& max() const noexcept { return max_; }
  /// Per brick, the minimum of the field over its B-spline support, HU.
  [[nodiscard]] const std::vector<float>& min() const noexcept { return min_; }
  /// Per brick, the largest difference of neighbouring voxels along x, y, z in its support (HU):
  /// a bound on the field's slope per voxel along each axis there.
  [[nodiscard]] const std::vector<glm::vec3>& slope() const noexcept { return slope_; }

  /// Per brick (x fastest), the chessboard distance in bricks, capped at 255, to the nearest
  /// brick that may hold a crossing of `iso_hu` (rising: its dilated maximum reaches iso; falling:
  /// its dilated minimum does; a NaN voxel in its support: it may): 0 for those bricks. Every
  /// brick closer than that to an empty one is empty too, so a ray in an empty brick at distance
  /// d passes the cube of 2d - 1 bricks around it unsampled. Computed once per threshold and
  /// crossing (the last 8 are kept; thread-safe).
  [[nodiscard]] std::shared_ptr<const std::vector<std::uint8_t>> distances(float iso_hu, Crossing crossing) const {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    for (const auto& entry : cache_->distances)
      if (entry.iso == iso_hu && entry.crossing == crossing) return entry.distances;
    if (cache_->distances.size() >= 8) cache_->distances.erase(cache_->distances.begin());
    cache_->distances.push_back({iso_hu, crossing, std::make_shared<const std::vector<std::uint8_t>>(chessboard_distances(iso_hu, crossing))});
    return cache_->distances.back().distances;
  }

private:
  struct DistanceEntry {
    float iso;
    Crossing crossing;
    std::shared_ptr<const std::vector<std::uint8_t>> distances;
  };
  struct Cache {
    std::mutex mutex;
    std::vector<DistanceEntry> distances;
  };

  // distances(): two raster passes of the 26-neighbour chamfer with unit weights, which
  // is exactly the chessboard distance
  [[nodiscard]] std::vector<std::uint8_t> chessboard_distances(float iso, Crossing crossing) const {
    const float sign = crossing == Crossing::Rising ? 1.0f : -1.0f;
    const std::vector<float>& bound = crossing == Crossing::Rising ? max_ : min_;
    std::vector<std::uint8_t> d(bound.size());
    for (std::size_t b = 0; b < d.size(); ++b) d[b] = sign * (bound[b] - iso) < 0.0f ? 255 : 0;
    const auto nx = std::int64_t(grid_.x), ny = std::int64_t(grid_.y), nz = std::int64_t(grid_.z);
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

  template <class T>
  void build(const VolumeView<const T>& view, unsigned threads) {
    const glm::u64vec3 n = view.size();
    grid_ = (n + glm::u64vec3(edge - 1)) / glm::u64vec3(edge);
    max_.assign(grid_.x * grid_.y * grid_.z, 0.0f);
    min_.assign(grid_.x * grid_.y * grid_.z, 0.0f);
    slope_.assign(grid_.x * grid_.y * grid_.z, glm::vec3(0.0f));
    auto to_hu = [&](float stored) { return float(view.rescale().slope) * stored + float(view.rescale().intercept); };
    const float hu_per_stored = float(std::abs(view.rescale().slope));
    constexpr float inf = std::numeric_limits<float>::infinity();
    // The field inside a brick reads voxels up to 2 beyond it (B-spline support, clamped); its
    // derivative along an axis is a convex combination of the differences of neighbouring voxels
    // there along that axis, so the largest of those bounds it. Each brick's window of 9 voxels
    // per axis is reduced along x for every row, then along z into one plane per brick slab,
    // then along y: the same maxima and minima as visiting every window, for a fraction of the
    // loads. NaN: the maximum and slopes are infinite, the minimum minus infinite (never skipped).
    auto c = [](std::int64_t i, std::uint64_t size) { return std::uint64_t(std::clamp<std::int64_t>(i, 0, std::int64_t(size) - 1)); };
    enum { Max, Min, Sx, Sy, Sz, Quantities };
    detail::parallel_for(grid_.z, threads, [&](std::uint64_t bz) {
      // per quantity, a plane of (bx, y): the window's reduction over x and this slab's z
      std::vector<float> plane(std::size_t(Quantities) * grid_.x * n.y);
      for (std::size_t i = 0; i < plane.size(); ++i) plane[i] = (i / (grid_.x * n.y)) == Min ? inf : (i / (grid_.x * n.y)) == Max ? -inf : 0.0f;
      auto at = [&](int quantity, std::uint64_t bx, std::uint64_t y) -> float& {
        return plane[(std::size_t(quantity) * n.y + y) * grid_.x + bx];
      };
      for (std::int64_t z = std::int64_t(bz * edge) - 2; z <= std::int64_t(bz * edge + edge) + 2; ++z) {
        const std::uint64_t cz = c(z, n.z), cz1 = c(z + 1, n.z);
        for (std::uint64_t y = 0; y < n.y; ++y) {
          const std::uint64_t cy1 = c(std::int64_t(y) + 1, n.y);
          for (std::uint64_t bx = 0; bx < grid_.x; ++bx) {
            float m = at(Max, bx, y), lo = at(Min, bx, y), sx = at(Sx, bx, y), sy = at(Sy, bx, y), sz = at(Sz, bx, y);
            for (std::int64_t x = std::int64_t(bx * edge) - 2; x <= std::int64_t(bx * edge + edge) + 2; ++x) {
              const std::uint64_t cx = c(x, n.x);
              const float v = float(view(cx, y, cz));
              m = std::isnan(v) ? inf : std::max(m, v);
              lo = std::isnan(v) ? -inf : std::min(lo, v);
              const float dx = v - float(view(c(x + 1, n.x), y, cz)), dy = v - float(view(cx, cy1, cz)),
                          dz = v - float(view(cx, y, cz1));
              sx = std::isnan(dx) ? inf : std::max(sx, std::abs(dx));
              sy = std::isnan(dy) ? inf : std::max(sy, std::abs(dy));
              sz = std::isnan(dz) ? inf : std::max(sz, std::abs(dz));
            }
            at(Max, bx, y) = m, at(Min, bx, y) = lo, at(Sx, bx, y) = sx, at(Sy, bx, y) = sy, at(Sz, bx, y) = sz;
          }
        }
      }
      for (std::uint64_t by = 0; by < grid_.y; ++by)
        for (std::uint64_t bx = 0; bx < grid_.x; ++bx) {
          float m = -inf, lo = inf;
          glm::vec3 slope(0.0f);
          for (std::int64_t y = std::int64_t(by * edge) - 2; y <= std::int64_t(by * edge + edge) + 2; ++y) {
            const std::uint64_t cy = c(y, n.y);
            m = std::max(m, at(Max, bx, cy));
            lo = std::min(lo, at(Min, bx, cy));
            slope = glm::max(slope, glm::vec3(at(Sx, bx, cy), at(Sy, bx, cy), at(Sz, bx, cy)));
          }
          const std::uint64_t b = bx + grid_.x * (by + grid_.y * bz);
          max_[b] = to_hu(m);
          min_[b] = to_hu(lo);
          slope_[b] = slope * hu_per_stored;
        }
    });
  }

  glm::u64vec3 grid_{0};
  std::vector<float> max_, min_;
  std::vector<glm::vec3> slope_;
  std::unique_ptr<Cache> cache_ = std::make_unique<Cache>();
};

}  // namespace endocast
