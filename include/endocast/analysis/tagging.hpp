#pragma once
/// @file tagging.hpp
/// @brief How a CT colonography volume is tagged, measured from its voxels alone: the air and
/// soft-tissue peaks, the noise in air, the air-over-fluid edges along gravity (their 10-90 %
/// rise), the tagged fluid's intensities, the pools' depths, and the fluid levels themselves
/// (one horizontal plane per pool) with a brick map that tells the ray program where a level
/// lies. `endocast info --tagging FILE` prints it; the cleansing derives its defaults from it.
///
/// Frames: heights are world mm against gravity (height = -dot(x, gravity)); edge widths are in
/// voxels of the index axis closest to gravity and in mm. The scan walks voxel columns along
/// that axis, so gravity must lie within 25 degrees of an index axis (true for supine, prone and
/// decubitus scans); otherwise no edge is measured and `note` says why.
///
/// Degenerate input: a volume without air, tissue or fluid gets NaN for what it lacks (never a
/// throw); NaN voxels count as neither air nor fluid.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../detail/parallel.hpp"
#include "../volume.hpp"

namespace endocast {

/// One pool's air-fluid level.
struct FluidLevel {
  double height_mm = 0;    ///< of the plane, against gravity (the 50 % point of the edge)
  double area_mm2 = 0;     ///< of the level's columns, across gravity
  std::size_t columns = 0;
  double flat_share = 0;   ///< share of its columns within one voxel of the plane
  bool cut_by_border = false;  ///< some of its fluid runs to the volume's border
};

/// The measurement (see the file comment).
struct TaggingMeasurement {
  glm::dvec3 gravity{0.0};  ///< unit, world; given or found (the axis direction with most levels)
  bool gravity_found = false;
  int axis = -1;            ///< index axis walked along gravity (-1: none fits)
  std::string note;         ///< why something could not be measured
  double air_hu = std::numeric_limits<double>::quiet_NaN();     ///< histogram peak below -600 HU
  double tissue_hu = std::numeric_limits<double>::quiet_NaN();  ///< histogram peak in -30..150 HU
  double air_noise_sd_hu = std::numeric_limits<double>::quiet_NaN();  ///< robust SD in open air
  std::uint64_t air_voxels = 0;
  std::size_t edges = 0;           ///< air-over-bright edges along gravity, in levels
  double edge_width_voxels_p10 = std::numeric_limits<double>::quiet_NaN();
  double edge_width_voxels = std::numeric_limits<double>::quiet_NaN();  ///< median 10-90 % rise
  double edge_width_voxels_p90 = std::numeric_limits<double>::quiet_NaN();
  double edge_width_mm = std::numeric_limits<double>::quiet_NaN();      ///< median, mm
  double fluid_hu_p10 = std::numeric_limits<double>::quiet_NaN();
  double fluid_hu = std::numeric_limits<double>::quiet_NaN();  ///< median inside the pools
  double fluid_hu_p90 = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t fluid_voxels = 0;
  double pool_depth_mm = std::numeric_limits<double>::quiet_NaN();      ///< median over columns
  double pool_depth_mm_max = std::numeric_limits<double>::quiet_NaN();
  std::vector<FluidLevel> levels;
  double level_area_mm2 = 0;            ///< the levels' area along `gravity`
  double runner_up_level_area_mm2 = 0;  ///< found gravity: the largest level area along another direction tried
  /// Per brick of `brick` voxels (x fastest): the height of the level passing through it or
  /// its neighbours, NaN where none.
  std::uint64_t brick = 4;
  glm::u64vec3 brick_grid{0};
  std::vector<float> brick_level_mm;

