#pragma once
/// @file centreline.hpp
/// @brief The colon lumen of any CT colonography volume and its centreline, per connected segment.
///
/// `find_centreline(volume, params)` works on a grid of cells about `cell_mm` wide (blocks of
/// voxels averaged in HU):
///  1. lumen cells: air (mean below `air_hu`) and tagged fluid (mean above `fluid_hu`) that is
///     connected to air, 6-connected;
///  2. components: those touching the volume's side faces (x or y of the index grid: the air
///     around the body) are left out, so are lung bases (touching the superior face with most of
///     their cells in its top 30 %) and components under `min_volume_ml` (small bowel gas); with
///     `seed` only the component nearest to it is kept;
///  3. the distance of each cell to the lumen wall (chamfer, mm); the cores: cells at least
///     `core_mm` from the wall, 6-connected. Where two loops touch, their lumens meet through a
///     thin window whose cells lie near the wall, so each loop keeps its own core; a core ends
///     where the lumen narrows or closes (a collapsed segment, a fold that nearly shuts, the
///     catheter's balloon);
///  4. per core: the two ends as the cells farthest by geodesic distance plus twice their
///     distance to the wall (the second found from the first: the centres of the end caps, or
///     of the faces that cut the lumen); the path between them that minimises the sum of
///     step / (distance to the wall)^2, which keeps it in the middle of the lumen and through the
///     fluid pools;
///  5. the cores chained into one path: from the lowest end (superior axis of the world frame:
///     the rectum), each core's far end is joined to the nearest end of a core not yet used, by
///     the middle of the lumen where they share a lumen component (geodesic within 1.5 times the
///     distance, through the narrowing) or else by a straight gap across the closed lumen (up to
///     `max_gap_mm`, reported in `gaps`); cores left over become segments of their own;
///  6. ends nearer the wall than half the median radius trimmed; smoothed over 2 cells; each point
///     moved to the centre of the lumen's cross-section found in the voxels (24 rays); resampled
///     every `point_spacing_mm`.
/// Frame: world mm (LPS). Error: on the phantom read back from a file, within about 1 mm mean
/// of the true centreline (docs/centreline.md has the measured figures and the command).
/// Degenerate input: no lumen gives an empty result whose `note` says why; NaN voxels are
/// neither air nor fluid.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../detail/json_writer.hpp"
#include "../detail/parallel.hpp"
#include "../io/detail/vtk_xml.hpp"
#include "../error.hpp"
#include "../sampling/trilinear.hpp"
#include "../volume.hpp"

namespace endocast {

/// Knobs of `find_centreline`.
struct CentrelineParams {
  double air_hu = -500;            ///< cells darker than this are air
  double fluid_hu = 200;           ///< cells brighter than this, connected to air, are tagged fluid
  double cell_mm = 1.5;            ///< working grid (blocks of whole voxels, at least one)
  double min_volume_ml = 20;       ///< smaller components are left out (small bowel gas)
  double point_spacing_mm = 0.75;  ///< between output points (at most 1 mm)
  double core_mm = 4.5;            ///< a loop's core: cells at least this far from the wall (mm)
  double max_gap_mm = 120;         ///< core ends in different lumen components farther apart are not joined
  std::optional<glm::dvec3> seed;  ///< world mm: keep only the component nearest to it
  unsigned threads = 0;            ///< 0: all cores
  /// Called with the fraction done (0 to 1, never decreasing) on the calling thread; must not throw.
  std::function<void(double)> progress;
};

/// One connected segment of the lumen and its centreline.
struct CentrelineSegment {
  std::vector<glm::dvec3> points_mm;  ///< world (LPS), ordered along the segment
  double length_mm = 0;
  double volume_ml = 0;               ///< of the lumen component
  /// Point and unit tangent at fraction f (0..1) of the length.
  [[nodiscard]] std::pair<glm::dvec3, glm::dvec3> at(double f) const {
    if (points_mm.size() < 2) return {points_mm.empty() ? glm::dvec3(0.0) : points_mm.front(), glm::dvec3(0, 0, 1)};
    const double want = std::clamp(f, 0.0, 1.0) * length_mm;
    double s = 0;
    for (std::size_t i = 1; i < points_mm.size(); ++i) {
      const double l = glm::length(points_mm[i] - points_mm[i - 1]);
      if (s + l >= want || i + 1 == points_mm.size()) {
        const double u = l > 0 ? std::clamp((want - s) / l, 0.0, 1.0) : 0.0;
        const std::size_t a = i >= 3 ? i - 3 : 0, b = std::min(points_mm.size() - 1, i + 2);
        return {points_mm[i - 1] + (points_mm[i] - points_mm[i - 1]) * u, glm::normalize(points_mm[b] - points_mm[a])};
      }
      s += l;
    }
    return {points_mm.back(), glm::dvec3(0, 0, 1)};
  }
};

/// Where the first segment crosses lumen that is closed (a collapsed segment): a straight join.
struct CentrelineGap {
  glm::dvec3 from{0.0}, to{0.0};  ///< world mm, the ends of the two cores it joins
  double length_mm = 0;
  double arc_mm = 0;              ///< where it starts along the first segment
};

/// The result: the first segment is the chained path (the whole colon where the scan holds it),
/// the others, cores that could not be chained, longest first.
struct Centreline {
  std::vector<CentrelineSegment> segments;
  std::vector<CentrelineGap> gaps;  ///< along the first segment
  /// What the first segment's ends are: "rectum" and "caecum" for a path of at least 700 mm in a
  /// patient frame (the lower end is the rectum), else "inferior" and "superior" in a patient
  /// frame, else empty (the first point is the one with the lower world z).
  std::string start_name, end_name;
  std::string note;  ///< why nothing was found, or what was left out
  /// Every point of every segment, segment by segment (world mm): the seeds that grow the whole
  /// lumen (ExtractionParams::extra_seeds, CleanseParams::extra_seeds).
  [[nodiscard]] std::vector<glm::dvec3> points() const {
    std::vector<glm::dvec3> all;
    for (const CentrelineSegment& s : segments) all.insert(all.end(), s.points_mm.begin(), s.points_mm.end());
    return all;
  }
};

namespace detail {

struct CentrelineGrid {
  glm::u64vec3 block{1}, size{0};
  glm::dvec3 cell_mm{1.0};
  std::vector<float> hu;  // mean HU per cell (NaN where every voxel was NaN)
  [[nodiscard]] std::uint64_t at(std::uint64_t x, std::uint64_t y, std::uint64_t z) const { return x + size.x * (y + size.y * z); }
  [[nodiscard]] glm::u64vec3 cell(std::uint64_t i) const { return {i % size.x, (i / size.x) % size.y, i / (size.x * size.y)}; }
  [[nodiscard]] glm::dvec3 index_of(std::uint64_t i) const {  // continuous voxel index of the cell's centre
    const glm::u64vec3 c = cell(i);
    return (glm::dvec3(c) + 0.5) * glm::dvec3(block) - 0.5;
  }
};

template <class T>
CentrelineGrid centreline_grid(const VolumeView<const T>& v, double cell_mm, unsigned threads) {
  CentrelineGrid g;
  const Geometry& geo = v.geometry();
  for (int a = 0; a < 3; ++a) {
    g.block[a] = std::max<std::uint64_t>(1, std::uint64_t(std::llround(cell_mm / geo.spacing[a])));
    g.block[a] = std::min(g.block[a], geo.size[a]);
    g.size[a] = geo.size[a] / g.block[a];  // whole blocks only: the last partial one is dropped
    g.cell_mm[a] = double(g.block[a]) * geo.spacing[a];
  }
  g.hu.assign(g.size.x * g.size.y * g.size.z, 0.0f);
  const Rescale r = v.rescale();
  parallel_for(g.size.z, threads, [&](std::uint64_t cz) {
    std::vector<double> sum(g.size.x * g.size.y, 0.0);
    std::vector<std::uint32_t> count(sum.size(), 0);
    for (std::uint64_t z = cz * g.block.z; z < (cz + 1) * g.block.z; ++z)
      for (std::uint64_t y = 0; y < g.size.y * g.block.y; ++y) {
        const T* row = v.data() + v.offset(0, y, z);
        const std::uint64_t cy = y / g.block.y;
        for (std::uint64_t x = 0; x < g.size.x * g.block.x; ++x) {
          const double value = double(row[x]);
          if (std::isnan(value)) continue;
          const std::uint64_t c = x / g.block.x + g.size.x * cy;
          sum[c] += value, ++count[c];
        }
      }
    for (std::uint64_t c = 0; c < sum.size(); ++c)
      g.hu[c + sum.size() * cz] =
          count[c] ? float(r.to_hu(sum[c] / count[c])) : std::numeric_limits<float>::quiet_NaN();
  });
  return g;
}

// 26-neighbourhood offsets with their lengths in mm
struct Neighbours {
  std::vector<std::int64_t> offset;
  std::vector<glm::i64vec3> step;
  std::vector<float> length;
  explicit Neighbours(const CentrelineGrid& g) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          step.push_back({dx, dy, dz});
          offset.push_back(dx + std::int64_t(g.size.x) * (dy + std::int64_t(g.size.y) * dz));
          length.push_back(float(glm::length(glm::dvec3(dx, dy, dz) * g.cell_mm)));
        }
  }
};

