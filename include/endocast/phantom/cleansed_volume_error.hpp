#pragma once
/// @file phantom/cleansed_volume_error.hpp
/// @brief How a cleansed volume (cleanse/cleansed_volume.hpp) agrees with the phantom's truth.
///
/// `measure_cleansed_volume(phantom, original, cleansed)`:
///  - the cleansed volume's surface at `surface_hu` (-500 HU): every crossing on an edge between
///    two neighbouring voxel centres (linear between them, as marching cubes places its
///    vertices) within `near_tagged_mm` of the true tagged material, its signed distance to the
///    true mucosa (positive: in the wall). A crossing is under fluid where the true material a
///    half millimetre into the lumen from its closest mucosa point, or at the crossing itself,
///    is fluid; under stool likewise; the rest is the wall in air near tagged material;
///  - tagged voxels left: voxels brighter than `tagged_hu` after cleansing whose centre lies in
///    the true lumen (air, fluid, stool) at least one mean voxel spacing from the mucosa (the
///    voxels that straddle the wall are partial volume of tissue and lumen), except in fluid
///    whose true HU there (the phantom's smooth spread, `fluid_hu_at`) is itself no brighter
///    than `tagged_hu`: such fluid is not tagged, and only noise lifts a voxel of it above;
///  - changed voxels and how far each lies from the true tagged material (the centres of fluid
///    and stool voxels, looked for within two voxels of a changed voxel and among those brighter
///    than tissue + 100 HU before cleansing: a tagged voxel missed only makes the distance larger).
/// Frame: world mm. Cost: one foot-point search per crossing near tagged material.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../analysis/distance_transform.hpp"
#include "../analysis/tagging.hpp"
#include "../cleanse/cleansed_volume.hpp"
#include "../detail/parallel.hpp"
#include "phantom.hpp"

