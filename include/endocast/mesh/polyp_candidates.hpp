#pragma once
/// @file mesh/polyp_candidates.hpp
/// @brief Polyp candidates on the cleansed colon wall: caps found by shape, grown into regions,
/// measured and scored, one candidate per lesion.
///
/// Method (world mm throughout), on the wall mesh of `extract_wall` (the wall in air and the
/// reconstructed wall under tagged material, k1 >= k2 in 1/mm, positive where the wall bulges
/// into the lumen):
///  1. the principal curvatures are averaged over each vertex's ring `smoothing_rings` times
///     (the B-spline curvature of a noisy wall varies from vertex to vertex; a polyp's cap
///     spans many vertices); the colon's own bend around its centreline (`tube_share` / R)
///     is added to the smaller one, so that shape is measured against the tube the lesion
///     sits on; then Koenderink's shape index SI and the curvedness CV per vertex;
///  2. seeds: vertices of a cap, SI >= `seed_shape_index`, with a curvedness of a lesion
///     between `min_diameter_mm` and `max_diameter_mm` (CV from 1 / max, half a sphere's of
///     that diameter for flat lesions, to 4 / min, twice a sphere's: a small lesion's blurred
///     cap bends more sharply than its mean);
///  3. regions: each seed grows over the mesh through vertices that bulge (SI >=
///     `grow_shape_index`, above a fold's ridge), no farther than half of `max_diameter_mm`
///     from the seed it grew from; seeds reached by one region are one candidate. Each region
///     then grows on down the lesion's flanks to where the wall turns concave around it (SI >=
///     `rim_shape_index`; `fluid_rim_shape_index` on the wall under fluid), no farther from the
///     cap's centre than 1.5 times the cap's reach and a millimetre (a lesion on a fold does not
///     run on along the fold's crest);
///  4. measured: the centre (the area-weighted mean of the region), the largest diameter (the
///     largest distance between two of its vertices seen along its mean normal, over the part
///     of the region that bends concave by no more than `rim_concavity` (`fluid_rim_concavity`
///     under fluid): where a lesion on a fold meets the crest the wall is a saddle of positive
///     shape index), the height (of the region's vertices above the plane through its
///     boundary, along its mean normal), the
///     area, the mean shape index and curvedness, the HU inside (the volume sampled
///     `interior_depth_mm` behind each vertex, median: tagged stool is bright, a polyp is
///     tissue), whether it lies under fluid (most of its vertices on the reconstructed wall)
///     or at the fluid line (some on either, or measured across the line's band), and the arc
///     length of the nearest centreline point. A lesion the fluid line cuts stops short of the
///     line, where the wall's curvature is the junction's (`fluid_line_band_mm`): once scored
///     on what is seen, its largest diameter and width are measured on, from the part they are
///     measured on straight across that band, where that walk reaches the line;
///  5. scored in [0, 1]: the product of how cap-like (mean SI from `grow_shape_index` to 0.8),
///     how large (diameter from half to one and a half `min_diameter_mm`), how raised (height
///     against a tenth of the diameter), how round (the width against half the diameter: folds
///     are long ridges), how much it bends (mean curvedness from `bulge_curvedness` to
///     `lesion_curvedness`) and how solid it is inside (HU from `hollow_interior_hu`: the rectal
///     catheter, a thin wall with gas behind, to `solid_interior_hu`); zero where the inside is
///     brighter than `tagged_interior_hu` (tagged stool). A candidate narrower than
///     `min_diameter_mm` that stands up like a head (`head_height_share`) is scored on neither
///     its size nor the HU inside (the blur shrinks it and lowers its inside). Sorted by score;
///     `threshold` leaves out the rest unless `all`.
///  6. merged: a region whose footprint (its centre within half the sum of the two diameters)
///     overlaps a better-scored one's is part of that lesion: the wall in air and the wall
///     under fluid are separate sheets, so a lesion on the fluid line is found on both; its
///     centre (area-weighted) and largest diameter are then measured over both regions, its
///     score stays the better one's (the diameters here are those measured across the fluid
///     line's band, so a cut lesion's footprint is its whole one);
///  7. the ileocaecal valve: in a whole colon, the best-scored candidate of 1 cm or more (as
///     measured in step 4) on the caecum's medial wall near the centreline's caecal end is
///     taken for the valve, scored 0 and left out unless `all` (see
///     `PolypCandidateParams::valve_reach_mm`).
/// Degenerate cases: an empty mesh or one without a cap gives no candidates; vertices with
/// NaN curvature are never seeds; a candidate without a boundary ring (a closed region) is
/// measured on all its vertices. A centreline with no points leaves `arc_mm` NaN. A mesh
/// without `reconstructed`, or without both sheets, has no fluid line: lesions measured as seen.
/// Error: measured on the phantom presets by `endocast report polyps`.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../analysis/centreline.hpp"
#include "../detail/json_writer.hpp"
#include "../detail/parallel.hpp"
#include "../error.hpp"
#include "../io/detail/vtk_xml.hpp"
#include "../sampling/curvature.hpp"
#include "../sampling/trilinear.hpp"
#include "../volume.hpp"
#include "surface_extraction.hpp"

