#pragma once
/// @file surface_extraction.hpp
/// @brief The colon wall as the cleansing sees it, as a triangle mesh: the air-tissue wall and
/// the fluid-tissue wall under tagged material, without the air-fluid partial-volume surface.
///
/// Method (world mm out, index space inside):
///  1. the field is the approximating tricubic B-spline of the volume in HU, the renderer's;
///  2. the lumen is flood-filled from a seed: air (< `iso_hu`) connected to the seed, then
///     tagged material (> `second_iso_hu`) within 3 voxels of that air (across the air-fluid
///     layer); only cells touching the lumen make faces, so the body's outline, bone and other
///     organs are left out;
///  3. surface nets: one vertex per cell whose corners cross a threshold (`iso_hu` for the wall
///     in air, `second_iso_hu` for the wall under fluid), two triangles per crossing edge;
///  4. each vertex is then refined onto the B-spline iso-surface by Newton steps along the
///     gradient, kept within half a voxel of its cell: |f(v) - iso| <= 1e-3 HU where it
///     converges (it is stated per mesh in `max_iso_error_hu`);
///  5. vertices of the `iso_hu` surface with tagged material behind them (the MIP of the
///     classifier > its upper edge) and vertices of the `second_iso_hu` surface with air behind
///     them are the air-fluid interface: their faces are dropped.
/// Where the wall in air meets the wall under fluid (the fluid line) the two sheets end with
/// boundary edges; they are not stitched, and `MeshStatistics` counts them.

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/ext/vector_int3_sized.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../sampling/cubic_bspline.hpp"
#include "../sampling/curvature.hpp"
#include "../detail/parallel.hpp"
#include "../error.hpp"
#include "../render/params.hpp"
#include "../analysis/tagging.hpp"
#include "../ray/transition_classifier.hpp"
#include "../volume.hpp"

namespace endocast {

/// Which wall a vertex lies on.
enum class Wall : std::uint8_t { Air = 0, Fluid = 1 };

/// A triangle mesh with per-vertex analysis (world mm).
struct WallMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  ///< unit, into the lumen
  std::vector<float> k1, k2;       ///< principal curvatures, 1/mm, positive where the wall bulges into the lumen
  std::vector<float> p;            ///< transition probability at the vertex (0 on the wall in air)
  std::vector<std::uint8_t> wall;  ///< Wall
  std::vector<std::uint8_t> reconstructed;  ///< 1 on the wall under tagged material
  std::vector<glm::uvec3> triangles;
  double max_iso_error_hu = 0;     ///< largest |f(v) - iso| over the vertices (iso: the threshold, or the
                                   ///< vertex's half maximum under fluid)
};

/// Parameters of the extraction (thresholds as the renderer's).
/// NaN fields are derived from the volume by the renderer's rules (resolve_render_params in
/// render/params.hpp), so that the mesh and the rendered frames follow one classifier.
struct ExtractionParams {
  double iso_hu = std::numeric_limits<double>::quiet_NaN();
  double second_iso_hu = std::numeric_limits<double>::quiet_NaN();
  bool half_maximum_wall = true;  ///< the wall under fluid at the half maximum of the local fluid and tissue
  double tissue_hu = std::numeric_limits<double>::quiet_NaN();
  double edge_width_mm = std::numeric_limits<double>::quiet_NaN();
  double wall_cap_hu = 440.0;
  glm::dvec3 seed{0.0};  ///< a world point in the lumen (air or fluid); NaN: `extra_seeds` alone
  /// More world points the lumen grows from (for example a centreline's, so that lumen on both
  /// sides of a collapsed segment is found); those outside the volume or in tissue are passed over.
  std::vector<glm::dvec3> extra_seeds;
  glm::dvec3 gravity{0.0, 1.0, 0.0};   ///< world (LPS) unit; +y posterior: supine (see patient_frame.hpp)
  TransitionParams classifier;
  int newton_steps = 8;
  unsigned threads = 0;
  /// Hears the fraction done (0 to 1, never decreasing) after each stage, on the calling
  /// thread; must not throw. Empty: nothing is reported.
  std::function<void(double)> progress;