namespace endocast {

/// Agreement of a cleansed volume with the truth (lengths mm).
struct CleansedVolumeError {
  struct Distances {
    std::uint64_t count = 0;
    double median = 0, p95 = 0, mean_signed = 0;  ///< of |distance|; signed: positive into the wall
  };
  Distances under_fluid, under_stool, air_near_tagged;
  std::uint64_t tagged_left = 0;        ///< bright voxels in the true lumen
  std::uint64_t changed = 0;            ///< voxels the cleansing changed
  std::uint64_t changed_far = 0;        ///< of those, farther than `far_mm` from true tagged material
  double changed_max_mm = 0;            ///< the largest such distance
};

struct CleansedVolumeErrorParams {
  double surface_hu = -500.0;
  double tagged_hu = 200.0;
  double near_tagged_mm = 5.0;
  double far_mm = 3.0;
  unsigned threads = 0;
};

namespace detail {

inline CleansedVolumeError::Distances summarise_distances(std::vector<double> d) {
  CleansedVolumeError::Distances s;
  s.count = d.size();
  if (d.empty()) return s;
  double sum = 0;
  for (double& x : d) sum += x, x = std::abs(x);
  s.mean_signed = sum / double(d.size());
  s.median = quantile(d, 0.5), s.p95 = quantile(d, 0.95);
  return s;
}

}  // namespace detail

/// Measures `cleansed` against the truth of `phantom`, whose volume `original` is (see the
/// file comment). Throws `Error` when the two volumes differ in size.
template <class T>
CleansedVolumeError measure_cleansed_volume(const Phantom& phantom, const Volume<T>& original, const CleansedVolume<T>& cleansed,
                                            const CleansedVolumeErrorParams& params = {}) {
  const Geometry& g = original.geometry();
  if (cleansed.volume.size() != g.size || cleansed.changes.size() != g.size)
    throw Error("cleansed volume", "the cleansed volume's size differs from the original's");
  const std::int64_t n[3] = {std::int64_t(g.size.x), std::int64_t(g.size.y), std::int64_t(g.size.z)};
  const std::uint64_t count = original.voxel_count();
  const Rescale r = original.rescale(), rc = cleansed.volume.rescale();
  auto centre = [&](std::uint64_t k) {
    const std::uint64_t x = k % g.size.x, y = (k / g.size.x) % g.size.y, z = k / (g.size.x * g.size.y);
    return g.index_to_world(glm::dvec3(double(x), double(y), double(z)));
  };
  auto tagged_material = [](Material m) { return m == Material::Fluid || m == Material::Stool; };

  // the true tagged material at the voxel centres, and the distance to it
  const double bright = cleansed.tissue_hu + 100.0;
  std::vector<std::uint8_t> truth(count, 0);  // 2: to look at
  for (std::int64_t z = 0, k = 0; z < n[2]; ++z)
    for (std::int64_t y = 0; y < n[1]; ++y)
      for (std::int64_t x = 0; x < n[0]; ++x, ++k) {
        if (cleansed.changes.data()[k] == 0) continue;
        for (std::int64_t c = std::max<std::int64_t>(0, z - 2); c <= std::min(n[2] - 1, z + 2); ++c)
          for (std::int64_t b = std::max<std::int64_t>(0, y - 2); b <= std::min(n[1] - 1, y + 2); ++b)
            for (std::int64_t a = std::max<std::int64_t>(0, x - 2); a <= std::min(n[0] - 1, x + 2); ++a)
              truth[std::size_t(a + n[0] * (b + n[1] * c))] = 2;
      }
  detail::parallel_for(std::uint64_t(n[2]), params.threads, [&](std::uint64_t z) {
    const std::uint64_t slab = g.size.x * g.size.y;
    for (std::uint64_t k = z * slab; k < (z + 1) * slab; ++k)
      truth[k] = (truth[k] == 2 || r.to_hu(double(original.data()[k])) > bright) && tagged_material(phantom.material(centre(k)));
  });
  const std::vector<float> d2 = squared_distance_mm2(truth, g.size, g.spacing, params.threads);

  CleansedVolumeError e;
  const double far2 = params.far_mm * params.far_mm, near2 = params.near_tagged_mm * params.near_tagged_mm;
  const double mean_spacing = (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0;
  std::mutex mutex;
  std::vector<double> under_fluid, under_stool, in_air;
  double changed_max2 = 0;
  detail::parallel_for(std::uint64_t(n[2]), params.threads, [&](std::uint64_t z) {
    std::vector<double> fluid_here, stool_here, air_here;
    std::uint64_t changed = 0, far = 0, left = 0;
    double max2 = 0;
    const std::uint64_t slab = g.size.x * g.size.y;
    for (std::uint64_t k = z * slab; k < (z + 1) * slab; ++k) {
      if (cleansed.changes.data()[k] != 0) {
        ++changed;
        if (double(d2[k]) > far2) ++far;
        max2 = std::max(max2, double(d2[k]));
      }
      const double hu = rc.to_hu(double(cleansed.volume.data()[k]));
      if (hu > params.tagged_hu) {
        const glm::dvec3 p = centre(k);
        if (phantom.lumen_function(p) < -mean_spacing) {
          const Material m = phantom.material(p);
          // fluid that the phantom's spread left no brighter than the threshold is not tagged:
          // only its noise can lift a voxel of it above
          const bool untagged_fluid = m == Material::Fluid && phantom.fluid_hu_at(p) <= params.tagged_hu;
          if ((m == Material::Air || tagged_material(m)) && !untagged_fluid) ++left;
        }
      }
      if (double(d2[k]) > near2) continue;
      const std::uint64_t x = k % g.size.x, y = (k / g.size.x) % g.size.y;
      const std::uint64_t c[3] = {x, y, z};
      for (int a = 0; a < 3; ++a) {
        if (c[a] + 1 >= g.size[a]) continue;
        const std::uint64_t stride = a == 0 ? 1 : a == 1 ? g.size.x : slab;
        const double h0 = hu - params.surface_hu, h1 = rc.to_hu(double(cleansed.volume.data()[k + stride])) - params.surface_hu;
        if (!(h0 * h1 < 0)) continue;
        glm::dvec3 index{double(x), double(y), double(z)};
        index[a] += h0 / (h0 - h1);
        const glm::dvec3 p = g.index_to_world(index);
        const glm::dvec3 foot = phantom.closest_mucosa_point(p);
        const double signed_mm = phantom.signed_distance_to_mucosa(p);
        glm::dvec3 into_lumen(0.0);
        constexpr double h = 1e-3;
        for (int b = 0; b < 3; ++b) {
          glm::dvec3 dp(0.0);
          dp[b] = h;
          into_lumen[b] = phantom.lumen_function(foot - dp) - phantom.lumen_function(foot + dp);
        }
        const double len = glm::length(into_lumen);
        const Material beside = len > 0 ? phantom.material(foot + into_lumen * (0.5 / len)) : Material::Tissue;
        const Material at = phantom.material(p);
        if (beside == Material::Fluid || at == Material::Fluid)
          fluid_here.push_back(signed_mm);
        else if (beside == Material::Stool || at == Material::Stool)
          stool_here.push_back(signed_mm);
        else
          air_here.push_back(signed_mm);
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    under_fluid.insert(under_fluid.end(), fluid_here.begin(), fluid_here.end());
    under_stool.insert(under_stool.end(), stool_here.begin(), stool_here.end());
    in_air.insert(in_air.end(), air_here.begin(), air_here.end());
    e.changed += changed, e.changed_far += far, e.tagged_left += left;
    changed_max2 = std::max(changed_max2, max2);
  });
  e.changed_max_mm = std::sqrt(changed_max2);
  e.under_fluid = detail::summarise_distances(std::move(under_fluid));
  e.under_stool = detail::summarise_distances(std::move(under_stool));
  e.air_near_tagged = detail::summarise_distances(std::move(in_air));
  return e;
}

}  // namespace endocast