namespace endocast {

/// Knobs of `find_polyp_candidates` (lengths mm, HU).
struct PolypCandidateParams {
  double min_diameter_mm = 3.0;    ///< smallest lesion looked for
  double max_diameter_mm = 30.0;   ///< largest
  double seed_shape_index = 0.7;   ///< a cap (below a dome's 0.9: the tube's bend is only partly taken out)
  double grow_shape_index = 0.55;  ///< the cap: what still bulges (a dome's flank; a fold's ridge is 0.5)
  double rim_shape_index = -0.08;  ///< the lesion's extent: down to where the wall turns concave (just past zero: docs/polyps.md)
  /// The largest diameter is measured on the extent up to where the wall bends concave by more
  /// than this (1/mm, the smaller principal curvature against the tube): where a lesion on a
  /// fold meets the fold's crest the wall is a saddle whose bend across the crest outweighs the
  /// concave one along it, so its shape index stays positive and the crest would otherwise be
  /// measured as the lesion's base. Infinite: the whole extent.
  double rim_concavity = 0.2;
  /// `rim_shape_index` and `rim_concavity` on the wall under fluid (the reconstructed wall),
  /// looser: measured with the air's, the phantom's polyps of 7-11.6 mm under fluid came out
  /// 0.5-1.9 mm short (the same 10 mm polyp 1.9 mm short under `colon`'s fluid, 0.5 mm in air
  /// in `colon-prone`); with these, -0.6 to +0.8 mm (docs/polyps.md).
  double fluid_rim_shape_index = -0.15;
  /// 1/mm; a dome on a fold's crest under fluid is still measured without the fold. Infinite:
  /// the whole extent under fluid.
  double fluid_rim_concavity = 0.3;
  int smoothing_rings = 2;
  /// The fluid line: the boundary vertices of one sheet of the wall (in air, under fluid) that
  /// have one of the other sheet within this distance (mm; the air-fluid layer between the
  /// sheets is not wall). 0 (or a band of 0): no fluid line, lesions measured as seen.
  double fluid_line_gap_mm = 3.5;
  /// Within this distance (mm) of the fluid line the wall's curvature is the junction's
  /// (concave on both sheets), so a lesion the line cuts stops short of it: from the part its
  /// largest diameter is measured on (step 4) a walk goes into this band and straight across
  /// it (after its first step, each step nearer the line by 0.9 of its length); where the
  /// walk reaches the line, the diameter and width are measured over the part and the walk,
  /// and the candidate is `at_fluid_line`. Its score stays that of what is seen.
  double fluid_line_band_mm = 2.5;
  double interior_depth_mm = 1.5;
  double tagged_interior_hu = 150.0;  ///< brighter inside: tagged stool, not a polyp (tissue is 0-100 HU)
  /// The HU inside scores from 0 at `hollow_interior_hu` or darker (the rectal catheter, gas
  /// behind a thin wall) to 1 at `solid_interior_hu` or brighter (a fold's thin body reads
  /// partial volume with the air on its far side; a polyp's inside is tissue).
  double hollow_interior_hu = -200.0;
  double solid_interior_hu = -100.0;
  /// The curvedness of the cap scores from 0 at the first to 1 at the second (1/mm): a lesion
  /// bends; the broad bulges of the wall between folds barely do.
  double bulge_curvedness = 0.04, lesion_curvedness = 0.09;
  /// A lesion near the scan's resolution: a candidate narrower than `min_diameter_mm` that
  /// stands up like a head (its height at least this share of its diameter) is one the point
  /// spread shrinks: the phantom's 3-3.6 mm pedunculated heads read -313 to -491 HU inside and
  /// their iso-surfaces are caps 1.4-2.3 mm across (docs/polyps.md), so the size and the HU
  /// inside say what the blur leaves, not what the lesion is: neither is scored (the
  /// tagged-stool test still is). The wall's noise caps of that size are flat (height under a
  /// twentieth of the diameter). The diameter here is the one seen (before a cut lesion is
  /// measured across the fluid line), and at least 0.4 of `min_diameter_mm` (the phantom's
  /// heads are 1.4 mm or more): smaller blips are no lesion. 0: every candidate scored on size
  /// and inside.
  double head_height_share = 0.3;
  /// Shape against the colon's own curvature: the wall of a tube of radius R bends by -1/R
  /// around it, which lowers a dome's shape index and turns a flat lesion's top into a ridge.
  /// `tube_share` / max(R, `tube_min_radius_mm`) is added to each vertex's smaller principal
  /// curvature, R its distance to the nearest centreline point (no centreline, or 0: none).
  /// Less than the whole 1/R and R at least 16 mm because the lumen is not round: folds and
  /// lesions stand nearer the centreline than the wall they rise from.
  double tube_share = 0.75;
  double tube_min_radius_mm = 16.0;
  /// The ileocaecal valve, whose lips are tissue bulges 1-2 cm wide (as a polyp's; a common
  /// false positive of CAD): where the centreline is one segment that ends in the caecum
  /// (`Centreline::end_name`: a chained path of 700 mm or more in a patient frame), the
  /// best-scored candidate (score > 0) of at least `valve_min_diameter_mm` within
  /// `valve_reach_mm` of that end (the arc length) that lies on the caecum's medial wall (its
  /// normal, into the lumen, towards the patient's right: LPS x < -0.5) is taken for the valve:
  /// `ileocaecal_valve`, score 0, listed only with `all`. A centreline without a caecum (a crop)
  /// or in more than one segment (cores left unchained: the caecal end is not sure) has no
  /// valve. 0 for `valve_reach_mm`: none looked for.
  double valve_reach_mm = 90.0;
  double valve_min_diameter_mm = 10.0;
  double threshold = 0.3;          ///< default score threshold
  bool all = false;                ///< keep every candidate, whatever its score
  unsigned threads = 0;            ///< for the distances to the centreline; 0: all cores
};

/// The factors of a candidate's score (method step 5), each in [0, 1]; the score is their
/// product (0 where the inside reads as tagged stool). The smallest one says what kept a
/// candidate below the threshold.
struct PolypScoreTerms {
  double cap = 0;     ///< mean shape index from `grow_shape_index` to 0.8
  double size = 0;    ///< largest diameter from half to one and a half `min_diameter_mm` (1 for a small head)
  double raised = 0;  ///< height against a tenth of the diameter
  double round = 0;   ///< width against half the diameter
  double bends = 0;   ///< mean curvedness from `bulge_curvedness` to `lesion_curvedness`
  double solid = 0;   ///< HU inside from `hollow_interior_hu` to `solid_interior_hu` (1 for a small head)
  bool tagged = false;  ///< inside brighter than `tagged_interior_hu`: the score is 0
  /// The name of the smallest factor ("tagged" when the inside is tagged stool).
  [[nodiscard]] const char* limiting() const noexcept { return tagged ? "tagged" : smallest().second; }
  /// The smallest factor's value (0 when tagged).
  [[nodiscard]] double least() const noexcept { return tagged ? 0.0 : smallest().first; }

private:
  [[nodiscard]] std::pair<double, const char*> smallest() const noexcept {
    const std::pair<double, const char*> factors[] = {{cap, "cap"},     {size, "size"},   {raised, "raised"},
                                                      {round, "round"}, {bends, "bends"}, {solid, "solid"}};
    std::pair<double, const char*> low = factors[0];
    for (const auto& f : factors)
      if (f.first < low.first) low = f;
    return low;
  }
};

/// One candidate (world LPS mm).
struct PolypCandidate {
  glm::dvec3 centre_mm{0.0};
  glm::dvec3 normal{0.0};          ///< unit, mean normal of the region, into the lumen
  double diameter_mm = 0;          ///< largest diameter, seen along `normal`
  std::array<glm::dvec3, 2> diameter_ends_mm{};  ///< the two vertices it spans
  double width_mm = 0;             ///< its extent across that diameter
  double height_mm = 0;
  double area_mm2 = 0;
  double shape_index = 0;          ///< mean over the region
  double curvedness = 0;           ///< mean over the region, 1/mm
  double interior_hu = 0;          ///< median HU `interior_depth_mm` inside
  double score = 0;
  PolypScoreTerms terms;           ///< the score's factors (step 5)
  bool under_fluid = false;        ///< most of it on the reconstructed wall
  bool at_fluid_line = false;      ///< on both walls, or measured across the fluid line's band to the line
  /// A head narrower than `min_diameter_mm` scored without its size and inside HU
  /// (`PolypCandidateParams::head_height_share`): its diameter is what the blur leaves of it,
  /// smaller than the lesion's.
  bool near_resolution = false;
  double arc_mm = std::numeric_limits<double>::quiet_NaN();  ///< of the nearest centreline point (first segment's frame: its own start)
  int segment = -1;                ///< centreline segment of that point
  std::size_t vertices = 0;
  bool ileocaecal_valve = false;   ///< taken for the ileocaecal valve (score 0, listed only with `all`; see PolypCandidateParams)
};

namespace detail {

// vertex -> neighbours (compressed rows) from the triangles
struct MeshRings {
  std::vector<std::uint32_t> start, next;
  explicit MeshRings(const WallMesh& m) {
    const std::size_t n = m.positions.size();
    std::vector<std::uint32_t> count(n + 1, 0);
    for (const auto& t : m.triangles)
      for (int c = 0; c < 3; ++c) count[t[c]] += 2;
    start.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) start[i + 1] = start[i] + count[i];
    next.assign(start[n], 0);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& t : m.triangles)
      for (int c = 0; c < 3; ++c) {
        next[fill[t[c]]++] = t[(c + 1) % 3];
        next[fill[t[c]]++] = t[(c + 2) % 3];
      }
    // each edge is listed from both of its triangles: keep one
    for (std::size_t i = 0; i < n; ++i) {
      auto b = next.begin() + start[i], e = next.begin() + start[i + 1];
      std::sort(b, e);
      const auto u = std::unique(b, e);
      std::fill(u, e, std::numeric_limits<std::uint32_t>::max());
    }
  }
  template <class F>
  void each(std::uint32_t v, F&& f) const {
    for (std::uint32_t k = start[v]; k < start[v + 1]; ++k)
      if (next[k] != std::numeric_limits<std::uint32_t>::max()) f(next[k]);
  }
};