inline bool inside_grid(const CentrelineGrid& g, const glm::u64vec3& c, const glm::i64vec3& d) {
  for (int a = 0; a < 3; ++a) {
    const std::int64_t v = std::int64_t(c[a]) + d[a];
    if (v < 0 || v >= std::int64_t(g.size[a])) return false;
  }
  return true;
}

// Distances and parents of one Dijkstra run, reused: only the cells a run reached are reset
// before the next (a whole-volume grid has tens of millions of cells, a lumen far fewer).
struct GeodesicWork {
  std::vector<float> dist;
  std::vector<std::uint32_t> parent;
  std::vector<std::uint32_t> touched;
  void reset(std::size_t n) {
    if (dist.size() != n) {
      dist.assign(n, std::numeric_limits<float>::infinity());
      parent.assign(n, std::numeric_limits<std::uint32_t>::max());
    } else {
      for (std::uint32_t i : touched) dist[i] = std::numeric_limits<float>::infinity(), parent[i] = std::numeric_limits<std::uint32_t>::max();
    }
    touched.clear();
  }
};

// Dijkstra over the cells of `label` from `sources`; cost of a step = length * weight(target);
// stops past `limit`. The distances and parents stay in `work` until its next run.
template <class Weight>
const std::vector<float>& geodesic(const CentrelineGrid& g, const std::vector<std::int32_t>& labels, std::int32_t label,
                                   const std::vector<std::uint64_t>& sources, const Weight& weight, GeodesicWork& work,
                                   float limit = std::numeric_limits<float>::infinity()) {
  const Neighbours nb(g);
  work.reset(labels.size());
  std::vector<float>& dist = work.dist;
  std::vector<std::uint32_t>* parent = &work.parent;
  using Item = std::pair<float, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::uint64_t s : sources) dist[s] = 0, queue.push({0.0f, std::uint32_t(s)}), work.touched.push_back(std::uint32_t(s));
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[i]) continue;
    if (d > limit) break;
    const glm::u64vec3 c = g.cell(i);
    for (std::size_t k = 0; k < nb.offset.size(); ++k) {
      if (!inside_grid(g, c, nb.step[k])) continue;
      const auto j = std::uint32_t(std::int64_t(i) + nb.offset[k]);
      if (labels[j] != label) continue;
      const float nd = d + nb.length[k] * weight(j);
      if (nd < dist[j]) {
        if (!std::isfinite(dist[j])) work.touched.push_back(j);
        dist[j] = nd;
        (*parent)[j] = i;
        queue.push({nd, j});
      }
    }
  }
  return dist;
}