  /// The renderer's thresholds, classifier and gravity (resolved or not), so that the mesh is
  /// the wall the frames show; the seed is left to set.
  static ExtractionParams like(const RenderParams& r) {
    ExtractionParams x;
    x.iso_hu = r.iso_hu, x.second_iso_hu = r.second_iso_hu, x.classifier = r.classifier, x.gravity = r.gravity;
    x.half_maximum_wall = r.half_maximum_wall, x.tissue_hu = r.tissue_hu, x.edge_width_mm = r.edge_width_mm;
    x.wall_cap_hu = r.wall_cap_hu;
    return x;
  }
};

namespace detail {

/// The stages of `extract_wall` (the file comment's numbers), over one volume and its resolved
/// parameters.
template <class T>
class WallExtraction {
public:
  WallExtraction(const VolumeView<const T>& volume, const ExtractionParams& params) : v(volume), g(volume.geometry()), sampler(volume) {
    if (!(glm::length(params.gravity) > 0.5) || !std::isfinite(glm::length(params.gravity)))
      throw Error("mesh", "gravity must be a finite non-zero vector");
    resolve(params);
    n = v.size();
    if (n.x < 2 || n.y < 2 || n.z < 2) throw Error("mesh", "the volume is too small for a surface (needs 2 voxels per axis)");
    nx = std::int64_t(n.x), ny = std::int64_t(n.y), nz = std::int64_t(n.z);
    sizes[0] = nx, sizes[1] = ny, sizes[2] = nz;
    slope = v.rescale().slope, intercept = v.rescale().intercept;
    iso = float(q.iso_hu), second = float(q.second_iso_hu);
    m = index_per_world<double>(g);
    for (auto& b : box_lo) b[0] = nx, b[1] = ny, b[2] = nz;
    for (auto& b : box_hi) b[0] = b[1] = b[2] = -1;
  }

  /// All the stages, reporting progress.
  WallMesh run() {
    field_at_voxels();
    if (q.progress) q.progress(0.15);
    find_lumen();
    if (q.progress) q.progress(0.35);
    WallMesh mesh;
    lumen_box();
    for (int surface = 0; surface < 2; ++surface) {
      const std::size_t first_vertex = mesh.positions.size();
      const float level = surface == 0 ? iso : second;
      surface_nets(surface, level, mesh);
      const std::vector<std::uint8_t> drop = refine_and_classify(surface, level, first_vertex, mesh);
      drop_interface(first_vertex, drop, mesh);
      if (q.progress) q.progress(surface == 0 ? 0.65 : 0.95);
    }
    WallMesh out = compact(mesh);
    if (out.triangles.empty()) throw Error("mesh", "no colon wall found around the seed (is the seed in the lumen?)");
    return out;
  }