// points hashed into cells of `cell` mm; `near` visits those of the 27 cells around q
struct PointGrid {
  double cell;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells;
  static std::int64_t key(const glm::ivec3& c) {
    return (std::int64_t(c.x) * 73856093) ^ (std::int64_t(c.y) * 19349663) ^ (std::int64_t(c.z) * 83492791);
  }
  [[nodiscard]] glm::ivec3 of(const glm::vec3& q) const { return glm::ivec3(glm::floor(glm::dvec3(q) / cell)); }
  static bool finite(const glm::vec3& q) { return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z); }
  void add(const glm::vec3& q, std::uint32_t v) {
    if (finite(q)) cells[key(of(q))].push_back(v);
  }
  template <class F>
  void near(const glm::vec3& q, F&& f) const {
    if (!finite(q)) return;
    const glm::ivec3 c = of(q);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = cells.find(key(c + glm::ivec3(dx, dy, dz)));
          if (it != cells.end())
            for (std::uint32_t u : it->second) f(u);
        }
  }
};

// Per vertex, `share` / max(R, `min_radius_mm`) in 1/mm, R the distance to the nearest point of
// `line` (0 where no point lies within 48 mm, or without a centreline).
inline std::vector<float> tube_curvature(const WallMesh& mesh, const Centreline& line, double share, double min_radius_mm,
                                         unsigned threads) {
  std::vector<float> tube(mesh.positions.size(), 0.0f);
  const std::vector<glm::dvec3> pts = line.points();
  if (pts.empty()) return tube;
  constexpr double cell = 8.0;
  constexpr int rings = 6;
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  for (const glm::dvec3& q : pts) lo = glm::min(lo, q);
  auto key = [&](const glm::dvec3& q) { return PointGrid::key(glm::ivec3(glm::floor((q - lo) / cell))); };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  for (std::uint32_t i = 0; i < pts.size(); ++i) grid[key(pts[i])].push_back(i);
  parallel_for(tube.size(), threads, [&](std::uint64_t v) {
    const glm::dvec3 p(mesh.positions[v]);
    double best = std::numeric_limits<double>::infinity();
    // ring r of cells lies at least (r - 1) cells away: stop once the nearest found is nearer
    for (int r = 0; r < rings && !(best < (r - 1) * cell * (r - 1) * cell); ++r)
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
            const auto it = grid.find(key(p + glm::dvec3(dx, dy, dz) * cell));
            if (it == grid.end()) continue;
            for (const std::uint32_t i : it->second) {
              const glm::dvec3 d = pts[i] - p;
              best = std::min(best, glm::dot(d, d));
            }
          }
    if (std::isfinite(best)) tube[v] = float(share / std::max(min_radius_mm, std::sqrt(best)));
  });
  return tube;
}