inline std::vector<glm::dvec3> resample_polyline(const std::vector<glm::dvec3>& p, double spacing) {
  if (p.size() < 2) return p;
  std::vector<double> s(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + glm::length(p[i] - p[i - 1]);
  const auto n = std::size_t(std::max(1.0, std::ceil(s.back() / spacing)));
  std::vector<glm::dvec3> out;
  std::size_t j = 1;
  for (std::size_t k = 0; k <= n; ++k) {
    const double want = s.back() * double(k) / double(n);
    while (j + 1 < p.size() && s[j] < want) ++j;
    const double l = s[j] - s[j - 1];
    const double u = l > 0 ? std::clamp((want - s[j - 1]) / l, 0.0, 1.0) : 0.0;
    out.push_back(p[j - 1] + (p[j] - p[j - 1]) * u);
  }
  return out;
}

// Moves each point to the centre of the lumen's cross-section: 24 rays in the plane normal to
// the path find the wall in the voxels (trilinear): the first point of a run of at least
// `wall_run_mm` that is neither air nor fluid (the partial-volume layer of a fluid level is
// thinner; a wall with its fat is thicker). Points whose rays do not all find a wall within
// `reach_mm` and the volume, or that would move by more than half their radius, stay.
template <class T>
void recentre(std::vector<glm::dvec3>& points, const VolumeView<const T>& v, const CentrelineParams& p,
              double reach_mm, double wall_run_mm) {
  if (points.size() < 3) return;
  const TrilinearSampler<T, double> s(v);
  const Geometry& geo = v.geometry();
  const Rescale r = v.rescale();
  const double step = 0.25 * std::min({geo.spacing.x, geo.spacing.y, geo.spacing.z});
  const std::vector<glm::dvec3> before = points;
  parallel_for(points.size(), p.threads, [&](std::uint64_t i) {
    const glm::dvec3 t = glm::normalize(before[std::min<std::size_t>(i + 2, before.size() - 1)] - before[i >= 2 ? i - 2 : 0]);
    glm::dvec3 e1 = glm::cross(t, std::abs(t.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
    e1 = glm::normalize(e1);
    const glm::dvec3 e2 = glm::cross(t, e1);
    glm::dvec3 c = before[i];
    for (int iteration = 0; iteration < 2; ++iteration) {
      glm::dvec3 sum(0.0);
      double shortest = reach_mm;
      constexpr int rays = 24;
      for (int k = 0; k < rays; ++k) {
        const double a = 6.283185307179586 * k / rays;
        const glm::dvec3 u = e1 * std::cos(a) + e2 * std::sin(a);
        double run_start = -1, hit = -1;
        for (double d = 0; d <= reach_mm; d += step) {
          const glm::dvec3 x = geo.world_to_index(c + u * d);
          if (!geo.contains_index(x)) {
            if (run_start >= 0) hit = run_start;
            break;  // a section cut by the volume's border has no centre to find: the point stays
          }
          const double hu = r.to_hu(s.value(x));
          const bool lumen = hu < p.air_hu || hu > p.fluid_hu;
          if (lumen) run_start = -1;
          else if (run_start < 0) run_start = d;
          if (run_start >= 0 && d - run_start >= wall_run_mm) {
            hit = run_start;
            break;
          }
        }
        if (hit < 0) return;  // open to the side: leave the point
        sum += c + u * hit;
        shortest = std::min(shortest, hit);
      }
      const glm::dvec3 centre = sum / double(rays);
      if (glm::length(centre - before[i]) > 0.5 * (shortest + glm::length(centre - c))) return;
      c = centre;
    }
    points[i] = c;
  });
}


enum LumenKind : std::uint8_t { Other = 0, Air = 1, Fluid = 2 };

// 1. the lumen: air, then the fluid connected to it (flood through bright cells)
inline std::vector<std::uint8_t> lumen_kinds(const CentrelineGrid& g, const CentrelineParams& params) {
  const std::uint64_t n = g.hu.size();
  std::vector<std::uint8_t> kind(n, Other);
  for (std::uint64_t i = 0; i < n; ++i) kind[i] = g.hu[i] < params.air_hu ? Air : Other;
  {
    std::vector<std::uint32_t> stack;
    for (std::uint64_t i = 0; i < n; ++i)
      if (kind[i] == Air) stack.push_back(std::uint32_t(i));
    const std::int64_t face[6] = {1, -1, std::int64_t(g.size.x), -std::int64_t(g.size.x),
                                  std::int64_t(g.size.x * g.size.y), -std::int64_t(g.size.x * g.size.y)};
    const glm::i64vec3 step[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      const glm::u64vec3 c = g.cell(i);
      for (int k = 0; k < 6; ++k) {
        if (!inside_grid(g, c, step[k])) continue;
        const auto j = std::uint32_t(std::int64_t(i) + face[k]);
        if (kind[j] == Other && g.hu[j] > params.fluid_hu) kind[j] = Fluid, stack.push_back(j);
      }
    }
  }
  return kind;
}

/// A 6-connected component of the lumen's cells, with what decides whether it is colon.
struct LumenComponent {
  std::vector<std::uint32_t> cells;
  bool side = false, superior = false;  // touches the side faces; reaches the superior face
  std::uint64_t top = 0;                // cells in the superior 30 % of the volume
};

// 2. the components (6-connected); `label` gets each cell's component
inline std::vector<LumenComponent> lumen_components(const CentrelineGrid& g, const Geometry& geo, const std::vector<std::uint8_t>& kind,
                                                    std::vector<std::int32_t>& label) {
  const std::uint64_t n = g.hu.size();
  label.assign(n, -1);
  std::vector<LumenComponent> comps;
  double z_lo = std::numeric_limits<double>::max(), z_hi = -z_lo;  // world superior extent
  for (std::uint64_t c = 0; c < 8; ++c) {
    const glm::dvec3 corner((c & 1) ? double(geo.size.x - 1) : 0.0, (c & 2) ? double(geo.size.y - 1) : 0.0,
                            (c & 4) ? double(geo.size.z - 1) : 0.0);
    const double z = geo.index_to_world(corner).z;
    z_lo = std::min(z_lo, z), z_hi = std::max(z_hi, z);
  }
  for (std::uint64_t s = 0; s < n; ++s) {
    if (kind[s] == Other || label[s] >= 0) continue;
    LumenComponent comp;
    std::vector<std::uint32_t> stack{std::uint32_t(s)};
    label[s] = std::int32_t(comps.size());
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      comp.cells.push_back(i);
      const glm::u64vec3 c = g.cell(i);
      if (c.x == 0 || c.y == 0 || c.x + 1 == g.size.x || c.y + 1 == g.size.y) comp.side = true;
      const glm::dvec3 w = geo.index_to_world(g.index_of(i));
      if (w.z > z_hi - 0.3 * (z_hi - z_lo)) ++comp.top;
      if (w.z > z_hi - 1.5 * g.cell_mm.z - 1e-9 * std::abs(z_hi)) comp.superior = true;
      const glm::i64vec3 step[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      for (const auto& d : step) {
        if (!inside_grid(g, c, d)) continue;
        const auto j = std::uint32_t(std::int64_t(i) + d.x + std::int64_t(g.size.x) * (d.y + std::int64_t(g.size.y) * d.z));
        if (kind[j] != Other && label[j] < 0) label[j] = label[s], stack.push_back(j);
      }
    }
    comps.push_back(std::move(comp));
  }
  return comps;
}

/// Which components are colon, and how many were left out for which reason.
struct KeptComponents {
  std::vector<std::int32_t> keep;
  int left_side = 0, left_lung = 0, left_small = 0;
};

// 2. which components to keep: the one nearest the seed, or those that are neither outside air
// (at the side faces), lung (mostly in the superior 30 %, at the superior face) nor small
inline KeptComponents kept_components(const std::vector<LumenComponent>& comps, const CentrelineGrid& g, const Geometry& geo,
                                      const CentrelineParams& params) {
  const bool patient = geo.has_patient_frame();
  KeptComponents k;
  std::vector<std::int32_t>& keep = k.keep;
  int& left_side = k.left_side;
  int& left_lung = k.left_lung;
  int& left_small = k.left_small;
  const double cell_ml = g.cell_mm.x * g.cell_mm.y * g.cell_mm.z / 1000.0;
  if (params.seed) {
    const glm::dvec3 si = geo.world_to_index(*params.seed);
    double best = std::numeric_limits<double>::max();
    std::int32_t pick = -1;
    for (std::size_t c = 0; c < comps.size(); ++c)
      for (std::uint32_t i : comps[c].cells) {
        const double d = glm::length((g.index_of(i) - si) * geo.spacing);
        if (d < best) best = d, pick = std::int32_t(c);
      }
    if (pick >= 0) keep.push_back(pick);
  } else {
    for (std::size_t c = 0; c < comps.size(); ++c) {
      const LumenComponent& comp = comps[c];
      if (comp.side) { ++left_side; continue; }
      if (patient && comp.superior && 2 * comp.top > comp.cells.size()) { ++left_lung; continue; }
      if (double(comp.cells.size()) * cell_ml < params.min_volume_ml) { ++left_small; continue; }
      keep.push_back(std::int32_t(c));
    }
  }
  return k;
}

// 3. distance to the wall (two-pass chamfer over the 26-neighbourhood), in mm
inline std::vector<float> wall_distance(const CentrelineGrid& g, const std::vector<std::uint8_t>& kind) {
  const std::uint64_t n = g.hu.size();
  std::vector<float> wall(n, 0.0f);
  for (std::uint64_t i = 0; i < n; ++i) wall[i] = kind[i] == Other ? 0.0f : std::numeric_limits<float>::infinity();
  {
    const Neighbours nb(g);
    for (int pass = 0; pass < 2; ++pass) {
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t i = pass == 0 ? k : n - 1 - k;
        if (wall[i] == 0.0f) continue;
        const glm::u64vec3 c = g.cell(i);
        float best = wall[i];
        for (std::size_t m = 0; m < nb.offset.size(); ++m) {
          if ((pass == 0) != (nb.offset[m] < 0)) continue;  // forward pass looks back, backward looks ahead
          if (!inside_grid(g, c, nb.step[m])) continue;  // a lumen cut by the border runs on beyond it
          best = std::min(best, wall[std::uint64_t(std::int64_t(i) + nb.offset[m])] + nb.length[m]);
        }
        wall[i] = best;
      }
    }
  }
  return wall;
}

// 4. a component's path from end to end through its middle: the two ends farthest apart, then
// the geodesic between them weighted towards the cells far from the wall (world mm, with the
// distance to the wall at each point)
inline void component_path(const CentrelineGrid& g, const std::vector<std::int32_t>& label, std::int32_t c,
                           const LumenComponent& comp, const std::vector<float>& wall, std::vector<std::uint32_t>& cells,
                           GeodesicWork& work) {
  auto unit = [](std::uint32_t) { return 1.0f; };
  // an end: the farthest cell by geodesic distance plus twice its distance to the wall, which
  // puts it at the centre of a closed end's cap or of the face that cuts an open one
  const auto far_from = [&](std::uint64_t from) {
    const std::vector<float>& d = geodesic(g, label, c, {from}, unit, work);
    std::uint64_t best = from;
    for (std::uint32_t i : comp.cells)
      if (std::isfinite(d[i]) && d[i] + 2 * wall[i] > d[best] + 2 * wall[best]) best = i;
    return best;
  };
  const std::uint64_t a = far_from(comp.cells.front()), b = far_from(a);
  const float eps = float(0.25 * std::min({g.cell_mm.x, g.cell_mm.y, g.cell_mm.z}));
  (void)geodesic(g, label, c, {a}, [&](std::uint32_t j) { return 1.0f / ((wall[j] + eps) * (wall[j] + eps)); }, work);
  const std::vector<std::uint32_t>& parent = work.parent;
  for (std::uint64_t i = b; i != std::numeric_limits<std::uint32_t>::max(); i = parent[i]) {
    cells.push_back(std::uint32_t(i));
    if (i == a) break;
  }
}

// 5. the path trimmed at ends off the middle, smoothed, recentred on the lumen's cross-sections
// and resampled: the segment's points
template <class T>
std::vector<glm::dvec3> smoothed_centreline(const CentrelineGrid& g, const VolumeView<const T>& v, const CentrelineParams& params,
                                            const std::vector<glm::dvec3>& path, const std::vector<float>& radius) {

  // ends: where an end lies off the middle (a short or irregular segment), drop what lies
  // nearer the wall than half the segment's median radius
  std::vector<float> sorted_radius = radius;
  std::nth_element(sorted_radius.begin(), sorted_radius.begin() + std::ptrdiff_t(sorted_radius.size() / 2), sorted_radius.end());
  const float median_radius = sorted_radius[sorted_radius.size() / 2];
  std::size_t lo = 0, hi = path.size() - 1;
  while (lo + 2 < hi && radius[lo] < 0.5f * median_radius) ++lo;
  while (hi > lo + 2 && radius[hi] < 0.5f * median_radius) --hi;
  std::vector<glm::dvec3> trimmed(path.begin() + std::ptrdiff_t(lo), path.begin() + std::ptrdiff_t(hi) + 1);
  // smooth over about two cells either side (the staircase of the grid), ends pinned
  const std::vector<glm::dvec3> fine = resample_polyline(trimmed, 0.5 * std::min({g.cell_mm.x, g.cell_mm.y, g.cell_mm.z}));
  const auto half = std::ptrdiff_t(std::ceil(2.0 * (g.cell_mm.x + g.cell_mm.y + g.cell_mm.z) / 3.0 /
                                             (0.5 * std::min({g.cell_mm.x, g.cell_mm.y, g.cell_mm.z}))));
  std::vector<glm::dvec3> smooth(fine.size());
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(fine.size()); ++i) {
    const std::ptrdiff_t w = std::min({half, i, std::ptrdiff_t(fine.size()) - 1 - i});
    glm::dvec3 s(0.0);
    for (std::ptrdiff_t k = -w; k <= w; ++k) s += fine[std::size_t(i + k)];
    smooth[std::size_t(i)] = s / double(2 * w + 1);
  }
  std::vector<glm::dvec3> centred = resample_polyline(smooth, 1.0);
  recentre(centred, v, params, 60.0, 2.5);
  // light smoothing of the recentred points (their rays see folds and polyps), ends pinned
  std::vector<glm::dvec3> evened = centred;
  for (std::size_t i = 2; i + 2 < centred.size(); ++i)
    evened[i] = (centred[i - 2] + centred[i - 1] + centred[i] + centred[i + 1] + centred[i + 2]) / 5.0;
  return resample_polyline(evened, params.point_spacing_mm);
}

// 3. the cores of the kept components and one path through each, as cells from end to end; a
// kept component with no core of at least `min_core_ml` keeps the path through its whole lumen
struct CorePaths {
  std::vector<std::vector<std::uint32_t>> paths;
};

inline CorePaths core_paths(const CentrelineGrid& g, const Geometry& geo, const std::vector<std::int32_t>& label,
                            const std::vector<std::int32_t>& keep, const std::vector<LumenComponent>& comps,
                            const std::vector<std::uint8_t>& kind, const std::vector<float>& wall, const CentrelineParams& params) {
  constexpr double min_core_ml = 1.5;
  const double cell_ml = g.cell_mm.x * g.cell_mm.y * g.cell_mm.z / 1000.0;
  std::vector<std::uint8_t> core_kind(kind.size(), Other);
  std::vector<char> kept(comps.size(), 0);
  for (std::int32_t c : keep) kept[std::size_t(c)] = 1;
  for (std::uint64_t i = 0; i < kind.size(); ++i)
    if (kind[i] != Other && kept[std::size_t(label[i])] && wall[i] >= float(params.core_mm)) core_kind[i] = Air;
  std::vector<std::int32_t> core_label;
  const std::vector<LumenComponent> cores = lumen_components(g, geo, core_kind, core_label);
  CorePaths out;
  GeodesicWork work;
  std::vector<char> has_core(comps.size(), 0);
  for (std::size_t k = 0; k < cores.size(); ++k) {
    if (double(cores[k].cells.size()) * cell_ml < min_core_ml) continue;
    std::vector<std::uint32_t> cells;
    component_path(g, core_label, std::int32_t(k), cores[k], wall, cells, work);
    if (cells.size() < 3) continue;
    has_core[std::size_t(label[cells.front()])] = 1;
    out.paths.push_back(std::move(cells));
  }
  for (std::int32_t c : keep) {
    if (has_core[std::size_t(c)]) continue;
    std::vector<std::uint32_t> cells;
    component_path(g, label, c, comps[std::size_t(c)], wall, cells, work);
    if (cells.size() >= 3) out.paths.push_back(std::move(cells));
  }
  return out;
}

// unit direction in which a path of cells leaves its end (or enters at its start), over 10 mm
inline glm::dvec3 path_direction(const CentrelineGrid& g, const Geometry& geo, const std::vector<std::uint32_t>& cells, bool at_end) {
  const std::size_t n = cells.size(), k = std::min<std::size_t>(n - 1, std::size_t(std::ceil(10.0 / g.cell_mm.x)));
  const glm::dvec3 d = at_end ? geo.index_to_world(g.index_of(cells[n - 1])) - geo.index_to_world(g.index_of(cells[n - 1 - k]))
                              : geo.index_to_world(g.index_of(cells[k])) - geo.index_to_world(g.index_of(cells[0]));
  return glm::length(d) > 0 ? glm::normalize(d) : glm::dvec3(0.0);
}

// 5. the core paths chained from the lowest end (see the file comment)
struct ChainedPath {
  std::vector<std::vector<std::uint32_t>> runs;  // cells joined through the lumen
  std::vector<char> gap_before;                  // run r follows run r - 1 across a straight gap
  std::vector<std::size_t> left_over;            // cores not chained
};

inline ChainedPath chain_cores(const CentrelineGrid& g, const Geometry& geo, const std::vector<std::int32_t>& label,
                               const CorePaths& cores, const std::vector<float>& wall, const CentrelineParams& params) {
  ChainedPath out;
  const std::size_t n = cores.paths.size();
  if (n == 0) return out;
  auto world = [&](std::uint32_t i) { return geo.index_to_world(g.index_of(i)); };
  std::vector<char> used(n, 0);
  std::size_t first = 0;
  bool first_reversed = false;
  double lowest = std::numeric_limits<double>::max();
  for (std::size_t k = 0; k < n; ++k)
    for (const bool back : {false, true}) {
      const double z = world(back ? cores.paths[k].back() : cores.paths[k].front()).z;
      if (z < lowest) lowest = z, first = k, first_reversed = back;
    }
  auto cells_of = [&](std::size_t k, bool reversed) {
    std::vector<std::uint32_t> cells = cores.paths[k];
    if (reversed) std::reverse(cells.begin(), cells.end());
    used[k] = 1;
    return cells;
  };
  out.runs.push_back(cells_of(first, first_reversed));
  out.gap_before.push_back(0);
  const float eps = float(0.25 * std::min({g.cell_mm.x, g.cell_mm.y, g.cell_mm.z}));
  const auto unit = [](std::uint32_t) { return 1.0f; };
  const float reach = float(1.5 * params.max_gap_mm + 10.0);
  // A core ends in a tip where the lumen narrows, off the middle where it flattens (a collapse):
  // joins start and end this far back along the cores.
  const double back_off = 2.0 * params.core_mm + 3.0;
  auto path_length = [&](const std::vector<std::uint32_t>& cells, std::size_t from, std::size_t to) {
    return glm::length(world(cells[from]) - world(cells[to]));
  };
  auto trim_tail = [&](std::vector<std::uint32_t>& cells) {
    std::size_t keep = cells.size();
    while (keep > 3 && path_length(cells, keep - 1, cells.size() - 1) < back_off) --keep;
    cells.resize(keep);
  };
  GeodesicWork unit_work, middle_work;
  for (;;) {
    std::vector<std::uint32_t> tail_backup = out.runs.back();
    trim_tail(out.runs.back());
    const std::uint32_t e = out.runs.back().back();
    const glm::dvec3 leaving = path_direction(g, geo, out.runs.back(), true);
    const std::vector<float>& d = geodesic(g, label, label[e], {e}, unit, unit_work, reach);
    double best = std::numeric_limits<double>::max();
    std::size_t pick = n;
    bool pick_reversed = false, through_lumen = false;
    for (std::size_t k = 0; k < n; ++k) {
      if (used[k]) continue;
      for (const bool back : {false, true}) {
        const std::uint32_t c = back ? cores.paths[k].back() : cores.paths[k].front();
        const double straight = glm::length(world(c) - world(e));
        double cost = 0;
        bool lumen = false;
        if (std::isfinite(d[c]) && d[c] <= 1.5 * straight + 10.0) {
          cost = d[c], lumen = true;
        } else if (straight <= params.max_gap_mm) {
          // across closed lumen the colon goes on the way it went: the gap leaves this core and
          // enters the next within 75 degrees of their own directions
          std::vector<std::uint32_t> entering = cores.paths[k];
          if (back) std::reverse(entering.begin(), entering.end());
          std::reverse(entering.begin(), entering.end());
          trim_tail(entering);  // as it will join: its tip left off
          std::reverse(entering.begin(), entering.end());
          const glm::dvec3 into = glm::normalize(world(entering.front()) - world(e));
          if (glm::dot(leaving, into) < 0.26 || glm::dot(into, path_direction(g, geo, entering, false)) < 0.26) continue;
          cost = 1.5 * straight + 10.0;  // a gap costs more than a way through the lumen
        } else {
          continue;
        }
        if (cost < best) best = cost, pick = k, pick_reversed = back, through_lumen = lumen;
      }
    }
    if (pick == n) {
      out.runs.back() = std::move(tail_backup);  // the path's far end keeps its cells
      break;
    }
    std::vector<std::uint32_t> next = cells_of(pick, pick_reversed);
    std::reverse(next.begin(), next.end());
    trim_tail(next);
    std::reverse(next.begin(), next.end());
    if (through_lumen) {
      // the middle of the lumen between them, among the cells near the shortest way
      const std::uint32_t target = next.front();
      const float limit = d[target] + 20.0f;
      (void)geodesic(g, label, label[e], {e},
                     [&](std::uint32_t j) {
                       return d[j] <= limit ? 1.0f / ((wall[j] + eps) * (wall[j] + eps)) : std::numeric_limits<float>::infinity();
                     },
                     middle_work);
      const std::vector<std::uint32_t>& parent = middle_work.parent;
      std::vector<std::uint32_t> link;
      for (std::uint32_t i = parent[target]; i != e && i != std::numeric_limits<std::uint32_t>::max(); i = parent[i]) link.push_back(i);
      auto& run = out.runs.back();
      run.insert(run.end(), link.rbegin(), link.rend());
      run.insert(run.end(), next.begin(), next.end());
    } else {
      out.runs.push_back(std::move(next));
      out.gap_before.push_back(1);
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    if (!used[k]) out.left_over.push_back(k);
  return out;
}
}  // namespace detail

/// Finds the lumen and its centreline (see the file comment). Throws `Error` for parameters
/// out of range (cell 0.3..10 mm, spacing of points 0.1..1 mm, core 0.5..30 mm, gap 0..1000 mm).
template <class V>
Centreline find_centreline(const V& volume, const CentrelineParams& params = {}) {
  using namespace detail;
  const auto v = const_view(volume);
  if (!(params.cell_mm >= 0.3 && params.cell_mm <= 10)) throw Error("centreline", "cell_mm must be 0.3..10 mm");
  if (!(params.point_spacing_mm >= 0.1 && params.point_spacing_mm <= 1.0))
    throw Error("centreline", "point_spacing_mm must be 0.1..1 mm");
  if (!(params.air_hu < params.fluid_hu)) throw Error("centreline", "air_hu must lie below fluid_hu");
  if (!(params.core_mm >= 0.5 && params.core_mm <= 30)) throw Error("centreline", "core_mm must be 0.5..30 mm");
  if (!(params.max_gap_mm >= 0 && params.max_gap_mm <= 1000)) throw Error("centreline", "max_gap_mm must be 0..1000 mm");
  const Geometry& geo = v.geometry();
  const auto report = [&](double fraction) {
    if (params.progress) params.progress(fraction);
  };
  const CentrelineGrid g = centreline_grid(v, params.cell_mm, params.threads);
  report(0.3);  // the pass over every voxel; what follows works on cells
  Centreline result;
  if (g.size.x < 3 || g.size.y < 3 || g.size.z < 3) {
    result.note = "the volume is too small for a lumen at this cell size";
    return result;
  }

  const std::vector<std::uint8_t> kind = lumen_kinds(g, params);
  std::vector<std::int32_t> label;
  const std::vector<LumenComponent> comps = lumen_components(g, geo, kind, label);
  const double cell_ml = g.cell_mm.x * g.cell_mm.y * g.cell_mm.z / 1000.0;
  const auto [keep, left_side, left_lung, left_small] = kept_components(comps, g, geo, params);
  if (keep.empty()) {
    result.note = comps.empty() ? "no air below " + std::to_string(int(params.air_hu)) + " HU: no lumen"
                                : "no lumen component is left (" + std::to_string(left_side) + " touch the side faces, " +
                                      std::to_string(left_lung) + " look like lung, " + std::to_string(left_small) +
                                      " are smaller than " + std::to_string(params.min_volume_ml) + " ml)";
    return result;
  }

  const std::vector<float> wall = wall_distance(g, kind);

  // the cores, one path through each (a kept component without a core keeps its own path)
  const CorePaths cores = core_paths(g, geo, label, keep, comps, kind, wall, params);
  report(0.7);
  const ChainedPath chain = chain_cores(g, geo, label, cores, wall, params);
  report(0.85);
  auto lumen_ml = [&](std::size_t core) { return double(comps[std::size_t(label[cores.paths[core].front()])].cells.size()) * cell_ml; };
  auto make_segment = [&](const std::vector<glm::dvec3>& path, const std::vector<float>& radius, double volume_ml) {
    CentrelineSegment seg;
    if (path.size() < 3) return seg;
    seg.points_mm = smoothed_centreline(g, v, params, path, radius);
    for (std::size_t i = 1; i < seg.points_mm.size(); ++i) seg.length_mm += glm::length(seg.points_mm[i] - seg.points_mm[i - 1]);
    seg.volume_ml = volume_ml;
    return seg;
  };
  {
    std::vector<glm::dvec3> path;
    std::vector<float> radius;
    std::vector<std::pair<glm::dvec3, glm::dvec3>> gap_ends;
    double volume_ml = 0;
    std::vector<std::int32_t> lumens;
    for (std::size_t r = 0; r < chain.runs.size(); ++r) {
      const auto& run = chain.runs[r];
      if (r > 0 && chain.gap_before[r]) {
        // across the closed lumen: a cubic that leaves and meets the two cores along their own
        // directions (the colon keeps bending where it is collapsed)
        const auto& before = chain.runs[r - 1];
        const glm::dvec3 a = path.back(), b = geo.index_to_world(g.index_of(run.front()));
        const double chord = glm::length(b - a);
        const glm::dvec3 ta = path_direction(g, geo, before, true) * chord, tb = path_direction(g, geo, run, false) * chord;
        gap_ends.emplace_back(a, b);
        const int steps = std::max(1, int(std::ceil(chord / g.cell_mm.x)));
        for (int k = 1; k < steps; ++k) {
          const double u = double(k) / steps, u2 = u * u, u3 = u2 * u;
          path.push_back(a * (2 * u3 - 3 * u2 + 1) + ta * (u3 - 2 * u2 + u) + b * (3 * u2 - 2 * u3) + tb * (u3 - u2));
          radius.push_back(0.5f * (radius.back() + wall[run.front()]));
        }
      }
      for (std::uint32_t cell : run) {
        path.push_back(geo.index_to_world(g.index_of(cell)));
        radius.push_back(wall[cell]);
        if (std::find(lumens.begin(), lumens.end(), label[cell]) == lumens.end()) {
          lumens.push_back(label[cell]);
          volume_ml += double(comps[std::size_t(label[cell])].cells.size()) * cell_ml;
        }
      }
    }
    CentrelineSegment whole = make_segment(path, radius, volume_ml);
    if (!whole.points_mm.empty()) {
      for (const auto& [a, b] : gap_ends) {
        CentrelineGap gap{a, b, glm::length(b - a), 0.0};
        double arc = 0, best = std::numeric_limits<double>::max();
        for (std::size_t i = 0; i < whole.points_mm.size(); ++i) {
          if (i) arc += glm::length(whole.points_mm[i] - whole.points_mm[i - 1]);
          const double d = glm::length(whole.points_mm[i] - a);
          if (d < best) best = d, gap.arc_mm = arc;
        }
        result.gaps.push_back(gap);
      }
      const bool patient = geo.has_patient_frame();
      result.start_name = !patient ? "" : whole.length_mm >= 700.0 ? "rectum" : "inferior";
      result.end_name = !patient ? "" : whole.length_mm >= 700.0 ? "caecum" : "superior";
      result.segments.push_back(std::move(whole));
    }
  }
  // a core left over that runs alongside the chained path all the way (the fluid under the air
  // of a deep pool, a side pocket) is part of it, not a segment of its own
  std::vector<glm::dvec3> chained;
  for (const auto& run : chain.runs)
    for (std::uint32_t cell : run) chained.push_back(geo.index_to_world(g.index_of(cell)));
  int alongside = 0;
  std::vector<CentrelineSegment> others;
  for (std::size_t k : chain.left_over) {
    double farthest = 0;
    for (std::uint32_t cell : cores.paths[k]) {
      const glm::dvec3 x = geo.index_to_world(g.index_of(cell));
      double nearest = std::numeric_limits<double>::max();
      for (const glm::dvec3& y : chained) nearest = std::min(nearest, glm::dot(x - y, x - y));
      farthest = std::max(farthest, nearest);
    }
    if (std::sqrt(farthest) < 30.0) {
      ++alongside;
      continue;
    }
    std::vector<glm::dvec3> path;
    std::vector<float> radius;
    for (std::uint32_t cell : cores.paths[k]) path.push_back(geo.index_to_world(g.index_of(cell))), radius.push_back(wall[cell]);
    CentrelineSegment seg = make_segment(path, radius, lumen_ml(k));
    if (!seg.points_mm.empty()) others.push_back(std::move(seg));
  }
  std::sort(others.begin(), others.end(), [](const CentrelineSegment& x, const CentrelineSegment& y) { return x.length_mm > y.length_mm; });
  for (auto& seg : others) result.segments.push_back(std::move(seg));
  report(1.0);
  if (left_side + left_lung + left_small > 0)
    result.note = "left out: " + detail::counted(std::uint64_t(left_side), "air component") + " at the side faces (outside air), " +
                  std::to_string(left_lung) + " lung, " + std::to_string(left_small) + " under " +
                  std::to_string(int(params.min_volume_ml)) + " ml";
  if (alongside > 0)
    result.note += std::string(result.note.empty() ? "" : "; ") + detail::counted(std::uint64_t(alongside), "core") +
                   " alongside the path within 30 mm (fluid under air, side pockets) merged into it";
  return result;
}

/// How a found centreline agrees with a true one (both world mm, ordered polylines): the found
/// points' distance to the true line (mean, max), the share of the true line within
/// `within_mm` of the found one, the length ratio, and the order: each found point's arc length
/// along the true line, the largest jump between neighbours and how many steps go back by more
/// than 3 mm. True points that `skip` returns true for (where no path can go, such as a
/// catheter's balloon) are left out of the coverage, and found points whose nearest true point
/// is such a point out of the mean and max. O(found x true).
struct CentrelineAgreement {
  double mean_mm = 0, max_mm = 0;
  double coverage = 0;          ///< 0..1
  double length_ratio = 0;      ///< found / true
  double max_arc_jump_mm = 0;
  int backward_steps = 0;
  double first_arc_mm = 0, last_arc_mm = 0;  ///< where the found path starts and ends on the true line
};

template <class Skip>
CentrelineAgreement centreline_agreement(const std::vector<glm::dvec3>& found, const std::vector<glm::dvec3>& truth,
                                         double within_mm, const Skip& skip) {
  CentrelineAgreement a;
  if (found.size() < 2 || truth.size() < 2) return a;
  std::vector<double> truth_arc(truth.size(), 0.0);
  for (std::size_t i = 1; i < truth.size(); ++i) truth_arc[i] = truth_arc[i - 1] + glm::length(truth[i] - truth[i - 1]);
  // distance to a polyline and the arc length of the foot point
  glm::dvec3 foot_point(0.0);
  auto foot = [&foot_point](const glm::dvec3& x, const std::vector<glm::dvec3>& p, const std::vector<double>* arc, double& at) {
    double best = std::numeric_limits<double>::max();
    for (std::size_t i = 1; i < p.size(); ++i) {
      const glm::dvec3 u = p[i] - p[i - 1];
      const double uu = glm::dot(u, u);
      const double f = uu > 0 ? std::clamp(glm::dot(x - p[i - 1], u) / uu, 0.0, 1.0) : 0.0;
      const double d = glm::length(x - (p[i - 1] + u * f));
      if (d < best) {
        best = d, foot_point = p[i - 1] + u * f;
        if (arc) at = (*arc)[i - 1] + f * ((*arc)[i] - (*arc)[i - 1]);
      }
    }
    return best;
  };
  double found_length = 0, previous = 0;
  int measured = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (i) found_length += glm::length(found[i] - found[i - 1]);
    double at = 0;
    const double d = foot(found[i], truth, &truth_arc, at);
    if (!skip(foot_point)) {
      ++measured;
      a.mean_mm += d;
      a.max_mm = std::max(a.max_mm, d);
    }
    if (i) {
      a.max_arc_jump_mm = std::max(a.max_arc_jump_mm, std::abs(at - previous));
      a.backward_steps += at < previous - 3.0;
    } else {
      a.first_arc_mm = at;
    }
    previous = at;
  }
  a.last_arc_mm = previous;
  a.mean_mm /= double(std::max(measured, 1));
  int counted = 0, covered = 0;
  double unused = 0;
  for (const glm::dvec3& x : truth) {
    if (skip(x)) continue;
    ++counted;
    covered += foot(x, found, nullptr, unused) <= within_mm;
  }
  a.coverage = counted ? double(covered) / counted : 0.0;
  a.length_ratio = found_length / truth_arc.back();
  return a;
}

/// The centreline as JSON: {"frame": "LPS", "start": "rectum", "end": "caecum", "gaps":
/// [{"from_mm": [x, y, z], "to_mm": [x, y, z], "length_mm": L, "arc_mm": s}], "segments":
/// [{"points_mm": [[x, y, z], ...], "length_mm": L, "volume_ml": V}]} (start and end null
/// without a patient frame).
inline std::string centreline_json(const Centreline& c) {
  detail::JsonWriter j;
  j.object_begin();
  j.field("frame", "LPS");
  j.key("start"); if (c.start_name.empty()) j.null(); else j.string(c.start_name);
  j.key("end"); if (c.end_name.empty()) j.null(); else j.string(c.end_name);
  j.objects("gaps", c.gaps, [&](const CentrelineGap& g) {
    j.field("from_mm", g.from); j.field("to_mm", g.to);
    j.field("length_mm", g.length_mm);
    j.field("arc_mm", g.arc_mm);
  });
  j.objects("segments", c.segments, [&](const CentrelineSegment& s) {
    j.field("length_mm", s.length_mm);
    j.field("volume_ml", s.volume_ml);
    j.key("points_mm"); j.array_begin();
    for (const glm::dvec3& p : s.points_mm) j.vector(p);
    j.array_end();
  });
  j.object_end();
  return j.str();
}

/// Slicer's schema identifier of a Markups file (an identifier, not a download: Slicer matches
/// "markups-schema-v1.N.N.json").
inline constexpr const char* slicer_markups_schema =
    "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/"
    "markups-schema-v1.0.3.json#";

/// The centreline as a 3D Slicer Markups file (`.mrk.json`): one open curve per segment
/// ("type": "Curve", "coordinateSystem": "LPS", millimetres), named "centreline" for the path
/// and "segment N" for the others, with control points every `spacing_mm` of arc length (the
/// ends always kept; Slicer draws a spline through them: at 5 mm it stays within a few tenths of
/// a millimetre of the 1 mm path on the phantoms' bends). Labels "CL-1", "CL-2", ... along the
/// path from its start (the rectum on a whole colon). A segment of fewer than 2 points is left
/// out; `spacing_mm` must be positive and finite (else 5 is used).
inline std::string centreline_markups_json(const Centreline& c, double spacing_mm = 5.0) {
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) spacing_mm = 5.0;
  detail::JsonWriter j;
  j.object_begin();
  j.field("@schema", slicer_markups_schema);
  j.key("markups"); j.array_begin();
  for (std::size_t k = 0; k < c.segments.size(); ++k) {
    const std::vector<glm::dvec3>& p = c.segments[k].points_mm;
    if (p.size() < 2) continue;
    std::vector<glm::dvec3> kept{p.front()};
    double since = 0;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      since += glm::length(p[i] - p[i - 1]);
      if (since >= spacing_mm) kept.push_back(p[i]), since = 0;
    }
    kept.push_back(p.back());
    j.object_begin();
    j.field("type", "Curve");
    j.field("name", k == 0 ? std::string("centreline") : "segment " + std::to_string(k));
    j.field("coordinateSystem", "LPS");
    j.field("labelFormat", k == 0 ? "CL-%d" : "S" + std::to_string(k) + "-%d");
    j.key("controlPoints"); j.array_begin();
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const std::string id = std::to_string(i + 1);
      j.object_begin();
      j.field("id", id);
      j.field("label", (k == 0 ? std::string("CL-") : "S" + std::to_string(k) + "-") + id);
      j.key("position"); j.array_begin(); j.number(kept[i].x); j.number(kept[i].y); j.number(kept[i].z); j.array_end();
      j.field("positionStatus", "defined");
      j.object_end();
    }
    j.array_end();
    j.object_end();
  }
  j.array_end();
  j.object_end();
  return j.str();
}

/// The centreline as VTK XML PolyData (one polyline per segment; point data "segment" and
/// "arc_length_mm"), for ParaView and 3D Slicer; binary unless `encoding` asks for text.
inline std::string centreline_vtp(const Centreline& c, detail::VtpEncoding encoding = detail::VtpEncoding::Binary) {
  std::vector<glm::dvec3> points;
  std::vector<std::vector<std::uint32_t>> lines;
  detail::VtpArray segment{"segment", "Int32", 1, {}}, arc{"arc_length_mm", "Float64", 1, {}};
  for (std::size_t k = 0; k < c.segments.size(); ++k) {
    const auto& p = c.segments[k].points_mm;
    std::vector<std::uint32_t> line;
    double s = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (i) s += glm::length(p[i] - p[i - 1]);
      line.push_back(std::uint32_t(points.size()));
      points.push_back(p[i]);
      segment.values.push_back(double(k));
      arc.values.push_back(s);
    }
    lines.push_back(std::move(line));
  }
  return detail::vtp_document(points, lines, true, {segment, arc}, encoding);
}

}  // namespace endocast