  [[nodiscard]] bool has_levels() const noexcept { return !levels.empty(); }
};

namespace detail {

struct LevelCandidate {
  std::uint64_t u = 0, v = 0;  // column
  double x50 = 0;              // index along the walked axis
  double height = 0, width = 0;
  std::uint32_t fluid_begin = 0, fluid_end = 0;  // into the shared fluid sample list
  double depth_mm = 0;
  bool at_border = false;
};

inline double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void join(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

/// The stages of `measure_tagging`.
template <class View>
double voxel_hu(const View& view, std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  const glm::u64vec3 n = view.size();
  return view.rescale().to_hu(double(view.data()[x + n.x * (y + n.y * z)]));
}

// the air and tissue peaks of the histogram, 10 HU bins over -1100..3100
template <class View>
void histogram_peaks(const View& view, TaggingMeasurement& m) {
  const Rescale rs = view.rescale();
  std::vector<std::uint64_t> h(420, 0);
  const std::uint64_t count = view.voxel_count();
  const std::uint64_t stride = std::max<std::uint64_t>(1, count / 4000000);
  for (std::uint64_t i = 0; i < count; i += stride) {
    const double v = rs.to_hu(double(view.data()[i]));
    if (!(v >= -1100 && v < 3100)) continue;
    ++h[std::size_t((v + 1100) / 10)];
  }
  auto peak = [&](double lo, double hi) {
    std::size_t best = 0;
    std::uint64_t most = 0;
    for (std::size_t b = std::size_t((lo + 1100) / 10); b < std::size_t((hi + 1100) / 10); ++b)
      if (h[b] > most) most = h[b], best = b;
    return most ? -1100 + 10.0 * double(best) + 5.0 : std::numeric_limits<double>::quiet_NaN();
  };
  m.air_hu = peak(-1100, -600);
  m.tissue_hu = peak(-30, 150);
}

// open-air noise: voxels whose 3^3 neighbourhood stays within 250 HU of the air peak
template <class View>
void air_noise(const View& view, double air, TaggingMeasurement& m) {
  const glm::u64vec3 n = view.size();
  auto hu = [&](std::uint64_t x, std::uint64_t y, std::uint64_t z) { return voxel_hu(view, x, y, z); };
  std::vector<double> values;
  const std::uint64_t step = std::max<std::uint64_t>(1, std::uint64_t(std::cbrt(double(view.voxel_count()) / 2e6)));
  for (std::uint64_t z = 1; z + 1 < n.z; z += step)
    for (std::uint64_t y = 1; y + 1 < n.y; y += step)
      for (std::uint64_t x = 1; x + 1 < n.x; x += step) {
        bool open = true;
        for (std::uint64_t dz = 0; dz < 3 && open; ++dz)
          for (std::uint64_t dy = 0; dy < 3 && open; ++dy)
            for (std::uint64_t dx = 0; dx < 3 && open; ++dx)
              open = std::abs(hu(x + dx - 1, y + dy - 1, z + dz - 1) - air) < 250.0;
        if (open) values.push_back(hu(x, y, z));
      }
  m.air_voxels = values.size();
  if (values.size() >= 100) {
    const double med = detail::quantile(values, 0.5);
    for (double& v : values) v = std::abs(v - med);
    m.air_noise_sd_hu = 1.4826 * detail::quantile(values, 0.5);
  }
}

/// What a direction's columns hold: the edge candidates, and the fluid samples of their pools.
struct EdgeScan {
  std::vector<LevelCandidate> cands;
  std::vector<float> fluid;
};

/// The axis of the columns and how their samples map to the volume.
struct ColumnFrame {
  int axis = 0, ua = 1, va = 2;
  bool forward = true;      // samples run along +axis
  std::uint64_t na = 0;     // samples per column
  glm::dvec3 down{0.0};     // gravity
};

// One column along gravity (u, v): its air-over-fluid edges, each with the pool below it.
inline void column_edges(const std::vector<double>& column, std::uint64_t u, std::uint64_t v, const ColumnFrame& cf, const Geometry& g,
                         double air_edge, double bright, double tissue, EdgeScan& out) {
  const int axis = cf.axis, ua = cf.ua, va = cf.va;
  const bool forward = cf.forward;
  const std::uint64_t na = cf.na;
  const glm::dvec3& down = cf.down;
  std::vector<LevelCandidate>& cands = out.cands;
  std::vector<float>& fluid_samples = out.fluid;
  std::int64_t last_air = -1000;
  bool enclosed = false;  // the air run began below a non-air sample: lumen, not outside the body
  for (std::uint64_t k = 0; k < na; ++k) {
    const double c = column[k];
    if (c < air_edge) {
      if (last_air != std::int64_t(k) - 1) enclosed = k > 0;
      last_air = std::int64_t(k);
      continue;
    }
    if (!(c > bright) || std::int64_t(k) - last_air > 8 || last_air < 0 || !enclosed || k + 2 >= na) continue;
    if (!(column[k + 1] > bright && column[k + 2] > bright)) continue;
    // a direct rise: an air-fluid edge crosses the soft-tissue band within one sample,
    // a wall with tagged material behind it (or bone under skin) dwells there
    int in_band = 0;
    for (std::int64_t j = last_air + 1; j < std::int64_t(k); ++j) in_band += std::abs(column[std::size_t(j)] - tissue) < 100.0;
    if (in_band > 1) continue;
    // an edge from air into at least three voxels of tagged material
    const std::uint64_t a0 = std::uint64_t(std::max<std::int64_t>(0, last_air - 2));
    std::vector<double> lo(column.begin() + std::ptrdiff_t(a0), column.begin() + last_air + 1);
    std::vector<double> hi;
    for (std::uint64_t j = k + 2; j < std::min(na, k + 5); ++j) hi.push_back(column[j]);
    const double A = detail::quantile(lo, 0.5), F = detail::quantile(hi, 0.5);
    // the plane at half the edge's full rise: a shallow pool's floor already pulls the median of
    // the samples below the edge down, which would lift the plane by up to half a voxel
    const double peak = *std::max_element(hi.begin(), hi.end());
    auto crossing = [&](double level) {
      for (std::uint64_t j = std::uint64_t(last_air) + 1; j < std::min(na, k + 5); ++j)
        if (column[j] >= level) {
          const double d = column[j] - column[j - 1];
          return double(j - 1) + (d > 0 ? (level - column[j - 1]) / d : 1.0);
        }
      return double(k);
    };
    LevelCandidate cand;
    cand.u = u, cand.v = v;
    const double x10 = crossing(A + 0.1 * (F - A)), x90 = crossing(A + 0.9 * (F - A));
    cand.x50 = crossing(A + 0.5 * (std::max(F, peak) - A));
    cand.width = x90 - x10;
    glm::dvec3 ci;
    ci[axis] = forward ? cand.x50 : double(na - 1) - cand.x50;
    ci[ua] = double(u), ci[va] = double(v);
    cand.height = -glm::dot(g.index_to_world(ci), down);
    // the pool below: from past the edge to where the fluid gives way to tissue
    const double fall = 0.5 * (tissue + F);
    std::uint64_t j = k;
    while (j < std::min(na, k + 5) && !(column[j] > fall)) ++j;
    while (j < na && column[j] > fall) ++j;
    cand.at_border = j >= na;
    double end = double(j);
    if (j < na && j > 0) {
      const double d = column[j - 1] - column[j];
      end = double(j - 1) + (d > 0 ? (column[j - 1] - fall) / d : 0.0);
    }
    cand.depth_mm = (end - cand.x50) * g.spacing[axis];
    cand.fluid_begin = std::uint32_t(fluid_samples.size());
    for (std::uint64_t s = std::uint64_t(std::ceil(x90)) + 1; s + 3 < j; ++s) fluid_samples.push_back(float(column[s]));
    cand.fluid_end = std::uint32_t(fluid_samples.size());
    cands.push_back(cand);
    k = j;  // on past the pool
    last_air = -1000;
  }
}

// Every column along gravity, walked in its direction: the edge candidates and their pools'
// fluid. The columns of each v run in parallel, each into its own lists, joined in v order: the
// same candidates in the same order as one pass over (v, u), on any number of threads.
template <class View>
EdgeScan edges_along(const View& view, const ColumnFrame& cf, double air_edge, double bright, double tissue, unsigned threads) {
  const glm::u64vec3 n = view.size();
  const int axis = cf.axis, ua = cf.ua, va = cf.va;
  const std::uint64_t na = cf.na, nu = n[ua], nv = n[va];
  std::vector<EdgeScan> slabs(nv);
  // columns gathered `block` values of v at a time: along x (gravity along y) those are
  // neighbours in memory, so each cache line is read once instead of once per column
  constexpr std::uint64_t block = 16;
  parallel_for((nv + block - 1) / block, threads, [&](std::uint64_t vb) {
    const std::uint64_t v0 = vb * block, vcount = std::min(block, nv - v0);
    std::vector<std::vector<double>> gathered(vcount, std::vector<double>(na));
    for (std::uint64_t u = 0; u < nu; ++u) {
      for (std::uint64_t k = 0; k < na; ++k)
        for (std::uint64_t b = 0; b < vcount; ++b) {
          glm::u64vec3 idx;
          idx[axis] = cf.forward ? k : na - 1 - k;
          idx[ua] = u, idx[va] = v0 + b;
          gathered[b][k] = voxel_hu(view, idx.x, idx.y, idx.z);
        }
      for (std::uint64_t b = 0; b < vcount; ++b)
        column_edges(gathered[b], u, v0 + b, cf, view.geometry(), air_edge, bright, tissue, slabs[v0 + b]);
    }
  });
  EdgeScan all;
  for (EdgeScan& slab : slabs) {
    const auto offset = std::uint32_t(all.fluid.size());
    for (LevelCandidate& c : slab.cands) c.fluid_begin += offset, c.fluid_end += offset;
    all.cands.insert(all.cands.end(), slab.cands.begin(), slab.cands.end());
    all.fluid.insert(all.fluid.end(), slab.fluid.begin(), slab.fluid.end());
    slab = {};
  }
  return all;
}

// Pools: edge candidates of neighbouring columns at nearly the same height (within `tol` mm),
// as groups of candidate indices.
inline std::vector<std::vector<std::uint32_t>> pools(const std::vector<LevelCandidate>& cands, std::uint64_t nu, std::uint64_t nv, double tol) {
  UnionFind uf(cands.size());
  std::vector<std::vector<std::uint32_t>> by_column(nu * nv);
  for (std::uint32_t i = 0; i < cands.size(); ++i) by_column[cands[i].u + nu * cands[i].v].push_back(i);
  for (std::uint32_t i = 0; i < cands.size(); ++i) {
    const auto& c = cands[i];
    for (int dv = -1; dv <= 0; ++dv)
      for (int du = -1; du <= 1; ++du) {
        if (dv == 0 && du >= 0) continue;
        const std::int64_t uu = std::int64_t(c.u) + du, vv = std::int64_t(c.v) + dv;
        if (uu < 0 || vv < 0 || uu >= std::int64_t(nu)) continue;
        for (std::uint32_t o : by_column[std::uint64_t(uu) + nu * std::uint64_t(vv)])
          if (std::abs(cands[o].height - c.height) < tol) uf.join(i, o);
      }
  }
  std::vector<std::vector<std::uint32_t>> groups(cands.size());
  for (std::uint32_t i = 0; i < cands.size(); ++i) groups[uf.find(i)].push_back(i);
  return groups;
}

// The fluid levels (wide, flat pools), their brick map, and the edge, fluid and depth figures
// over them, into m; returns the levels' area (mm^2).
inline double measure_levels(const EdgeScan& scan, const std::vector<std::vector<std::uint32_t>>& groups, const Geometry& g,
                             const ColumnFrame& cf, TaggingMeasurement& m) {
  const glm::u64vec3 n = g.size;
  const int axis = cf.axis, ua = cf.ua, va = cf.va;
  const bool forward = cf.forward;
  const std::uint64_t na = cf.na, nu = n[ua], nv = n[va];
  const std::vector<LevelCandidate>& cands = scan.cands;
  const std::vector<float>& fluid_samples = scan.fluid;
  const double column_area = g.spacing[ua] * g.spacing[va];
  m.brick_grid = (n + glm::u64vec3(m.brick - 1)) / glm::u64vec3(m.brick);
  m.brick_level_mm.assign(m.brick_grid.x * m.brick_grid.y * m.brick_grid.z, std::numeric_limits<float>::quiet_NaN());
  std::vector<double> widths, fluid, depths;
  std::vector<std::uint64_t> marked;
  double area_sum = 0;
  for (const auto& grp : groups) {
    if (grp.empty()) continue;
    std::vector<double> heights;
    for (std::uint32_t i : grp) heights.push_back(cands[i].height);
    const double h50 = detail::quantile(heights, 0.5);
    std::size_t flat = 0;
    for (double h : heights) flat += std::abs(h - h50) <= g.spacing[axis];
    FluidLevel level;
    level.height_mm = h50;
    level.columns = grp.size();
    level.area_mm2 = double(grp.size()) * column_area;
    level.flat_share = double(flat) / double(grp.size());
    // a level is a wide, flat plane: stool tops are domes, coatings are thin
    if (level.area_mm2 < 30.0 || level.flat_share < 0.6) continue;
    for (std::uint32_t i : grp) {
      const auto& c = cands[i];
      level.cut_by_border = level.cut_by_border || c.at_border || c.u == 0 || c.v == 0 || c.u + 1 == nu || c.v + 1 == nv;
      widths.push_back(c.width);
      depths.push_back(c.depth_mm);
      for (std::uint32_t s = c.fluid_begin; s < c.fluid_end; ++s) fluid.push_back(fluid_samples[s]);
      glm::dvec3 ci;
      ci[axis] = forward ? c.x50 : double(na - 1) - c.x50;
      ci[ua] = double(c.u), ci[va] = double(c.v);
      const glm::u64vec3 b = glm::u64vec3(glm::clamp(ci, glm::dvec3(0.0), glm::dvec3(n - glm::u64vec3(1)))) / m.brick;
      const std::uint64_t bi = b.x + m.brick_grid.x * (b.y + m.brick_grid.y * b.z);
      if (std::isnan(m.brick_level_mm[bi])) marked.push_back(bi);
      m.brick_level_mm[bi] = float(h50);
    }
    area_sum += level.area_mm2;
    m.levels.push_back(level);
  }
  // reach the meniscus at the wall (where the pool is too shallow for an edge) and the
  // iso-surface a voxel above the plane: dilate by two bricks across gravity, one along it
  const std::vector<float> core = m.brick_level_mm;
  const glm::i64vec3 nb(m.brick_grid);
  glm::i64vec3 reach(2);
  reach[axis] = 1;
  for (std::uint64_t bi : marked) {
    const glm::i64vec3 b(std::int64_t(bi % m.brick_grid.x), std::int64_t((bi / m.brick_grid.x) % m.brick_grid.y),
                         std::int64_t(bi / (m.brick_grid.x * m.brick_grid.y)));
    for (std::int64_t dz = -reach.z; dz <= reach.z; ++dz)
      for (std::int64_t dy = -reach.y; dy <= reach.y; ++dy)
        for (std::int64_t dx = -reach.x; dx <= reach.x; ++dx) {
          const glm::i64vec3 q = b + glm::i64vec3(dx, dy, dz);
          if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= nb.x || q.y >= nb.y || q.z >= nb.z) continue;
          const std::uint64_t qi = std::uint64_t(q.x + nb.x * (q.y + nb.y * q.z));
          if (std::isnan(m.brick_level_mm[qi])) m.brick_level_mm[qi] = core[bi];
        }
  }
  m.edges = widths.size();
  m.edge_width_voxels_p10 = detail::quantile(widths, 0.1);
  m.edge_width_voxels = detail::quantile(widths, 0.5);
  m.edge_width_voxels_p90 = detail::quantile(widths, 0.9);
  m.edge_width_mm = m.edge_width_voxels * g.spacing[axis];
  m.fluid_voxels = fluid.size();
  m.fluid_hu_p10 = detail::quantile(fluid, 0.1);
  m.fluid_hu = detail::quantile(fluid, 0.5);
  m.fluid_hu_p90 = detail::quantile(fluid, 0.9);
  m.pool_depth_mm = detail::quantile(depths, 0.5);
  m.pool_depth_mm_max = depths.empty() ? std::numeric_limits<double>::quiet_NaN() : *std::max_element(depths.begin(), depths.end());
  if (m.levels.empty()) m.note = "no fluid level found (no wide, flat air-over-fluid edge along gravity)";
  return area_sum;
}

}  // namespace detail

/// Measures the tagging of a volume (any voxel type, HU through its rescale). With `gravity`,
/// walks along it; without, tries the six index-axis directions and keeps the one whose edges
/// form the most level area. `threads`: 0 all cores; the result does not depend on it.
template <class V>
TaggingMeasurement measure_tagging(const V& volume, std::optional<glm::dvec3> gravity = std::nullopt, unsigned threads = 0) {
  const auto view = const_view(volume);
  const Geometry& g = view.geometry();
  const glm::u64vec3 n = view.size();
  TaggingMeasurement m;

  detail::histogram_peaks(view, m);
  const double air = std::isfinite(m.air_hu) ? m.air_hu : -1000.0;
  const double tissue = std::isfinite(m.tissue_hu) ? m.tissue_hu : 40.0;

  detail::air_noise(view, air, m);

  // candidate directions: the index axes' world directions, both ways
  std::vector<glm::dvec3> directions;
  if (gravity) {
    const double l = glm::length(*gravity);
    if (!(l > 0) || !std::isfinite(l)) {
      m.note = "gravity is not a finite non-zero vector";
      return m;
    }
    directions.push_back(*gravity / l);
  } else {
    for (int a = 0; a < 3; ++a)
      for (double s : {1.0, -1.0}) directions.push_back(g.direction[a] * s);
  }

  const double air_edge = air + 0.25 * (tissue - air);  // below: air
  const double bright = tissue + 150.0;                 // above: tagged material
  struct Result {
    TaggingMeasurement m;
    double level_area = -1;
  };
  Result best;
  best.level_area = -2;  // the first direction tried is kept even when nothing fits it
  double runner_up = 0;  // the largest level area along the other directions
  for (const glm::dvec3& down : directions) {
    Result r;
    r.m = m;
    r.m.gravity = down;
    r.m.gravity_found = !gravity;
    // the index axis closest to gravity, walked in the direction of gravity
    int axis = 0;
    double best_cos = 0;
    for (int a = 0; a < 3; ++a)
      if (std::abs(glm::dot(g.direction[a], down)) > std::abs(best_cos)) best_cos = glm::dot(g.direction[a], down), axis = a;
    if (std::abs(best_cos) < std::cos(25.0 * 3.14159265358979 / 180.0)) {
      r.m.note = "gravity lies more than 25 degrees from every index axis; no edges measured";
      if (r.level_area > best.level_area) best = r;
      continue;
    }
    r.m.axis = axis;
    detail::ColumnFrame cf;
    cf.axis = axis, cf.ua = (axis + 1) % 3, cf.va = (axis + 2) % 3;
    cf.forward = best_cos > 0, cf.na = n[axis], cf.down = down;
    const detail::EdgeScan scan = detail::edges_along(view, cf, air_edge, bright, tissue, threads);
    const std::uint64_t nu = n[cf.ua], nv = n[cf.va];
    // pools: candidates of neighbouring columns at nearly the same height
    const auto groups = detail::pools(scan.cands, nu, nv, 1.5 * g.spacing[axis]);
    const double area_sum = detail::measure_levels(scan, groups, g, cf, r.m);
    r.level_area = area_sum;
    r.m.level_area_mm2 = area_sum;
    if (r.level_area > best.level_area) {
      runner_up = std::max(runner_up, best.level_area);
      best = std::move(r);
    } else {
      runner_up = std::max(runner_up, r.level_area);
    }
  }
  if (!gravity) best.m.runner_up_level_area_mm2 = std::max(runner_up, 0.0);
  return best.m;
}

/// Gravity as the fluid levels show it, and how sure that is.
struct FluidGravity {
  std::optional<glm::dvec3> gravity;  ///< world unit vector (an index-axis direction); empty when not decisive
  double level_area_mm2 = 0;          ///< the levels' area along it
  double runner_up_level_area_mm2 = 0;  ///< along the best other index-axis direction
  std::string reason;                 ///< why it is (or is not) decisive, for messages
};

/// The measurement is decisive when the levels along the found direction cover at least
/// `min_area_mm2` and at least `min_ratio` times the level area along any other index-axis
/// direction (tagged stool tops and coatings give small, scattered "levels" along every
/// direction; real pools give wide, flat planes along one).
inline FluidGravity fluid_gravity(const TaggingMeasurement& m, double min_area_mm2 = 150.0, double min_ratio = 3.0) {
  FluidGravity f;
  f.level_area_mm2 = m.level_area_mm2, f.runner_up_level_area_mm2 = m.runner_up_level_area_mm2;
  auto number = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", v);
    return std::string(b);
  };
  const std::string areas = number(m.level_area_mm2) + " mm^2 of fluid levels, " + number(m.runner_up_level_area_mm2) +
                            " mm^2 along any other axis direction";
  if (!m.gravity_found || !m.has_levels()) {
    f.reason = "no fluid level found";
  } else if (m.level_area_mm2 < min_area_mm2) {
    f.reason = areas + ": too little level area (needs " + number(min_area_mm2) + " mm^2)";
  } else if (m.level_area_mm2 < min_ratio * m.runner_up_level_area_mm2) {
    f.reason = areas + ": not decisive (needs " + number(min_ratio) + " times any other)";
  } else {
    f.gravity = m.gravity;
    f.reason = areas;
  }
  return f;
}

/// The level height at a continuous index point of the measured volume (NaN where none).
inline float level_at_index(const TaggingMeasurement& m, const glm::dvec3& index) noexcept {
  if (m.brick_level_mm.empty()) return std::numeric_limits<float>::quiet_NaN();
  const glm::dvec3 b = glm::floor(index / double(m.brick));
  if (!(b.x >= 0 && b.y >= 0 && b.z >= 0 && b.x < double(m.brick_grid.x) && b.y < double(m.brick_grid.y) &&
        b.z < double(m.brick_grid.z)))
    return std::numeric_limits<float>::quiet_NaN();
  return m.brick_level_mm[std::uint64_t(b.x) + m.brick_grid.x * (std::uint64_t(b.y) + m.brick_grid.y * std::uint64_t(b.z))];
}

}  // namespace endocast