// The fluid line on the wall mesh. The wall in air and the wall under fluid end with boundary
// edges a few millimetres apart (the air-fluid layer between them is not wall), and within a
// couple of millimetres of those edges the wall's curvature is the junction's as much as the
// wall's (concave on both sheets), so a lesion's region stops short of the line on either side.
// `on_line`: boundary vertices of one sheet with a boundary vertex of the other within `gap_mm`
// (the scan's faces, with no other sheet near, are not the fluid line); `band`: the distance to
// the nearest of them within `band_mm`, infinite farther.
struct FluidLine {
  std::vector<std::uint8_t> on_line;
  std::vector<float> band;
  bool any = false;
  [[nodiscard]] bool in_band(std::uint32_t v) const { return band[v] < std::numeric_limits<float>::infinity(); }

  FluidLine(const WallMesh& mesh, double gap_mm, double band_mm, unsigned threads)
      : on_line(mesh.positions.size(), 0), band(mesh.positions.size(), std::numeric_limits<float>::infinity()) {
    if (!(gap_mm > 0) || !(band_mm > 0) || mesh.reconstructed.size() != mesh.positions.size()) return;
    const auto under = std::count(mesh.reconstructed.begin(), mesh.reconstructed.end(), std::uint8_t(1));
    if (under == 0 || std::size_t(under) == mesh.reconstructed.size()) return;  // one sheet only
    std::vector<std::array<std::uint32_t, 2>> edges;
    edges.reserve(3 * mesh.triangles.size());
    for (const auto& t : mesh.triangles)
      for (int c = 0; c < 3; ++c) edges.push_back({std::min(t[c], t[(c + 1) % 3]), std::max(t[c], t[(c + 1) % 3])});
    std::sort(edges.begin(), edges.end());
    std::vector<std::uint32_t> boundary;
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i + 1;
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      if (j - i == 1) boundary.push_back(edges[i][0]), boundary.push_back(edges[i][1]);
      i = j;
    }
    std::sort(boundary.begin(), boundary.end());
    boundary.erase(std::unique(boundary.begin(), boundary.end()), boundary.end());
    PointGrid ends{gap_mm, {}};
    for (std::uint32_t v : boundary) ends.add(mesh.positions[v], v);
    PointGrid line{band_mm, {}};
    const double gap2 = gap_mm * gap_mm;
    for (std::uint32_t v : boundary) {
      ends.near(mesh.positions[v], [&](std::uint32_t u) {
        const glm::vec3 d = mesh.positions[u] - mesh.positions[v];
        if (!on_line[v] && mesh.reconstructed[u] != mesh.reconstructed[v] && double(glm::dot(d, d)) <= gap2) on_line[v] = 1;
      });
      if (on_line[v]) line.add(mesh.positions[v], v), any = true;
    }
    if (!any) return;
    parallel_for(band.size(), threads, [&](std::uint64_t v) {
      line.near(mesh.positions[v], [&](std::uint32_t u) {
        const double l = double(glm::length(mesh.positions[u] - mesh.positions[v]));
        if (l <= band_mm) band[v] = std::min(band[v], float(l));
      });
    });
  }

  // The part of a lesion in the band: from the region `m` into the band (a free first step) and
  // straight across it to the line, each further step nearer the line by `slope` of its length
  // (so that the walk does not run along the line); the vertices walked, and whether the walk,
  // or `m`, reached the line. `stamp[v] == id` marks `m` and what was walked (`id` new per call).
  [[nodiscard]] std::pair<std::vector<std::uint32_t>, bool> to_the_line(const WallMesh& mesh, const MeshRings& rings,
                                                                        const std::vector<std::uint32_t>& m,
                                                                        std::vector<std::int32_t>& stamp, std::int32_t id) const {
    constexpr double slope = 0.9;  // within about 25 degrees of straight across
    std::vector<std::uint32_t> walked;
    bool reached = false;
    if (!any) return {walked, reached};
    for (std::uint32_t v : m) stamp[v] = id;
    std::vector<std::uint32_t> stack;
    auto visit = [&](std::uint32_t u) {
      if (stamp[u] == id) return;
      stamp[u] = id;
      walked.push_back(u), stack.push_back(u);
    };
    for (std::uint32_t v : m) {
      if (in_band(v)) stack.push_back(v);
      else rings.each(v, [&](std::uint32_t u) {
          if (in_band(u)) visit(u);
        });
    }
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      reached = reached || on_line[v];
      rings.each(v, [&](std::uint32_t u) {
        if (in_band(u) && double(band[v]) - double(band[u]) >= slope * double(glm::length(mesh.positions[u] - mesh.positions[v])))
          visit(u);
      });
    }
    return {walked, reached};
  }
};

inline double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace detail

namespace detail {
// The largest diameter: the farthest pair of the vertices seen along the candidate's normal (a
// sessile lesion's base, a pedunculated one's head); the width: their extent across it. Needs
// `c.centre_mm` and `c.normal`; O(m^2) in the m vertices.
inline void measure_diameter(const WallMesh& mesh, const std::vector<std::uint32_t>& m, PolypCandidate& c) {
  auto flat = [&](std::uint32_t v) {
    const glm::dvec3 q = glm::dvec3(mesh.positions[v]) - c.centre_mm;
    return q - c.normal * glm::dot(q, c.normal);
  };
  double best = -1;
  glm::dvec3 along(0.0);
  for (std::size_t i = 0; i < m.size(); ++i) {
    const glm::dvec3 a = flat(m[i]);
    for (std::size_t j = i + 1; j < m.size(); ++j) {
      const glm::dvec3 d = a - flat(m[j]);
      const double l = glm::dot(d, d);
      if (l > best) best = l, along = d, c.diameter_ends_mm = {glm::dvec3(mesh.positions[m[i]]), glm::dvec3(mesh.positions[m[j]])};
    }
  }
  if (best < 0 && !m.empty()) c.diameter_ends_mm = {glm::dvec3(mesh.positions[m.front()]), glm::dvec3(mesh.positions[m.front()])};
  c.diameter_mm = std::sqrt(std::max(0.0, best));
  glm::dvec3 across = glm::cross(c.normal, along);
  if (glm::length(across) > 0) across = glm::normalize(across);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::uint32_t v : m) {
    const double w = glm::dot(flat(v), across);
    lo = std::min(lo, w), hi = std::max(hi, w);
  }
  c.width_mm = hi > lo ? hi - lo : 0.0;
}
}  // namespace detail