  /// Stages 1 and 2 alone, for what works on the lumen's voxels (the cleansed volume).
  void prepare() {
    field_at_voxels();
    find_lumen();
  }
  /// After `prepare`: the field (HU) at the voxel centres, the lumen per voxel (0 other, 1 air,
  /// 2 tagged material), the parameters with the derived fields filled, the tagging measured
  /// (empty when every threshold was given).
  [[nodiscard]] const std::vector<float>& field() const noexcept { return f; }
  [[nodiscard]] const std::vector<std::uint8_t>& lumen_labels() const noexcept { return lumen; }
  [[nodiscard]] const ExtractionParams& resolved_params() const noexcept { return q; }
  [[nodiscard]] const TaggingMeasurement& tagging_measurement() const noexcept { return tagging; }

private:
  // the renderer's derived defaults and level map, from one tagging measurement
  void resolve(const ExtractionParams& params) {
    q = params;
    RenderParams r;
    r.iso_hu = q.iso_hu, r.second_iso_hu = q.second_iso_hu, r.tissue_hu = q.tissue_hu, r.edge_width_mm = q.edge_width_mm;
    r.classifier = q.classifier, r.gravity = q.gravity;
    if (!r.resolved() || q.classifier.mode == ClassifierMode::Levels) {
      tagging = measure_tagging(v, glm::normalize(q.gravity), q.threads);
      r = resolve_render_params(r, tagging, g);
    }
    q.iso_hu = r.iso_hu, q.second_iso_hu = r.second_iso_hu, q.tissue_hu = r.tissue_hu, q.edge_width_mm = r.edge_width_mm;
    q.classifier = r.classifier;
    level_tolerance =
        q.classifier.level_tolerance_voxels * (tagging.axis >= 0 ? g.spacing[tagging.axis] : (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0);
  }

  [[nodiscard]] double hu(const glm::dvec3& i) const { return slope * sampler.template sample<NeedValue>(i).value + intercept; }
  [[nodiscard]] float at(std::int64_t x, std::int64_t y, std::int64_t z) const { return f[std::size_t(x + nx * (y + ny * z))]; }

  // Runs a pass along each axis in turn over every line of voxels, as whole rows of x: along
  // x, one line at a time; along y (z), the rows of one z slab (one y) in order, so that every
  // load is contiguous. row_pass(rows, count, row_stride, width) gets `count` rows of `width`
  // values, row i at rows + i * row_stride, to filter along the rows' order (in place). `dim`
  // is the array's size: the volume's, or a box of it.
  template <class Data, class LinePass, class RowPass>
  void for_each_axis(Data* data, const std::int64_t* dim, LinePass&& line_pass, RowPass&& row_pass) const {
    const std::int64_t w = dim[0], h = dim[1], d = dim[2];
    detail::parallel_for(std::uint64_t(h * d), q.threads, [&](std::uint64_t l) { line_pass(data + std::int64_t(l) * w, w); });
    detail::parallel_for(std::uint64_t(d), q.threads, [&](std::uint64_t z) { row_pass(data + std::int64_t(z) * w * h, h, w, w); });
    detail::parallel_for(std::uint64_t(h), q.threads, [&](std::uint64_t y) { row_pass(data + std::int64_t(y) * w, d, w * h, w); });
  }

  // 1. the field at voxel centres
  void field_at_voxels() {
    // the B-spline there is the separable (1, 4, 1) / 6 filter with clamped borders, so three
    // short passes give it exactly
    f.assign(std::size_t(n.x * n.y * n.z), 0.0f);
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = float(slope * double(v.data()[i]) + intercept);
    auto smooth = [](float a, float b, float c) { return (a + 4.0f * b + c) * (1.0f / 6.0f); };
    for_each_axis(
        f.data(), sizes,
        [&](float* line, std::int64_t len) {
          float prev = line[0], cur = line[0];
          for (std::int64_t k = 0; k < len; ++k) {
            const float next = line[std::min<std::int64_t>(k + 1, len - 1)];
            line[k] = smooth(prev, cur, next);
            prev = cur, cur = next;
          }
        },
        [&](float* rows, std::int64_t count, std::int64_t stride, std::int64_t width) {
          // the rows before and at k as they were, since row k - 1 is overwritten by then
          std::vector<float> prev(rows, rows + width), cur(prev);
          for (std::int64_t k = 0; k < count; ++k) {
            float* out = rows + k * stride;
            const float* next = rows + std::min<std::int64_t>(k + 1, count - 1) * stride;  // not yet overwritten
            for (std::int64_t x = 0; x < width; ++x) out[x] = smooth(prev[std::size_t(x)], cur[std::size_t(x)], next[x]);
            prev.swap(cur);
            std::copy(next, next + width, cur.begin());
          }
        });
}

  // 2. the lumen
  void find_lumen() {
    // air from the seed, then tagged material next to that air
    const bool primary = !std::isnan(q.seed.x);  // NaN: the extra seeds alone
    const glm::dvec3 si = primary ? g.world_to_index(q.seed) : glm::dvec3(0.0);
    if (primary && !g.contains_index(si)) throw Error("mesh", "the seed point lies outside the volume");
    const glm::i64vec3 s0(std::llround(si.x), std::llround(si.y), std::llround(si.z));
    lumen.assign(f.size(), 0);  // 1 air, 2 tagged
    // The connected set does not depend on the order of the visits: a stack of voxel indices
    // (each marked when pushed), the neighbours found by offsets, borders by the coordinates.
    auto fill = [&](std::vector<std::size_t>& stack, std::uint8_t mark, auto&& accept) {
      const std::size_t sx = 1, sy = std::size_t(nx), sz = std::size_t(nx * ny);
      auto visit = [&](std::size_t k) {
        if (lumen[k] || !accept(f[k])) return;
        lumen[k] = mark;
        stack.push_back(k);
      };
      while (!stack.empty()) {
        const std::size_t k = stack.back();
        stack.pop_back();
        const std::size_t x = k % sy, y = (k / sy) % std::size_t(ny), z = k / sz;
        const std::int64_t c[3] = {std::int64_t(x), std::int64_t(y), std::int64_t(z)};
        for (int a = 0; a < 3; ++a) box_lo[mark][a] = std::min(box_lo[mark][a], c[a]), box_hi[mark][a] = std::max(box_hi[mark][a], c[a]);
        if (x > 0) visit(k - sx);
        if (x + 1 < std::size_t(nx)) visit(k + sx);
        if (y > 0) visit(k - sy);
        if (y + 1 < std::size_t(ny)) visit(k + sy);
        if (z > 0) visit(k - sz);
        if (z + 1 < std::size_t(nz)) visit(k + sz);
      }
    };
    const float seed_value = at(s0.x, s0.y, s0.z);
    if (primary && !(seed_value < iso || seed_value > second)) throw Error("mesh", "the seed point lies in tissue, not in the lumen");
    std::vector<std::size_t> air_seeds, fluid_seeds;
    auto plant = [&](const glm::i64vec3& s) {
      const std::size_t k = std::size_t(s.x + nx * (s.y + ny * s.z));
      const float value = f[k];
      if (lumen[k] || !(value < iso || value > second)) return;
      lumen[k] = value < iso ? 1 : 2;
      (value < iso ? air_seeds : fluid_seeds).push_back(k);
    };
    if (primary) plant(s0);
    for (const glm::dvec3& w : q.extra_seeds) {  // those outside the volume or in tissue are passed over
      const glm::dvec3 e = g.world_to_index(w);
      if (g.contains_index(e)) plant(glm::i64vec3(std::llround(e.x), std::llround(e.y), std::llround(e.z)));
    }
    if (air_seeds.empty() && fluid_seeds.empty()) throw Error("mesh", "none of the seed points lies in the lumen");
    fill(air_seeds, 1, [&](float x) { return x < iso; });
    fill(fluid_seeds, 2, [&](float x) { return x > second; });
    // tagged material (or air, from a seed in fluid) within 3 voxels of the lumen found so far:
    // a separable dilation of the lumen by 3 voxels, then a flood fill from what it reaches. Both
    // run in the box of the lumen's voxels grown by 3, since nothing beyond it is that near.
    for (int pass = 0; pass < 2; ++pass) {
      const std::uint8_t have = pass == 0 ? 1 : 2, want = pass == 0 ? 2 : 1;
      if (box_hi[have][0] < 0) continue;  // none of it yet
      std::int64_t near_lo[3], dim[3];
      for (int a = 0; a < 3; ++a) {
        near_lo[a] = std::max<std::int64_t>(box_lo[have][a] - 3, 0);
        dim[a] = std::min<std::int64_t>(box_hi[have][a] + 3, sizes[a] - 1) - near_lo[a] + 1;
      }
      auto global = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        return std::size_t(x + near_lo[0] + nx * (y + near_lo[1] + ny * (z + near_lo[2])));
      };
      std::vector<std::uint8_t> near(std::size_t(dim[0] * dim[1] * dim[2]));
      for (std::int64_t z = 0, i = 0; z < dim[2]; ++z)
        for (std::int64_t y = 0; y < dim[1]; ++y)
          for (std::int64_t x = 0; x < dim[0]; ++x, ++i) near[std::size_t(i)] = lumen[global(x, y, z)] == have;
      for_each_axis(
          near.data(), dim,
          [&](std::uint8_t* line, std::int64_t len) {
            std::vector<std::uint8_t> in(line, line + len);
            int count = 0;  // set voxels in the window [k - 3, k + 3], slid along the line
            for (std::int64_t k = 0; k < std::min<std::int64_t>(3, len); ++k) count += in[std::size_t(k)];
            for (std::int64_t k = 0; k < len; ++k) {
              if (k + 3 < len) count += in[std::size_t(k + 3)];
              if (k - 4 >= 0) count -= in[std::size_t(k - 4)];
              line[k] = count > 0;
            }
          },
          [&](std::uint8_t* rows, std::int64_t count_rows, std::int64_t stride, std::int64_t width) {
            // per x, set rows in the window [k - 3, k + 3]; the rows that leave it are kept as
            // they were in a ring of 4, since they are overwritten by then
            std::vector<std::uint16_t> count(std::size_t(width), 0);
            std::vector<std::uint8_t> ring(std::size_t(4 * width));
            auto row = [&](std::int64_t k) { return rows + k * stride; };
            for (std::int64_t k = 0; k < std::min<std::int64_t>(3, count_rows); ++k)
              for (std::int64_t x = 0; x < width; ++x) count[std::size_t(x)] = std::uint16_t(count[std::size_t(x)] + row(k)[x]);
            for (std::int64_t k = 0; k < count_rows; ++k) {
              std::uint8_t* out = row(k);
              std::uint8_t* kept = ring.data() + (k % 4) * width;  // row k as it was, which leaves at k + 4
              const std::uint8_t* leaving = k - 4 >= 0 ? kept : nullptr;
              for (std::int64_t x = 0; x < width; ++x) {
                int c = count[std::size_t(x)];
                if (k + 3 < count_rows) c += row(k + 3)[x];
                if (leaving) c -= leaving[x];
                count[std::size_t(x)] = std::uint16_t(c);
                kept[x] = out[x];
                out[x] = c > 0;
              }
            }
          });
      std::vector<std::size_t> next;
      for (std::int64_t z = 0, i = 0; z < dim[2]; ++z)
        for (std::int64_t y = 0; y < dim[1]; ++y)
          for (std::int64_t x = 0; x < dim[0]; ++x, ++i) {
            const std::size_t k = global(x, y, z);
            const float fv = f[k];
            if (lumen[k] || !near[std::size_t(i)] || !(want == 2 ? fv > second : fv < iso)) continue;
            lumen[k] = want;
            next.push_back(k);
          }
      fill(next, want, [&](float x) { return want == 2 ? x > second : x < iso; });
    }
}

