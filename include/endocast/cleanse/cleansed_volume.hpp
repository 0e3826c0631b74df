#pragma once
/// @file cleanse/cleansed_volume.hpp
/// @brief The cleansed CT volume for 2D reading: tagged fluid and stool turned to air, the wall
/// under them kept where it is, the air-fluid partial-volume layer removed.
///
/// Method (the renderer's thresholds, docs/cleansing.md "Defaults"; index space inside):
///  1. the lumen as the mesh extraction finds it (mesh/surface_extraction.hpp, stages 1 and 2):
///     the B-spline field at the voxels, air (< iso) flood-filled from the seeds, then tagged
///     material (> second iso) next to that air; and films, tagged material thinner than the
///     blur whose peak stays below the second iso: what is brighter than `film_hu` (on a fluid
///     level the tagging measured, within the classifier's level tolerance, down to 3.5
///     standard deviations of the field's noise above tissue: a pool's shores) within two
///     voxels of that air, grown through the same, where it is connected to material brighter
///     than the second iso (a film alone, which noise on the wall or bright plastic can mimic,
///     is left as it is);
///  2. the band: voxels within `band_mm` of that tagged material (exact Euclidean distance),
///     where the partial-volume transitions lie; nothing farther away is changed;
///  3. each band voxel is a mix of two materials, and which two is decided along its gradient,
///     as the classifier decides along the normal: when the field crosses the iso downhill and
///     the lower of the second iso and the film edge there uphill, both within `probe_mm` and the two
///     crossings within one edge width of each other and the voxel within 0.9 edge widths of
///     the second, the voxel lies between air and tagged material (the air-fluid layer, the
///     sides of stool, a film's air side): air. Otherwise,
///     where the field is above tissue, it lies between tissue and tagged material (the wall
///     under fluid): with s = (f - tissue) / (F - tissue) the tagged share (f the field at the
///     voxel, F the local fluid: the highest field one edge width uphill of the half maximum),
///     the tagged share is exchanged for air, v' = v - s (F - air), where the half maximum lies
///     within 0.8 band widths uphill and s is above `faint_share` (the half maximum between
///     tissue and the brightest tagged field within the band, or, for a voxel as bright as a
///     film, between tissue and the brightest field along its line where that is dimmer). The
///     half maximum between tissue and the local fluid, where the true wall lies whatever the
///     fluid's HU, maps to the iso (air + tissue) / 2, and the voxel's noise is kept.
///     A shallow pool, thinner than four widths of its edge, peaks below its fluid, and its air
///     is within the blur of the wall: there the profile along the gradient (the probe behind
///     and twice ahead) is fitted with three materials, tissue, fluid of unknown HU and depth,
///     air, each edge with its own width (`detail::fit_film_profile`), and the fit's fluid share
///     at the voxel is exchanged instead; only where the fit explains the profile within 0.5 %
///     of the fluid's contrast and the film's top lies on a fluid level the tagging measured.
/// Air is 2 iso - tissue (the air peak when the iso was derived). Frame: index space; the
/// result has the input's geometry, rescale and voxel type (integers rounded and clamped).
/// Error: on the phantom presets, the cleansed volume's -500 HU surface under the fluid lies
/// within the figures of docs/volume-cleansing-report.md (`endocast report cleanse`).
/// Degenerate cases: no tagged material next to the lumen gives the volume unchanged with a
/// `note` saying so; a zero gradient in the band counts as the wall (no air side found); NaN
/// voxels are left as they are.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "../analysis/distance_transform.hpp"
#include "../detail/parallel.hpp"
#include "../error.hpp"
#include "../mesh/surface_extraction.hpp"
#include "../render/params.hpp"
#include "../sampling/derivatives.hpp"
#include "../sampling/trilinear.hpp"
#include "../volume.hpp"

namespace endocast {

/// Knobs of `cleanse_volume`. NaN fields are derived from the volume by the renderer's rules
/// (resolve_render_params), so that the cleansed volume follows the frames' classifier.
struct CleanseParams {
  static constexpr double derive = std::numeric_limits<double>::quiet_NaN();
  double iso_hu = derive;         ///< air -> tissue; the cleansed wall's surface
  double second_iso_hu = derive;  ///< tagged material is brighter
  double tissue_hu = derive;
  double edge_width_mm = derive;  ///< 10-90 % rise of an air-fluid edge
  double band_mm = derive;        ///< how far from tagged material voxels change (derived: 1.5 edge
                                  ///< widths, at least the largest spacing, at most 2.5 mm)
  double probe_mm = derive;       ///< how far along the gradient the two materials are looked for
                                  ///< (derived: the band, at least one edge width)
  double film_hu = derive;        ///< a film of tagged material thinner than the blur peaks above
                                  ///< this (derived: half way from tissue to the second iso, and at
                                  ///< least 2.1 times the air's noise above tissue)
  double faint_share = 0.04;      ///< a tagged share below this (tissue's noise) leaves a voxel as
                                  ///< it is; up to twice this the exchange fades in
  glm::dvec3 seed{derive};        ///< a world point in the lumen; NaN: `extra_seeds` alone
  std::vector<glm::dvec3> extra_seeds;  ///< more lumen points (a centreline's)
  glm::dvec3 gravity{0.0, 1.0, 0.0};    ///< world (LPS) unit, for the tagging measurement
  TransitionParams classifier;
  unsigned threads = 0;
  /// Hears the fraction done (0 to 1, never decreasing) on the calling thread; must not throw.
  std::function<void(double)> progress;