namespace detail {
// The candidate taken for the ileocaecal valve (see PolypCandidateParams::valve_reach_mm), -1: none.
inline std::ptrdiff_t find_ileocaecal_valve(const std::vector<PolypCandidate>& candidates, const Centreline& line,
                                            const PolypCandidateParams& params) {
  if (!(params.valve_reach_mm > 0) || line.end_name != "caecum" || line.segments.size() != 1) return -1;
  const auto& pts = line.segments.front().points_mm;
  double length = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) length += glm::length(pts[i] - pts[i - 1]);
  constexpr double medial_wall_normal_x = -0.5;
  std::ptrdiff_t best = -1;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const PolypCandidate& c = candidates[k];
    if (c.segment != 0 || !(c.arc_mm >= length - params.valve_reach_mm) || c.diameter_mm < params.valve_min_diameter_mm ||
        !(c.normal.x < medial_wall_normal_x) || !(c.score > 0))
      continue;
    // the list is sorted by score: the first that qualifies is the best-scored
    best = std::ptrdiff_t(k);
    break;
  }
  return best;
}
}  // namespace detail

/// Polyp candidates on `mesh` (see the file comment); `volume` is the scan the mesh was
/// extracted from (for the HU inside), `line` its centreline (for the arc length; may be empty).
/// Throws `Error` ("polyp candidates: ...") for parameters out of range.
template <class V>
std::vector<PolypCandidate> find_polyp_candidates(const WallMesh& mesh, const V& volume, const Centreline& line,
                                                  const PolypCandidateParams& params = {}) {
  const auto vol = const_view(volume);
  using T = typename decltype(vol)::value_type;
  if (!(params.min_diameter_mm > 0 && params.max_diameter_mm > params.min_diameter_mm && params.max_diameter_mm <= 200))
    throw Error("polyp candidates", "the diameters must satisfy 0 < min < max <= 200 mm");
  if (!(params.seed_shape_index <= 1 && params.grow_shape_index < params.seed_shape_index && params.grow_shape_index >= -1))
    throw Error("polyp candidates", "the shape indices must satisfy -1 <= grow < seed <= 1");
  if (!(params.valve_reach_mm >= 0 && params.valve_min_diameter_mm >= 0))
    throw Error("polyp candidates", "the valve's reach and diameter must be >= 0 mm");
  auto off_or_within = [](double mm) { return mm == 0 || (mm >= 0.01 && mm <= 20); };
  if (!off_or_within(params.fluid_line_gap_mm) || !off_or_within(params.fluid_line_band_mm))
    throw Error("polyp candidates", "the fluid line's gap and band must be 0 (off) or 0.01..20 mm");
  if (!(params.rim_concavity >= 0 && params.fluid_rim_concavity >= 0)) throw Error("polyp candidates", "the rim concavity must be >= 0 (1/mm)");
  if (!(params.rim_shape_index >= -1 && params.rim_shape_index < params.grow_shape_index && params.fluid_rim_shape_index >= -1 &&
        params.fluid_rim_shape_index < params.grow_shape_index))
    throw Error("polyp candidates", "the rim shape indices must satisfy -1 <= rim < grow");
  if (params.smoothing_rings < 0 || params.smoothing_rings > 16) throw Error("polyp candidates", "smoothing rings must be 0..16");
  if (!(params.interior_depth_mm >= 0 && params.interior_depth_mm <= 20)) throw Error("polyp candidates", "the interior depth must be 0..20 mm");
  if (!(params.hollow_interior_hu < params.solid_interior_hu && params.solid_interior_hu < params.tagged_interior_hu))
    throw Error("polyp candidates", "the interior HU must satisfy hollow < solid < tagged");
  if (!(params.bulge_curvedness >= 0 && params.bulge_curvedness < params.lesion_curvedness))
    throw Error("polyp candidates", "the curvedness must satisfy 0 <= bulge < lesion");
  if (!(params.head_height_share >= 0 && params.head_height_share <= 10))
    throw Error("polyp candidates", "the head's height share must be 0 (off) to 10");
  if (!(params.tube_share >= 0 && params.tube_share <= 2 && params.tube_min_radius_mm > 0))
    throw Error("polyp candidates", "the tube share must be 0..2 and its least radius positive");
  const std::size_t n = mesh.positions.size();
  std::vector<PolypCandidate> out;
  if (n == 0 || mesh.k1.size() != n || mesh.k2.size() != n) return out;
  const detail::MeshRings rings(mesh);
  const detail::FluidLine fluid_line(mesh, params.fluid_line_gap_mm, params.fluid_line_band_mm, params.threads);

  // 1. curvatures averaged over rings, then shape index and curvedness
  std::vector<float> k1(mesh.k1), k2(mesh.k2);
  for (int r = 0; r < params.smoothing_rings; ++r) {
    std::vector<float> a(n), b(n);
    for (std::uint32_t v = 0; v < n; ++v) {
      double s1 = 0, s2 = 0;
      int c = 0;
      auto add = [&](std::uint32_t u) {
        if (std::isfinite(k1[u]) && std::isfinite(k2[u])) s1 += k1[u], s2 += k2[u], ++c;
      };
      add(v);
      rings.each(v, add);
      a[v] = c ? float(s1 / c) : std::numeric_limits<float>::quiet_NaN();
      b[v] = c ? float(s2 / c) : std::numeric_limits<float>::quiet_NaN();
    }
    k1.swap(a), k2.swap(b);
  }
  const std::vector<float> tube = params.tube_share > 0 ? detail::tube_curvature(mesh, line, params.tube_share, params.tube_min_radius_mm, params.threads)
                                                        : std::vector<float>(n, 0.0f);
  std::vector<float> si(n), cv(n), kmin(n);
  for (std::size_t v = 0; v < n; ++v) {
    Curvature<float> c;
    c.k1 = std::max(k1[v], k2[v]), c.k2 = std::min(k1[v], k2[v]) + tube[v];
    if (c.k2 > c.k1) std::swap(c.k1, c.k2);
    const bool finite = std::isfinite(c.k1) && std::isfinite(c.k2);
    si[v] = finite ? c.shape_index() : std::numeric_limits<float>::quiet_NaN();
    cv[v] = finite ? c.curvedness() : std::numeric_limits<float>::quiet_NaN();
    kmin[v] = finite ? c.k2 : std::numeric_limits<float>::quiet_NaN();
  }

  // 2. seeds, strongest cap first; 3. regions grown from them
  const double cv_lo = 1.0 / params.max_diameter_mm, cv_hi = 4.0 / params.min_diameter_mm;
  constexpr double smallest_head_share = 0.4;  // of min_diameter_mm: a head narrower is a blip (head_height_share)
  std::vector<std::uint32_t> seeds;
  for (std::uint32_t v = 0; v < n; ++v)
    if (si[v] >= params.seed_shape_index && cv[v] >= cv_lo && cv[v] <= cv_hi) seeds.push_back(v);
  std::sort(seeds.begin(), seeds.end(), [&](std::uint32_t a, std::uint32_t b) { return cv[a] > cv[b] || (cv[a] == cv[b] && a < b); });
  std::vector<std::int32_t> region(n, -1);
  const double reach2 = 0.25 * params.max_diameter_mm * params.max_diameter_mm;
  std::vector<std::vector<std::uint32_t>> members;
  for (std::uint32_t s : seeds) {
    if (region[s] >= 0) continue;
    const auto id = std::int32_t(members.size());
    members.emplace_back();
    std::vector<std::uint32_t> stack{s};
    region[s] = id;
    const glm::vec3 origin = mesh.positions[s];
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      members.back().push_back(v);
      rings.each(v, [&](std::uint32_t u) {
        if (region[u] >= 0 || !(si[u] >= params.grow_shape_index)) return;
        const glm::vec3 d = mesh.positions[u] - origin;
        if (double(glm::dot(d, d)) > reach2) return;
        region[u] = id;
        stack.push_back(u);
      });
    }
  }

  // the lesion's extent: each region grown on through what is not concave (SI >= `rim_shape_index`),
  // down its flanks to the base, where the wall turns concave around it; and what the largest
  // diameter is measured on, grown alike from the same caps but stopping where the wall bends
  // concave by more than `rim_concavity` along any direction (a lesion on a fold meets the
  // fold's crest in a saddle whose shape index stays positive). The two growths compete between
  // regions on their own, so near another region the second may differ slightly from a part of
  // the first.
  std::vector<std::vector<std::uint32_t>> extent(members.size()), spanned(members.size());
  std::vector<std::int32_t> core_of;  // the cap region of each vertex (-1: none)
  std::vector<std::uint8_t> cut_by_fluid_line(members.size(), 0);
  std::vector<std::vector<std::uint32_t>> measured;  // what the largest diameter is measured on
  {
    // no farther from the cap's centre than half as far again as the cap reaches (and a
    // millimetre), so that a lesion on a fold does not run on along the fold's crest
    std::vector<glm::dvec3> origin(members.size());
    std::vector<double> reach_of(members.size());
    for (std::size_t id = 0; id < members.size(); ++id) {
      glm::dvec3 sum(0.0);
      for (std::uint32_t v : members[id]) sum += glm::dvec3(mesh.positions[v]);
      origin[id] = sum / double(members[id].size());
      double r = 0;
      for (std::uint32_t v : members[id]) r = std::max(r, glm::length(glm::dvec3(mesh.positions[v]) - origin[id]));
      reach_of[id] = std::min(0.5 * params.max_diameter_mm, 1.5 * r + 1.0);
    }
    auto grow = [&](std::vector<std::vector<std::uint32_t>>& into, double concavity, double fluid_concavity) {
      std::vector<std::int32_t> owner(region);
      std::queue<std::uint32_t> front;
      for (std::size_t id = 0; id < members.size(); ++id)
        for (std::uint32_t v : members[id]) front.push(v), into[id].push_back(v);
      while (!front.empty()) {
        const std::uint32_t v = front.front();
        front.pop();
        const std::int32_t id = owner[v];
        rings.each(v, [&](std::uint32_t u) {
          if (owner[u] >= 0) return;
          const bool under_fluid = u < mesh.reconstructed.size() && mesh.reconstructed[u];
          if (!(si[u] >= (under_fluid ? params.fluid_rim_shape_index : params.rim_shape_index))) return;
          if (!(kmin[u] >= -(under_fluid ? fluid_concavity : concavity))) return;
          if (glm::length(glm::dvec3(mesh.positions[u]) - origin[std::size_t(id)]) > reach_of[std::size_t(id)]) return;
          owner[u] = id;
          into[std::size_t(id)].push_back(u);
          front.push(u);
        });
      }
      return owner;
    };
    constexpr double any_concavity = std::numeric_limits<double>::infinity();
    (void)grow(spanned, params.rim_concavity, params.fluid_rim_concavity);
    std::vector<std::int32_t> owner = grow(extent, any_concavity, any_concavity);
    // a lesion the fluid line cuts: scored on what is seen, measured across the line, over the
    // band on both sheets
    measured = spanned;
    std::vector<std::int32_t> stamp(fluid_line.any ? n : 0, -1);
    for (std::size_t id = 0; id < spanned.size() && fluid_line.any; ++id) {
      auto [walked, reached] = fluid_line.to_the_line(mesh, rings, spanned[id], stamp, std::int32_t(id));
      if (!reached) continue;
      measured[id].insert(measured[id].end(), walked.begin(), walked.end());
      cut_by_fluid_line[id] = 1;
    }
    core_of.swap(region);
    region.swap(owner);
  }

  // 4. measured, 5. scored
  const TrilinearSampler<T, double> sample(vol);
  const Geometry& g = vol.geometry();
  const Rescale rescale = vol.rescale();
  auto triangle_area = [&](const glm::uvec3& t) {
    return 0.5 * double(glm::length(glm::cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]])));
  };
  std::vector<double> vertex_area(n, 0.0);
  for (const auto& t : mesh.triangles) {
    const double a = triangle_area(t) / 3.0;
    for (int c = 0; c < 3; ++c) vertex_area[t[c]] += a;
  }
  std::vector<std::size_t> out_extent;  // per candidate, its region
  for (std::size_t id = 0; id < members.size(); ++id) {
    const auto& m = extent[id];
    PolypCandidate c;
    c.vertices = m.size();
    glm::dvec3 centre(0.0), normal(0.0);
    double area = 0, core_area = 0, si_sum = 0, cv_sum = 0;
    std::size_t fluid = 0;
    std::vector<std::uint32_t> ring;
    std::vector<double> inside;
    for (std::uint32_t v : m) {
      const double a = vertex_area[v];
      area += a, centre += glm::dvec3(mesh.positions[v]) * a, normal += glm::dvec3(mesh.normals[v]) * a;
      if (v < core_of.size() && core_of[v] == std::int32_t(id)) core_area += a, si_sum += a * double(si[v]), cv_sum += a * double(cv[v]);
      if (v < mesh.reconstructed.size() && mesh.reconstructed[v]) ++fluid;
      bool edge = false;
      rings.each(v, [&](std::uint32_t u) { edge = edge || region[u] != std::int32_t(id); });
      if (edge) ring.push_back(v);
      const glm::dvec3 behind = glm::dvec3(mesh.positions[v]) - glm::dvec3(mesh.normals[v]) * params.interior_depth_mm;
      const glm::dvec3 index = g.world_to_index(behind);
      if (index.x >= 0 && index.y >= 0 && index.z >= 0 && index.x <= double(g.size.x - 1) && index.y <= double(g.size.y - 1) &&
          index.z <= double(g.size.z - 1)) {
        const double hu = rescale.to_hu(sample.value(index));
        if (std::isfinite(hu)) inside.push_back(hu);
      }
    }
    if (!(area > 0)) continue;
    c.area_mm2 = area;
    c.centre_mm = centre / area;
    c.normal = glm::length(normal) > 0 ? glm::normalize(normal) : glm::dvec3(0.0);
    c.shape_index = core_area > 0 ? si_sum / core_area : 0.0, c.curvedness = core_area > 0 ? cv_sum / core_area : 0.0;
    c.under_fluid = 2 * fluid > m.size();
    c.at_fluid_line = (fluid > 0 && fluid < m.size()) || cut_by_fluid_line[id];
    c.interior_hu = detail::median_of(std::move(inside));
    detail::measure_diameter(mesh, spanned[id], c);
    // the height: above the plane through the region's boundary ring, along its normal
    const std::vector<std::uint32_t>& rim = ring.empty() ? m : ring;
    glm::dvec3 base(0.0);
    for (std::uint32_t v : rim) base += glm::dvec3(mesh.positions[v]);
    base /= double(rim.size());
    for (std::uint32_t v : m) c.height_mm = std::max(c.height_mm, glm::dot(glm::dvec3(mesh.positions[v]) - base, c.normal));
    // the nearest centreline point
    double near2 = std::numeric_limits<double>::infinity();
    for (std::size_t s = 0; s < line.segments.size(); ++s) {
      double arc = 0;
      const auto& pts = line.segments[s].points_mm;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        if (i > 0) arc += glm::length(pts[i] - pts[i - 1]);
        const glm::dvec3 d = pts[i] - c.centre_mm;
        const double l = glm::dot(d, d);
        if (l < near2) near2 = l, c.arc_mm = arc, c.segment = int(s);
      }
    }
    // the score
    auto ramp = [](double x, double lo_, double hi_) { return std::clamp((x - lo_) / (hi_ - lo_), 0.0, 1.0); };
    const double cap = ramp(c.shape_index, params.grow_shape_index, 0.8);
    const bool unresolved_head = params.head_height_share > 0 && c.diameter_mm < params.min_diameter_mm &&
                                 c.diameter_mm >= smallest_head_share * params.min_diameter_mm &&
                                 c.height_mm >= params.head_height_share * c.diameter_mm;
    PolypScoreTerms& t = c.terms;
    t.cap = cap;
    t.size = unresolved_head ? 1.0 : ramp(c.diameter_mm, 0.5 * params.min_diameter_mm, 1.5 * params.min_diameter_mm);
    t.raised = std::min(1.0, c.height_mm / std::max(1e-9, 0.1 * c.diameter_mm));
    t.round = c.diameter_mm > 0 ? std::min(1.0, 2.0 * c.width_mm / c.diameter_mm) : 0.0;
    t.bends = ramp(c.curvedness, params.bulge_curvedness, params.lesion_curvedness);
    t.solid = unresolved_head || !std::isfinite(c.interior_hu) ? 1.0 : ramp(c.interior_hu, params.hollow_interior_hu, params.solid_interior_hu);
    t.tagged = std::isfinite(c.interior_hu) && c.interior_hu > params.tagged_interior_hu;
    c.score = t.tagged ? 0.0 : t.cap * t.size * t.raised * t.round * t.bends * t.solid;
    c.near_resolution = unresolved_head;
    if (cut_by_fluid_line[id]) detail::measure_diameter(mesh, measured[id], c);
    out.push_back(c);
    out_extent.push_back(id);
  }
  std::vector<std::size_t> order(out.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return out[a].score > out[b].score || (out[a].score == out[b].score && (out[a].area_mm2 > out[b].area_mm2 || (out[a].area_mm2 == out[b].area_mm2 && a < b)));
  });
  // 6. one candidate per lesion: a region whose footprint overlaps a better one's is part of it
  // (the wall in air and the wall under fluid are separate sheets, so a lesion on the fluid
  // line is found as two regions, one on each: its centre and largest diameter are then
  // measured over both)
  std::vector<PolypCandidate> kept;
  std::vector<std::vector<std::uint32_t>> kept_extent;
  for (std::size_t o : order) {
    const PolypCandidate& c = out[o];
    std::size_t home = kept.size();
    for (std::size_t k = 0; k < kept.size() && home == kept.size(); ++k)
      if (glm::length(glm::dvec3(c.centre_mm - kept[k].centre_mm)) < 0.5 * (c.diameter_mm + kept[k].diameter_mm)) home = k;
    if (home == kept.size()) {
      kept.push_back(c);
      kept_extent.push_back(measured[out_extent[o]]);
      continue;
    }
    PolypCandidate& h = kept[home];
    const bool other_sheet = h.under_fluid != c.under_fluid;
    if (other_sheet || c.at_fluid_line) h.at_fluid_line = true;
    if (other_sheet) {
      h.centre_mm = (h.centre_mm * h.area_mm2 + c.centre_mm * c.area_mm2) / (h.area_mm2 + c.area_mm2);
      auto& e = kept_extent[home];
      e.insert(e.end(), measured[out_extent[o]].begin(), measured[out_extent[o]].end());
      detail::measure_diameter(mesh, e, h);
    }
    h.vertices += c.vertices, h.area_mm2 += c.area_mm2;
  }
  if (const std::ptrdiff_t valve = detail::find_ileocaecal_valve(kept, line, params); valve >= 0) {
    PolypCandidate c = kept[std::size_t(valve)];
    c.ileocaecal_valve = true, c.score = 0.0;
    kept.erase(kept.begin() + valve);
    const auto at = std::find_if(kept.begin(), kept.end(), [](const PolypCandidate& k) { return k.score <= 0.0; });
    kept.insert(at, c);
  }
  kept.erase(std::remove_if(kept.begin(), kept.end(), [&](const PolypCandidate& c) { return !params.all && (c.score < params.threshold || c.ileocaecal_valve); }),
             kept.end());
  return kept;
}