  // 3. surface nets over the cells that touch the lumen, once per threshold, within the
  //    lumen's bounding box
  void lumen_box() {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(box_lo[1][a], box_lo[2][a]), hi[a] = std::max(box_hi[1][a], box_hi[2][a]);
    for (int a = 0; a < 3; ++a) lo[a] = std::max<std::int64_t>(lo[a] - 1, 0), hi[a] = std::min<std::int64_t>(hi[a] + 1, sizes[a] - 1);
}
  void surface_nets(int surface, float level, WallMesh& mesh) const {
    // the vertex of each cell, kept for two slabs of cells: the faces at z join cells of z and
    // z - 1, so slab by slab, vertices then faces, needs no more (and lists both in z order)
    const std::size_t slab = std::size_t((nx - 1) * (ny - 1));
    std::vector<std::int32_t> vertex_of(2 * slab, -1);
    auto cell = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return std::size_t(z & 1) * slab + std::size_t(x + (nx - 1) * y);
    };
    const bool mirrored = glm::determinant(g.direction) < 0;
    for (std::int64_t z = lo[2]; z + 1 < nz && z <= hi[2]; ++z) {
      std::fill_n(vertex_of.begin() + std::ptrdiff_t(std::size_t(z & 1) * slab), slab, -1);
      for (std::int64_t y = lo[1]; y + 1 < ny && y <= hi[1]; ++y)
        for (std::int64_t x = lo[0]; x + 1 < nx && x <= hi[0]; ++x) {
          bool touches = false, above = false, below = false;
          glm::dvec3 sum(0.0);
          int crossings = 0;
          float c[8];
          for (int k = 0; k < 8; ++k) {
            const std::int64_t a = x + (k & 1), b = y + ((k >> 1) & 1), cc = z + ((k >> 2) & 1);
            c[k] = at(a, b, cc);
            touches |= lumen[std::size_t(a + nx * (b + ny * cc))] != 0;
            (c[k] >= level ? above : below) = true;
          }
          if (!touches || !above || !below) continue;
          static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
          for (const auto& e : edges) {
            const float a = c[e[0]], b = c[e[1]];
            if ((a >= level) == (b >= level)) continue;
            const double t = double(level - a) / double(b - a);
            const glm::dvec3 pa(e[0] & 1, (e[0] >> 1) & 1, (e[0] >> 2) & 1), pb(e[1] & 1, (e[1] >> 1) & 1, (e[1] >> 2) & 1);
            sum += pa + (pb - pa) * t;
            ++crossings;
          }
          vertex_of[cell(x, y, z)] = std::int32_t(mesh.positions.size());
          mesh.positions.emplace_back(glm::dvec3(x, y, z) + sum / double(crossings));  // index space for now
        }
      // faces: one quad per crossing grid edge, between the four cells that share it
      if (z < 1) continue;
      for (std::int64_t y = std::max<std::int64_t>(lo[1], 1); y + 1 < ny && y <= hi[1]; ++y)
        for (std::int64_t x = std::max<std::int64_t>(lo[0], 1); x + 1 < nx && x <= hi[0]; ++x) {
          const float here = at(x, y, z);
          for (int axis = 0; axis < 3; ++axis) {
            const std::int64_t ox = axis == 0, oy = axis == 1, oz = axis == 2;
            if (x + ox >= nx || y + oy >= ny || z + oz >= nz) continue;
            const float there = at(x + ox, y + oy, z + oz);
            if ((here >= level) == (there >= level)) continue;
            // the four cells around the edge from (x,y,z) along the axis
            std::int32_t q4[4];
            bool ok = true;
            for (int k = 0; k < 4; ++k) {
              const std::int64_t du = -(k & 1), dv = -((k >> 1) & 1);
              std::int64_t cx = x, cy = y, cz = z;
              if (axis == 0) cy += du, cz += dv;
              if (axis == 1) cz += du, cx += dv;
              if (axis == 2) cx += du, cy += dv;
              const std::int32_t id = vertex_of[cell(cx, cy, cz)];
              if (id < 0) ok = false;
              q4[k] = id;
            }
            if (!ok) continue;
            // wind so that the normal points from above the level to below it, in world: an
            // index-to-world map that mirrors (a DICOM series sorted against its normal, the
            // phantom's anterior-running y) turns the winding over
            const bool flip = ((here >= level) != (surface == 0)) != mirrored;
            const auto a0 = static_cast<std::uint32_t>(q4[0]), a1 = static_cast<std::uint32_t>(q4[1]),
                       a2 = static_cast<std::uint32_t>(q4[2]), a3 = static_cast<std::uint32_t>(q4[3]);
            glm::uvec3 t1{a0, a1, a3};
            glm::uvec3 t2{a0, a3, a2};
            if (flip) std::swap(t1.y, t1.z), std::swap(t2.y, t2.z);
            mesh.triangles.push_back(t1);
            mesh.triangles.push_back(t2);
          }
        }
    }
  }