  /// The renderer's thresholds and gravity (resolved or not); the seeds are left to set.
  static CleanseParams like(const RenderParams& r) {
    CleanseParams c;
    c.iso_hu = r.iso_hu, c.second_iso_hu = r.second_iso_hu, c.tissue_hu = r.tissue_hu, c.edge_width_mm = r.edge_width_mm;
    c.gravity = r.gravity, c.classifier = r.classifier;
    return c;
  }
};

/// What the cleansing did to a voxel.
enum class CleanseChange : std::uint8_t {
  None = 0,    ///< unchanged
  Tagged = 1,  ///< tagged material, now air
  Layer = 2,   ///< between air and tagged material (the partial-volume layer), now air
  Wall = 3,    ///< between tissue and tagged material: the tagged share exchanged for air
};

/// The cleansed volume and what changed.
template <class T>
struct CleansedVolume {
  Volume<T> volume;                 ///< the input's geometry, rescale and type
  Volume<std::uint8_t> changes;     ///< `CleanseChange` per voxel, the input's geometry
  std::uint64_t tagged = 0, layer = 0, wall = 0;  ///< voxels of each change
  double air_hu = 0, tissue_hu = 0, iso_hu = 0, second_iso_hu = 0, film_hu = 0, edge_mm = 0, band_mm = 0, probe_mm = 0;  ///< as used
  std::string note;                 ///< why nothing changed (empty when something did)
};

namespace detail {

// the longest probe, in steps: a longer probe takes longer steps
inline constexpr int cleanse_probe_steps = 64;

// in place: each value becomes the largest within `radius` voxels along the axis (a box)
inline void running_max_axis(std::vector<float>& a, const std::int64_t dim[3], int axis, std::int64_t radius, unsigned threads) {
  const std::int64_t strides[3] = {1, dim[0], dim[0] * dim[1]};
  const std::int64_t n = dim[axis], stride = strides[axis];
  const int u_axis = axis == 0 ? 1 : 0, v_axis = axis == 2 ? 1 : 2;
  parallel_for(std::uint64_t(dim[v_axis]), threads, [&](std::uint64_t v) {
    std::vector<float> line(static_cast<std::size_t>(n));
    for (std::int64_t u = 0; u < dim[u_axis]; ++u) {
      float* base = a.data() + std::int64_t(v) * strides[v_axis] + u * strides[u_axis];
      for (std::int64_t i = 0; i < n; ++i) line[std::size_t(i)] = base[i * stride];
      for (std::int64_t i = 0; i < n; ++i) {
        float m = -std::numeric_limits<float>::infinity();
        for (std::int64_t j = std::max<std::int64_t>(0, i - radius); j <= std::min(n - 1, i + radius); ++j) m = std::max(m, line[std::size_t(j)]);
        base[i * stride] = m;
      }
    }
  });
}

// A film of tagged material over the wall, along one line (u in mm): tissue before `wall`,
// tagged material of HU `fluid` from there for `thickness`, air beyond, each edge a Gaussian
// blur of its own width along the line (`wall_sigma`, `top_sigma`: the line crosses the wall
// and the film's top, a level, at different angles). A film thinner than the blur peaks below
// its fluid, so the two-material share (f - tissue) / (peak - tissue) overstates the tagged part
// at the wall.
struct FilmProfile {
  double wall = 0, thickness = 0, fluid = 0, wall_sigma = 1, top_sigma = 1;
  double rms = std::numeric_limits<double>::infinity();  ///< HU, of the fit
  static double normal_cdf(double x) { return 0.5 * std::erfc(-x * 0.7071067811865476); }
  [[nodiscard]] double value_at(double u, double tissue, double air) const {
    return tissue + (fluid - tissue) * normal_cdf((u - wall) / wall_sigma) - (fluid - air) * normal_cdf((u - wall - thickness) / top_sigma);
  }
  /// What the cleansing takes away at u: the field less tissue's own edge against air at `wall`.
  [[nodiscard]] double tagged_hu_at(double u, double air) const {
    return (fluid - air) * (normal_cdf((u - wall) / wall_sigma) - normal_cdf((u - wall - thickness) / top_sigma));
  }
};

// Levenberg-Marquardt on the five parameters over samples f[i] at u0 + i du, from `guess`
// (the caller's: the profile's half-way crossings); the widths kept at least `min_sigma`, the
// thickness at least 0 and the fluid above tissue.
inline FilmProfile fit_film_profile(const float* f, int count, double u0, double du, double tissue, double air, double min_sigma,
                                    FilmProfile guess) {
  constexpr int np = 5;
  constexpr double inv_sqrt_2pi = 0.3989422804014327;
  auto sse_of = [&](const FilmProfile& p, double* jtj, double* jtr) {
    double sse = 0;
    if (jtj) std::fill(jtj, jtj + np * np, 0.0), std::fill(jtr, jtr + np, 0.0);
    for (int i = 0; i < count; ++i) {
      const double u = u0 + du * i, a = (u - p.wall) / p.wall_sigma, b = (u - p.wall - p.thickness) / p.top_sigma;
      const double ca = FilmProfile::normal_cdf(a), cb = FilmProfile::normal_cdf(b);
      const double r = double(f[i]) - (tissue + (p.fluid - tissue) * ca - (p.fluid - air) * cb);
      sse += r * r;
      if (!jtj) continue;
      const double pa = inv_sqrt_2pi * std::exp(-0.5 * a * a), pb = inv_sqrt_2pi * std::exp(-0.5 * b * b);
      const double ga = (p.fluid - tissue) * pa, gb = (p.fluid - air) * pb;
      const double j[np] = {-ga / p.wall_sigma + gb / p.top_sigma, gb / p.top_sigma, ca - cb, -ga * a / p.wall_sigma, gb * b / p.top_sigma};
      for (int x = 0; x < np; ++x) {
        jtr[x] += j[x] * r;
        for (int y = 0; y < np; ++y) jtj[np * x + y] += j[x] * j[y];
      }
    }
    return sse;
  };
  FilmProfile p = guess;
  double jtj[np * np], jtr[np];
  double sse = sse_of(p, jtj, jtr), lambda = 1e-3;
  for (int it = 0; it < 24; ++it) {
    // (J^T J + lambda diag) x = J^T r, by elimination with partial pivoting
    double a[np][np + 1];
    for (int r = 0; r < np; ++r) {
      for (int c = 0; c < np; ++c) a[r][c] = jtj[np * r + c];
      a[r][r] *= 1.0 + lambda;
      a[r][np] = jtr[r];
    }
    bool singular = false;
    for (int c = 0; c < np && !singular; ++c) {
      int best = c;
      for (int r = c + 1; r < np; ++r)
        if (std::abs(a[r][c]) > std::abs(a[best][c])) best = r;
      if (!(std::abs(a[best][c]) > 0)) singular = true;
      if (singular) break;
      for (int k = 0; k <= np; ++k) std::swap(a[c][k], a[best][k]);
      for (int r = c + 1; r < np; ++r) {
        const double m = a[r][c] / a[c][c];
        for (int k = c; k <= np; ++k) a[r][k] -= m * a[c][k];
      }
    }
    if (singular) break;
    double x[np];
    for (int r = np - 1; r >= 0; --r) {
      double v = a[r][np];
      for (int k = r + 1; k < np; ++k) v -= a[r][k] * x[k];
      x[r] = v / a[r][r];
    }
    FilmProfile q = p;
    q.wall += x[0], q.thickness = std::max(0.0, q.thickness + x[1]), q.fluid = std::max(tissue + 1.0, q.fluid + x[2]);
    q.wall_sigma = std::max(min_sigma, q.wall_sigma + x[3]), q.top_sigma = std::max(min_sigma, q.top_sigma + x[4]);
    double qjtj[np * np], qjtr[np];
    const double qsse = sse_of(q, qjtj, qjtr);
    if (qsse < sse && std::isfinite(qsse)) {
      const bool settled = sse - qsse < 1e-6 * sse;
      p = q, sse = qsse, lambda *= 0.3;
      std::copy(qjtj, qjtj + np * np, jtj), std::copy(qjtr, qjtr + np, jtr);
      if (settled) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  p.rms = std::sqrt(sse / std::max(1, count));
  return p;
}

// The profile along a line, f[i] at (i - origin) du: where it peaks ahead of the origin within
// the line and falls beyond the peak to half way to air, a film; fitted from the half-way
// crossings on either side of the peak and the edge width `sigma` (rms infinite: no film).
inline FilmProfile fit_film_line(const float* f, int count, int origin, double du, double tissue, double air, double sigma) {
  FilmProfile none;
  int peak = origin;
  for (int i = origin + 1; i < count; ++i)
    if (f[i] > f[peak]) peak = i;
  const double top_hu = f[peak];
  if (peak >= count - 1 || !(top_hu > tissue + 50.0)) return none;
  const double rise_half = 0.5 * (tissue + top_hu), fall_half = 0.5 * (top_hu + air);
  int fall = -1, rise = -1;
  for (int i = peak + 1; i < count && fall < 0; ++i)
    if (double(f[i]) <= fall_half) fall = i;
  for (int i = peak - 1; i >= 0 && rise < 0; --i)
    if (double(f[i]) <= rise_half) rise = i;
  if (fall < 0 || rise < 0) return none;
  auto cross = [&](int i, double level) {  // between samples i and i + 1
    const double a = f[i], b = f[i + 1];
    return (double(i - origin) + (b != a ? (level - a) / (b - a) : 0.5)) * du;
  };
  FilmProfile guess;
  guess.wall = cross(rise, rise_half);
  guess.thickness = std::max(0.1 * sigma, cross(fall - 1, fall_half) - guess.wall);
  guess.fluid = top_hu;
  guess.wall_sigma = guess.top_sigma = sigma;
  return fit_film_profile(f, count, -double(origin) * du, du, tissue, air, 0.8 * sigma, guess);
}

template <class T>
T stored_from_hu(const Rescale& r, double hu) {
  const double s = r.from_hu(hu);
  if constexpr (std::is_floating_point_v<T>) {
    return T(s);
  } else {
    return T(std::clamp(std::round(s), double(std::numeric_limits<T>::lowest()), double(std::numeric_limits<T>::max())));
  }
}

}  // namespace detail

/// Cleanses a volume (see the file comment). Throws `Error` ("cleanse: ...") when no seed lies in
/// the lumen, a seed lies outside the volume or in tissue, or the parameters are out of range
/// (band and probe in (0, 20] mm, the faint share in [0, 0.5), a finite film edge).
template <class V>
auto cleanse_volume(const V& volume, const CleanseParams& params)
    -> CleansedVolume<typename decltype(const_view(std::declval<const V&>()))::value_type> {
  const auto v = const_view(volume);
  using T = typename decltype(v)::value_type;
  for (double mm : {params.band_mm, params.probe_mm})
    if (!(std::isnan(mm) || (mm > 0 && mm <= 20))) throw Error("cleanse", "band and probe lengths must be in (0, 20] mm");
  if (!(params.faint_share >= 0 && params.faint_share < 0.5)) throw Error("cleanse", "the faint share must be in [0, 0.5)");
  if (!(std::isnan(params.film_hu) || std::isfinite(params.film_hu))) throw Error("cleanse", "the film edge must be finite");
  ExtractionParams x;
  x.iso_hu = params.iso_hu, x.second_iso_hu = params.second_iso_hu, x.tissue_hu = params.tissue_hu;
  x.edge_width_mm = params.edge_width_mm, x.classifier = params.classifier, x.gravity = params.gravity;
  x.seed = params.seed, x.extra_seeds = params.extra_seeds, x.threads = params.threads;
  const Geometry& g = v.geometry();
  std::optional<detail::WallExtraction<T>> lumen_finder;
  try {
    lumen_finder.emplace(v, x);
    lumen_finder->prepare();
  } catch (const Error& e) {
    throw Error("cleanse", e.reason());
  }
  const auto& w = *lumen_finder;
  if (params.progress) params.progress(0.4);
  const std::vector<float>& f = w.field();
  const std::vector<std::uint8_t>& lumen = w.lumen_labels();
  const ExtractionParams& q = w.resolved_params();

  CleansedVolume<T> out;
  out.tissue_hu = q.tissue_hu, out.iso_hu = q.iso_hu, out.second_iso_hu = q.second_iso_hu;
  out.air_hu = 2.0 * q.iso_hu - q.tissue_hu, out.edge_mm = q.edge_width_mm;
  const double max_spacing = std::max(g.spacing.x, std::max(g.spacing.y, g.spacing.z));
  out.band_mm = std::isnan(params.band_mm) ? std::max(max_spacing, std::min(2.5, 1.5 * q.edge_width_mm)) : params.band_mm;
  out.probe_mm = std::isnan(params.probe_mm) ? std::max(out.band_mm, q.edge_width_mm) : params.probe_mm;
  out.volume = Volume<T>(g, v.rescale());
  std::copy(v.data(), v.data() + v.voxel_count(), out.volume.data());
  out.changes = Volume<std::uint8_t>(g, std::uint8_t(0));

  const std::int64_t n[3] = {std::int64_t(g.size.x), std::int64_t(g.size.y), std::int64_t(g.size.z)};
  // films: tagged material thinner than the blur, whose peak stays below the second iso, within
  // two voxels of the lumen's air, grown through what is brighter than the film edge; the edge
  // at least six standard deviations of the field's noise above tissue (the B-spline at the
  // voxels keeps about 0.35 of the voxels' noise, measured in open air)
  const double noise = w.tagging_measurement().air_noise_sd_hu;
  const double film_floor = std::isfinite(noise) ? q.tissue_hu + 6.0 * 0.35 * noise : -std::numeric_limits<double>::infinity();
  const double film_hu = std::isnan(params.film_hu) ? std::max(0.5 * (q.tissue_hu + q.second_iso_hu), film_floor) : params.film_hu;
  out.film_hu = film_hu;
  // On a measured fluid level (tagging.hpp's level map, as the Levels classifier reads it) a
  // film is looked for down to 3.5 standard deviations of the field's noise above tissue: the
  // shores of a pool, where the level meets the wall, are the films thinner than the blur.
  const TaggingMeasurement& levels = w.tagging_measurement();
  const glm::dvec3 up = -glm::normalize(q.gravity);
  const double level_tolerance_mm =
      q.classifier.level_tolerance_voxels * (levels.axis >= 0 ? g.spacing[levels.axis] : (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0);
  const double level_film_hu = std::isfinite(noise) ? std::min(film_hu, q.tissue_hu + 3.5 * 0.35 * noise) : film_hu;
  auto film_edge_at = [&](const glm::dvec3& index) {
    const float lv = level_at_index(levels, index);
    return !std::isnan(lv) && std::abs(glm::dot(g.index_to_world(index), up) - double(lv)) <= level_tolerance_mm ? level_film_hu : film_hu;
  };
  auto film_edge_of = [&](std::size_t k) {
    return film_edge_at(glm::dvec3(double(std::int64_t(k) % n[0]), double((std::int64_t(k) / n[0]) % n[1]), double(std::int64_t(k) / (n[0] * n[1]))));
  };
  std::vector<std::uint8_t> film(f.size(), 0);
  std::vector<std::size_t> film_seeds;
  {
    std::mutex seeds_mutex;
    detail::parallel_for(std::uint64_t(n[2]), params.threads, [&](std::uint64_t zu) {
      const auto z = std::int64_t(zu);
      std::vector<std::size_t> found;
      for (std::int64_t y = 0; y < n[1]; ++y)
        for (std::int64_t xi = 0; xi < n[0]; ++xi) {
          const std::size_t k = std::size_t(xi + n[0] * (y + n[1] * z));
          if (lumen[k] != 0 || !(double(f[k]) > level_film_hu) || !(double(f[k]) > film_edge_of(k))) continue;
          bool near_air = false;
          for (std::int64_t dz = std::max<std::int64_t>(0, z - 2); dz <= std::min(n[2] - 1, z + 2) && !near_air; ++dz)
            for (std::int64_t dy = std::max<std::int64_t>(0, y - 2); dy <= std::min(n[1] - 1, y + 2) && !near_air; ++dy)
              for (std::int64_t dx = std::max<std::int64_t>(0, xi - 2); dx <= std::min(n[0] - 1, xi + 2) && !near_air; ++dx)
                near_air = lumen[std::size_t(dx + n[0] * (dy + n[1] * dz))] == 1;
          if (near_air) film[k] = 1, found.push_back(k);
        }
      std::lock_guard<std::mutex> lock(seeds_mutex);
      film_seeds.insert(film_seeds.end(), found.begin(), found.end());
    });
    while (!film_seeds.empty()) {
      const std::size_t k = film_seeds.back();
      film_seeds.pop_back();
      const std::int64_t c[3] = {std::int64_t(k) % n[0], (std::int64_t(k) / n[0]) % n[1], std::int64_t(k) / (n[0] * n[1])};
      const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
      for (int a = 0; a < 3; ++a)
        for (int sign : {-1, 1}) {
          if (c[a] + sign < 0 || c[a] + sign >= n[a]) continue;
          const std::size_t j = std::size_t(std::int64_t(k) + sign * stride[a]);
          if (film[j] || lumen[j] != 0 || !(double(f[j]) > level_film_hu) || !(double(f[j]) > film_edge_of(j))) continue;
          film[j] = 1;
          film_seeds.push_back(j);
        }
    }
  }
  // kept: films connected to what is clearly tagged (brighter than the second iso); a film
  // alone, which noise on the wall or bright plastic can mimic, is left as it is
  {
    const double clearly = q.second_iso_hu;
    std::vector<std::size_t> stack;
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (lumen[k] == 2) film[k] = 1;
      if (film[k] && double(f[k]) > clearly) film[k] = 2, stack.push_back(k);
    }
    const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      const std::int64_t c[3] = {std::int64_t(k) % n[0], (std::int64_t(k) / n[0]) % n[1], std::int64_t(k) / (n[0] * n[1])};
      for (int a = 0; a < 3; ++a)
        for (int sign : {-1, 1}) {
          if (c[a] + sign < 0 || c[a] + sign >= n[a]) continue;
          const std::size_t j = std::size_t(std::int64_t(k) + sign * stride[a]);
          if (film[j] == 1) film[j] = 2, stack.push_back(j);
        }
    }
  }
  auto is_tagged = [&](std::size_t k) { return film[k] == 2; };
  std::int64_t lo[3] = {n[0], n[1], n[2]}, hi[3] = {-1, -1, -1};
  for (std::int64_t z = 0, k = 0; z < n[2]; ++z)
    for (std::int64_t y = 0; y < n[1]; ++y)
      for (std::int64_t xi = 0; xi < n[0]; ++xi, ++k)
        if (is_tagged(std::size_t(k))) {
          const std::int64_t c[3] = {xi, y, z};
          for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
        }
  if (hi[0] < 0) {
    out.note = "no tagged material next to the lumen (nothing brighter than " + detail::format_g(q.second_iso_hu) + " HU there)";
    if (params.progress) params.progress(1.0);
    return out;
  }
  // the box of the tagged voxels grown by the band, and the reach of the local fluid in it
  std::int64_t reach[3], blo[3], dim[3];
  for (int a = 0; a < 3; ++a) {
    reach[a] = std::int64_t(std::ceil(out.band_mm / g.spacing[a]));
    blo[a] = std::max<std::int64_t>(0, lo[a] - reach[a]);
    dim[a] = std::min(n[a] - 1, hi[a] + reach[a]) - blo[a] + 1;
  }
  const std::size_t box_count = std::size_t(dim[0] * dim[1] * dim[2]);
  auto global = [&](std::int64_t bx, std::int64_t by, std::int64_t bz) {
    return std::size_t(bx + blo[0] + n[0] * (by + blo[1] + n[1] * (bz + blo[2])));
  };
  std::vector<std::uint8_t> tagged(box_count);
  std::vector<float> fluid(box_count);  // the local fluid: the brightest tagged field within reach
  for (std::int64_t bz = 0, i = 0; bz < dim[2]; ++bz)
    for (std::int64_t by = 0; by < dim[1]; ++by)
      for (std::int64_t bx = 0; bx < dim[0]; ++bx, ++i) {
        const std::size_t k = global(bx, by, bz);
        tagged[std::size_t(i)] = is_tagged(k);
        fluid[std::size_t(i)] = is_tagged(k) ? f[k] : -std::numeric_limits<float>::infinity();
      }
  const std::vector<float> d2 = squared_distance_mm2(tagged, glm::u64vec3(dim[0], dim[1], dim[2]), g.spacing, params.threads);
  if (params.progress) params.progress(0.55);
  for (int a = 0; a < 3; ++a) detail::running_max_axis(fluid, dim, a, reach[a], params.threads);
  if (params.progress) params.progress(0.7);

  const VolumeView<const float> field_view(f.data(), g);
  const TrilinearSampler<float, double> field_at(field_view);  // the field between voxel centres
  const glm::dmat3 m = index_per_world<double>(g);  // index = m * world offset
  const glm::dmat3 mt = glm::transpose(m);          // world gradient = m^T * index gradient
  const double band2 = out.band_mm * out.band_mm;
  constexpr int max_probe_steps = detail::cleanse_probe_steps;
  const double step_mm = std::max(0.5 * std::min(g.spacing.x, std::min(g.spacing.y, g.spacing.z)), out.probe_mm / max_probe_steps);
  const int steps = std::min(max_probe_steps, std::max(1, int(std::ceil(out.probe_mm / step_mm))));
  const double tissue = q.tissue_hu, iso = q.iso_hu, second = q.second_iso_hu, air = out.air_hu, edge_mm = q.edge_width_mm;
  const Rescale r = v.rescale();
  const double faint_share = params.faint_share;
  const double layer_reach_mm = 0.9 * q.edge_width_mm;
  const double wall_reach_mm = 0.8 * out.band_mm;  // the wall's exchange, from the half maximum into the tissue
  T* dst = out.volume.data();
  std::uint8_t* change = out.changes.data();
  // Between air and tagged material: along the gradient the field falls below the iso downhill
  // and rises above the second iso uphill, each within the probe's length. Otherwise `to_half`
  // is the distance uphill to the half maximum between tissue and the brightest tagged field
  // within reach (where the wall lies; infinite when not reached, as on a line that only grazes
  // the fluid), `local_fluid` the fluid the share is taken of, and, for a voxel the exchange
  // changes, `film_fit` the three-material fit of its line (rms infinite: none, or not a
  // shallow pool's film).
  const double sigma_mm = edge_mm / 2.5631;  // a Gaussian edge's 10-90 % rise is 2.5631 sigma
  // the fit must explain the profile within half a per cent of the fluid's contrast (a stool
  // ball in the pool, a fourth material, does not fit so well), and the film be thinner than
  // four of its top's widths (thicker, the peak is the fluid and two materials suffice)
  constexpr double film_rms_share = 0.005, film_thickness_sigmas = 4.0;
  auto exchanged = [&](float here, double local_fluid, double to_half, bool in_tagged) {
    return here > tissue && local_fluid > tissue + 50.0 && (in_tagged || to_half <= wall_reach_mm);
  };
  auto air_and_tagged = [&](const std::int64_t* p, float here, double box_fluid, bool in_tagged, double& local_fluid,
                            double& to_half, detail::FilmProfile& film_fit) {
    local_fluid = double(here) > second ? double(here) : box_fluid, to_half = std::numeric_limits<double>::infinity();
    film_fit.rms = std::numeric_limits<double>::infinity();
    glm::dvec3 grad_index;
    for (int a = 0; a < 3; ++a) {
      std::int64_t lo_c[3] = {p[0], p[1], p[2]}, hi_c[3] = {p[0], p[1], p[2]};
      lo_c[a] = std::max<std::int64_t>(0, p[a] - 1), hi_c[a] = std::min(n[a] - 1, p[a] + 1);
      const double span = double(hi_c[a] - lo_c[a]);
      const auto at = [&](const std::int64_t* c3) { return double(f[std::size_t(c3[0] + n[0] * (c3[1] + n[1] * c3[2]))]); };
      grad_index[a] = span > 0 ? (at(hi_c) - at(lo_c)) / span : 0.0;
    }
    const glm::dvec3 grad = mt * grad_index;
    const double len = glm::length(grad);
    if (!(len > 1e-6) || !std::isfinite(len)) return false;
    const glm::dvec3 step = m * (grad / len) * step_mm;  // index units per probe step, uphill
    const glm::dvec3 at{double(p[0]), double(p[1]), double(p[2])};
    std::array<float, 2 * detail::cleanse_probe_steps + 1> rising;
    std::array<float, detail::cleanse_probe_steps + 1> falling;
    rising[0] = falling[0] = here;
    for (int s = 1; s <= 2 * steps; ++s) rising[std::size_t(s)] = float(field_at.value(at + double(s) * step));
    for (int s = 1; s <= steps; ++s) falling[std::size_t(s)] = float(field_at.value(at - double(s) * step));
    // where the profile through the voxel, uphill positive, first crosses the iso and the
    // second iso (steps; the sentinel `none` when not within the probe)
    constexpr double none = std::numeric_limits<double>::infinity();
    auto crossing = [&](double level) {  // linear between the samples either side
      const bool below = here < level;
      const float* line = below ? rising.data() : falling.data();
      for (int s = 1; s <= steps; ++s) {
        const double a = line[s - 1], b = line[s];
        if ((b >= level) == below) return (below ? 1.0 : -1.0) * (double(s - 1) + (level - a) / (b - a));
      }
      return none;
    };
    const double film_edge = film_edge_at(at);
    const double level = std::min(second, film_edge);
    const double at_iso = crossing(iso), at_level = crossing(level);
    // an air-fluid edge rises from the iso to the level well within its width; air, a fold
    // and fluid behind it take longer. A voxel farther than 0.9 edge widths (2.3 sigma of a
    // Gaussian edge) before the level holds a few per cent of fluid at most and is left as it
    // is: at the fluid line such a voxel is the wall's own partial volume with the air above.
    const bool layer = at_iso != none && at_level != none && (at_level - at_iso) * step_mm <= edge_mm &&
                       std::abs(at_level) * step_mm <= layer_reach_mm;
    if (layer) return true;
    // a voxel itself as bright as a film: the half maximum of the fluid along its own line where
    // that is dimmer (a pool's HU varies, and dim fluid beside bright fluid is not the wall's
    // rise towards the bright)
    double half = 0.5 * (tissue + box_fluid), fallback_fluid = box_fluid;
    if (double(here) > film_edge) {
      float line_max = here;
      for (int s = 1; s <= 2 * steps; ++s) line_max = std::max(line_max, rising[std::size_t(s)]);
      if (double(line_max) < box_fluid) half = 0.5 * (tissue + double(line_max)), fallback_fluid = double(line_max);
    }
    int half_at = -1;
    for (int s = 0; s <= 2 * steps && half_at < 0; ++s)
      if (double(rising[std::size_t(s)]) >= half) half_at = s;
    if (half_at >= 0) to_half = double(half_at) * step_mm;
    // the local fluid: the plateau one edge width beyond the half maximum (or the probe's
    // length), not the brighter fluid farther on where a pool's HU varies
    const int plateau = std::min(2 * steps, (half_at >= 0 ? half_at : 0) + std::max(1, int(std::ceil(edge_mm / step_mm))));
    float uphill = here;
    for (int s = 1; s <= plateau; ++s) uphill = std::max(uphill, rising[std::size_t(s)]);
    local_fluid = double(uphill) > second ? double(uphill) : fallback_fluid;
    // a film: the profile peaks uphill within the probe and falls beyond to half way to air
    if (exchanged(here, local_fluid, to_half, in_tagged)) {
      std::array<float, 3 * detail::cleanse_probe_steps + 1> line;
      for (int i = 0; i <= 3 * steps; ++i) line[std::size_t(i)] = i < steps ? falling[std::size_t(steps - i)] : rising[std::size_t(i - steps)];
      film_fit = detail::fit_film_line(line.data(), 3 * steps + 1, steps, step_mm, tissue, air, sigma_mm);
      // a film thinner than the blur, the fit good, and its top a fluid level the tagging
      // measured (not the side of a stool ball, not a coating along the wall), within the level
      // tolerance and the top's own blur along the line
      const bool thin_film = film_fit.rms < film_rms_share * (film_fit.fluid - air) &&
                             film_fit.thickness < film_thickness_sigmas * film_fit.top_sigma && film_fit.fluid > tissue + 50.0;
      bool on_level = false;
      if (thin_film) {
        const glm::dvec3 top = at + step * ((film_fit.wall + film_fit.thickness) / step_mm);
        const float lv = level_at_index(levels, top);
        on_level = !std::isnan(lv) && std::abs(glm::dot(g.index_to_world(top), up) - double(lv)) <= level_tolerance_mm + film_fit.top_sigma;
      }
      if (!on_level) film_fit.rms = std::numeric_limits<double>::infinity();
    }
    return false;
  };
  std::uint64_t counts[3][64] = {};  // per chunk of z: tagged, layer, wall
  const std::uint64_t chunk_count = 64;
  detail::parallel_for(chunk_count, params.threads, [&](std::uint64_t c) {
    for (std::int64_t bz = std::int64_t(c) * dim[2] / 64; bz < std::int64_t(c + 1) * dim[2] / 64; ++bz)
      for (std::int64_t by = 0; by < dim[1]; ++by)
        for (std::int64_t bx = 0; bx < dim[0]; ++bx) {
          const std::size_t i = std::size_t(bx + dim[0] * (by + dim[1] * bz));
          if (d2[i] > band2) continue;
          const std::size_t k = global(bx, by, bz);
          const double hu = r.to_hu(double(v.data()[k]));
          if (std::isnan(hu)) continue;
          const std::int64_t p[3] = {bx + blo[0], by + blo[1], bz + blo[2]};
          const float here = f[k];
          double local_fluid = 0, to_half = 0;
          detail::FilmProfile film_fit;
          if (air_and_tagged(p, here, double(fluid[i]), tagged[i] != 0, local_fluid, to_half, film_fit)) {
            dst[k] = detail::stored_from_hu<T>(r, air), change[k] = std::uint8_t(CleanseChange::Layer), ++counts[1][c];
            continue;
          }
          if (!exchanged(here, local_fluid, to_half, tagged[i] != 0)) continue;
          double share = std::min(1.0, (double(here) - tissue) / (local_fluid - tissue));
          double contrast = local_fluid - air;
          // under a shallow pool the fitted three materials say what is tagged here
          if (std::isfinite(film_fit.rms)) contrast = film_fit.fluid - air, share = std::min(1.0, film_fit.tagged_hu_at(0.0, air) / contrast);
          // a share within the noise of tissue is left alone, fading in up to twice that
          if (share < faint_share) continue;
          share *= std::min(1.0, (share - faint_share) / faint_share);
          dst[k] = detail::stored_from_hu<T>(r, hu - share * contrast);
          const int kind = tagged[i] ? 0 : 2;
          change[k] = std::uint8_t(tagged[i] ? CleanseChange::Tagged : CleanseChange::Wall), ++counts[kind][c];
        }
  });
  for (std::uint64_t c = 0; c < chunk_count; ++c) out.tagged += counts[0][c], out.layer += counts[1][c], out.wall += counts[2][c];
  if (params.progress) params.progress(1.0);
  return out;
}

}  // namespace endocast