namespace detail {
/// One candidate's fields, into the JSON object `j` has open: the keys of polyp_candidates_json.
inline void write_polyp_candidate_fields(JsonWriter& j, const PolypCandidate& c) {
  j.field("centre_mm", c.centre_mm);
  j.field("diameter_mm", c.diameter_mm);
  j.field("height_mm", c.height_mm);
  j.field("score", c.score);
  j.field("under_fluid", c.under_fluid);
  j.field("at_fluid_line", c.at_fluid_line);
  j.field("arc_mm", c.arc_mm);
  j.field("segment", c.segment);
  j.field("normal", c.normal);
  j.field("width_mm", c.width_mm);
  j.field("area_mm2", c.area_mm2);
  j.field("shape_index", c.shape_index);
  j.field("curvedness_per_mm", c.curvedness);
  j.field("interior_hu", c.interior_hu);
  j.field("ileocaecal_valve", c.ileocaecal_valve);
  j.field("near_resolution", c.near_resolution);
  j.key("score_terms");
  j.object_begin();
  j.field("cap", c.terms.cap);
  j.field("size", c.terms.size);
  j.field("raised", c.terms.raised);
  j.field("round", c.terms.round);
  j.field("bends", c.terms.bends);
  j.field("solid", c.terms.solid);
  j.field("tagged", c.terms.tagged);
  j.field("limiting", std::string(c.terms.limiting()));
  j.object_end();
  j.key("diameter_ends_mm");
  j.array_begin();
  j.vector(c.diameter_ends_mm[0]);
  j.vector(c.diameter_ends_mm[1]);
  j.array_end();
}
}  // namespace detail