  // 4. refine the new vertices onto the iso-surface, and 5. classify them: the vertices whose
  // faces are the air-fluid interface
  [[nodiscard]] std::vector<std::uint8_t> refine_and_classify(int surface, float level, std::size_t first_vertex, WallMesh& mesh) const {
    const std::size_t count = mesh.positions.size() - first_vertex;
    mesh.normals.resize(mesh.positions.size());
    mesh.k1.resize(mesh.positions.size());
    mesh.k2.resize(mesh.positions.size());
    mesh.p.resize(mesh.positions.size());
    mesh.wall.resize(mesh.positions.size(), std::uint8_t(surface));
    mesh.reconstructed.resize(mesh.positions.size(), std::uint8_t(surface));
    std::vector<double> errors(count, 0.0);
    std::vector<std::uint8_t> drop(count, 0);
    detail::parallel_for(count, q.threads, [&](std::uint64_t k) {
      const std::size_t vi = first_vertex + k;
      const glm::dvec3 start(mesh.positions[vi]);
      glm::dvec3 p = start;
      double target = level;
      if (surface == 1 && q.half_maximum_wall) {
        // the renderer's half maximum: the local fluid's peak up the gradient, within 3 edge widths
        const auto d0 = sampler.template sample<NeedValue | NeedGradient>(start);
        const glm::dvec3 gi(d0.gradient);
        const glm::dvec3 gw = glm::transpose(m) * gi;
        if (glm::length(gw) > 0) {
          const glm::dvec3 up_w = gw / glm::length(gw);
          double fluid = -1e300;
          const glm::dvec3 w0 = g.index_to_world(start);
          for (int j = 1; j <= 12; ++j) fluid = std::max(fluid, hu(g.world_to_index(w0 + up_w * (0.25 * q.edge_width_mm * j))));
          const double half = std::min(0.5 * (fluid + q.tissue_hu), q.wall_cap_hu);
          if (half > level) target = half;
        }
      }
      auto newton = [&](double to) {
        p = start;
        for (int it = 0; it < q.newton_steps; ++it) {
          const auto d = sampler.template sample<NeedValue | NeedGradient>(p);
          const double r = slope * d.value + intercept - to;
          const glm::dvec3 gr = glm::dvec3(d.gradient) * slope;
          const double gg = glm::dot(gr, gr);
          if (!(gg > 1e-12) || std::abs(r) < 1e-6) break;
          glm::dvec3 next = p - gr * (r / gg);
          next = glm::clamp(next, start - 0.5, start + 0.5);
          p = next;
        }
        return std::abs(slope * sampler.template sample<NeedValue>(p).value + intercept - to);
      };
      // where the half maximum is out of the cell's reach (the field never rises to it there,
      // as at the fluid line), the vertex stays on the threshold, as the renderer's bracket does
      if (newton(target) > 1.0 && target != level) target = level, newton(target);
      const auto d = sampler.template sample<NeedAll>(p);
      errors[k] = std::abs(slope * d.value + intercept - target);
      // world frame
      const glm::dvec3 w = g.index_to_world(p);
      const glm::dvec3 gw = glm::transpose(m) * glm::dvec3(d.gradient) * slope;
      const glm::dmat3 hw = glm::transpose(m) * glm::dmat3(d.hessian) * m * slope;
      const double gl = glm::length(gw);
      // the lumen lies below the level on the wall in air, above it under fluid
      const glm::dvec3 into_lumen = gl > 0 ? gw * ((surface == 0 ? -1.0 : 1.0) / gl) : glm::dvec3(0, 0, 1);
      const auto c = curvature(gw, hw, surface == 0 ? Orientation::FromLow : Orientation::FromHigh, 1e-6);
      mesh.positions[vi] = glm::vec3(w);
      mesh.normals[vi] = glm::vec3(into_lumen);
      mesh.k1[vi] = float(c.k1), mesh.k2[vi] = float(c.k2);
      auto field = [&](const glm::dvec3& x) { return hu(g.world_to_index(x)); };
      if (surface == 0) {
        const glm::dvec3 up = -glm::normalize(q.gravity);
        double pr = classify_transition(field, w, into_lumen, gl, up, q.classifier);
        const double mip = max_along(field, w, -into_lumen, q.classifier.mip_step_mm, q.classifier.mip_samples);
        if (q.classifier.mode == ClassifierMode::Levels) {
          // the renderer's decision: a vertex on a measured level (film cue) or with clear cues
          const float lv = level_at_index(tagging, p);
          const double distance = std::isnan(lv) ? -1.0 : std::abs(glm::dot(w, up) - double(lv));
          pr = level_probability(pr, level_evidence(mip, distance, level_tolerance, glm::dot(into_lumen, up), q.classifier),
                                 q.classifier);
          // tagged material behind (stool, coating) goes too: the mesh is the wall alone
          drop[k] = pr >= 0.5 || mip > q.classifier.mip_hi_hu;
        } else {
          drop[k] = mip > q.classifier.mip_hi_hu;  // tagged material behind: the air-fluid layer
        }
        mesh.p[vi] = float(pr);
      } else {
        mesh.p[vi] = 1.0f;
        double lowest = 1e300;
        for (int s = 1; s <= q.classifier.mip_samples; ++s)
          lowest = std::min(lowest, field(w - into_lumen * (s * q.classifier.mip_step_mm)));
        drop[k] = lowest < q.iso_hu;  // air behind: the underside of the fluid level
      }
    });
    for (double e : errors) mesh.max_iso_error_hu = std::max(mesh.max_iso_error_hu, e);
    return drop;
  }