/// The candidates as JSON: {"frame": "LPS", "candidates": [{"centre_mm", "diameter_mm",
/// "height_mm", "score", "under_fluid", "arc_mm", ...}]}, in the order given (world mm).
inline std::string polyp_candidates_json(const std::vector<PolypCandidate>& candidates, double threshold) {
  detail::JsonWriter j;
  j.object_begin();
  j.field("frame", std::string("LPS"));
  j.field("threshold", threshold);
  j.objects("candidates", candidates, [&](const PolypCandidate& c) { detail::write_polyp_candidate_fields(j, c); });
  j.object_end();
  return j.str();
}

/// The candidates as VTK PolyData: each one's largest diameter as a line between its two ends,
/// with its score, diameter, height, under_fluid and ileocaecal_valve (0/1) per point (world mm).
inline std::string polyp_candidates_vtp(const std::vector<PolypCandidate>& candidates,
                                        detail::VtpEncoding encoding = detail::VtpEncoding::Binary) {
  std::vector<glm::dvec3> points;
  std::vector<std::vector<std::uint32_t>> lines;
  detail::VtpArray score{"score", "Float64", 1, {}}, diameter{"diameter_mm", "Float64", 1, {}},
      height{"height_mm", "Float64", 1, {}}, fluid{"under_fluid", "Int32", 1, {}}, valve{"ileocaecal_valve", "Int32", 1, {}};
  for (const PolypCandidate& c : candidates) {
    lines.push_back({std::uint32_t(points.size()), std::uint32_t(points.size() + 1)});
    for (const glm::dvec3& e : c.diameter_ends_mm) {
      points.push_back(e);
      score.values.push_back(c.score), diameter.values.push_back(c.diameter_mm), height.values.push_back(c.height_mm);
      fluid.values.push_back(c.under_fluid ? 1.0 : 0.0), valve.values.push_back(c.ileocaecal_valve ? 1.0 : 0.0);
    }
  }
  return detail::vtp_document(points, lines, true, {score, diameter, height, fluid, valve}, encoding);
}

}  // namespace endocast