  static void drop_interface(std::size_t first_vertex, const std::vector<std::uint8_t>& drop, WallMesh& mesh) {
    std::vector<glm::uvec3> kept;
    kept.reserve(mesh.triangles.size());
    for (const glm::uvec3& t : mesh.triangles) {
      bool bad = false;
      for (int c = 0; c < 3; ++c)
        if (t[c] >= first_vertex && drop[t[c] - first_vertex]) bad = true;
      if (!bad) kept.push_back(t);
    }
    mesh.triangles.swap(kept);
  }

  // the vertices that some face uses, renumbered in order
  [[nodiscard]] static WallMesh compact(const WallMesh& mesh) {
    std::vector<std::int64_t> remap(mesh.positions.size(), -1);
    std::int64_t next = 0;
    for (const auto& t : mesh.triangles)
      for (int c = 0; c < 3; ++c)
        if (remap[t[c]] < 0) remap[t[c]] = next++;
    WallMesh out;
    out.max_iso_error_hu = mesh.max_iso_error_hu;
    const auto used = std::size_t(next);
    out.positions.resize(used), out.normals.resize(used), out.k1.resize(used), out.k2.resize(used), out.p.resize(used);
    out.wall.resize(used), out.reconstructed.resize(used);
    for (std::size_t i = 0; i < remap.size(); ++i) {
      if (remap[i] < 0) continue;
      const auto j = std::size_t(remap[i]);
      out.positions[j] = mesh.positions[i], out.normals[j] = mesh.normals[i], out.k1[j] = mesh.k1[i], out.k2[j] = mesh.k2[i];
      out.p[j] = mesh.p[i], out.wall[j] = mesh.wall[i], out.reconstructed[j] = mesh.reconstructed[i];
    }
    for (const auto& t : mesh.triangles)
      out.triangles.emplace_back(std::uint32_t(remap[t.x]), std::uint32_t(remap[t.y]), std::uint32_t(remap[t.z]));
  return out;
  }

  VolumeView<const T> v;
  Geometry g;
  ExtractionParams q;
  TaggingMeasurement tagging;
  double level_tolerance = 0;
  CubicBSplineSampler<T, double> sampler;
  glm::u64vec3 n{0};
  std::int64_t nx = 0, ny = 0, nz = 0, sizes[3] = {0, 0, 0};
  double slope = 1, intercept = 0;
  float iso = 0, second = 0;
  glm::dmat3 m{1.0};
  std::vector<float> f;              // the field (HU) at voxel centres
  std::vector<std::uint8_t> lumen;   // per voxel: 0, 1 air, 2 tagged
  // the bounding box of the voxels of each mark, inclusive
  std::int64_t box_lo[3][3], box_hi[3][3];
  std::int64_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the cells' box (lumen_box)
};

}  // namespace detail

/// Extracts the cleansed colon wall; throws `Error` when the seed is outside the volume or not in
/// the lumen, or when no wall is found.
template <class V>
WallMesh extract_wall(const V& volume, const ExtractionParams& params) {
  const auto v = const_view(volume);
  using T = typename decltype(v)::value_type;
  return detail::WallExtraction<T>(v, params).run();
}

}  // namespace endocast
