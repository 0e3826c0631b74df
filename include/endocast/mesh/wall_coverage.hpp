#pragma once
/// @file wall_coverage.hpp
/// @brief What a reader saw of the colon wall: the vertices of the cleansed wall's mesh
/// (`extract_wall`) that rendered frames showed at a usable distance and angle, the share of
/// the wall's area seen, the unseen patches, and the automatic flights along the centreline
/// (antegrade, retrograde) and visits to unseen patches that mark them. World frame, mm.
///
/// The rule (`SeenRule`): a pixel shows the wall where its final surface is a wall (in air or
/// under fluid: transitions AirTissue, AirFluidTissue, Reconstructed, FluidTissue) at most
/// `max_distance_mm` from the eye, seen at most `max_incidence_degrees` from the wall's normal.
/// Why: at 50 mm a 6 mm polyp still spans 7 degrees of the view (about 30 pixels of a 512-pixel
/// 120-degree picture), and beyond 75 degrees the wall is foreshortened more than four times and
/// its shading shows little of its shape. A pixel marks every vertex within 0.71 of its footprint
/// on the wall (plus `tolerance_mm`, the distance between the rendered surface and the mesh)
/// whose normal faces the same side, that the rule admits from the eye and that the frame's
/// depth shows (a z-buffer test: no farther than the surface of its own pixel, give or take a
/// footprint and the tolerance), so that a coarse frame marks what its pixels cover, not only
/// the vertices its pixel centres hit, and nothing hidden behind a fold's crest.
///
/// Degenerate input: pixels with no surface, non-finite depth, position or normal, or an eye in
/// tissue mark nothing; a mesh without triangles has no area (shares are 0); a patch's normal is
/// zero where its vertices' normals cancel.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../analysis/centreline.hpp"
#include "../detail/json_writer.hpp"
#include "../error.hpp"
#include "../io/detail/vtk_xml.hpp"
#include "../render/camera.hpp"
#include "../render/gbuffers.hpp"
#include "surface_extraction.hpp"

namespace endocast {

/// When a pixel counts as having shown the wall (see the file comment for why).
struct SeenRule {
  double max_distance_mm = 50.0;      ///< from the eye to the wall
  double max_incidence_degrees = 75.0;  ///< between the ray and the wall's normal
  double tolerance_mm = 1.0;          ///< the rendered surface against the mesh's: added to the marking
                                      ///< radius and to the depth test's slack
  void validate() const {
    if (!(max_distance_mm > 0 && max_distance_mm < 1e4)) throw Error("coverage", "max distance must be in (0, 10000) mm");
    if (!(max_incidence_degrees > 0 && max_incidence_degrees < 90))
      throw Error("coverage", "max incidence must be in (0, 90) degrees");
    if (!(tolerance_mm >= 0 && tolerance_mm <= 10)) throw Error("coverage", "tolerance must be in [0, 10] mm");
  }
};

/// Which pass saw a vertex (bits of `WallCoverage::seen()`).
enum SeenBy : std::uint8_t { SeenAntegrade = 1, SeenRetrograde = 2, SeenOnVisit = 4, SeenByReader = 8, SeenByAny = 15 };

/// A connected region of unseen wall (vertices joined by the mesh's edges).
struct WallPatch {
  glm::dvec3 centroid_mm{0.0};  ///< area-weighted mean of its vertices
  glm::dvec3 normal{0.0};       ///< area-weighted mean normal, unit (into the lumen), or zero
  double area_mm2 = 0;
  double arc_mm = 0;            ///< arc length of the centreline point nearest the centroid
  bool under_fluid = false;     ///< most of its area lies on the wall under fluid
  std::uint32_t anchor = 0;     ///< its vertex nearest the centroid
  std::uint32_t vertices = 0;
};

/// The wall's vertices, their areas (a third of each adjacent triangle's) and which passes saw
/// them, with a grid for finding the vertices near a pixel's surface point.
class WallCoverage {
public:
  /// `cell_mm`: the grid's cell (the marking radius rarely exceeds it). Throws `Error` for a mesh
  /// whose arrays disagree in size or whose triangles name missing vertices.
  explicit WallCoverage(const WallMesh& mesh, double cell_mm = 2.0) : mesh_(mesh), cell_(cell_mm) {
    const std::size_t n = mesh.positions.size();
    if (mesh.normals.size() != n || mesh.wall.size() != n) throw Error("coverage", "the mesh's per-vertex arrays differ in size");
    if (!(cell_mm > 0.1 && cell_mm < 100)) throw Error("coverage", "the grid cell must be in (0.1, 100) mm");
    area_.assign(n, 0.0);
    seen_.assign(n, 0);
    for (const glm::uvec3& t : mesh.triangles) {
      if (t.x >= n || t.y >= n || t.z >= n) throw Error("coverage", "a triangle names a vertex the mesh does not have");
      const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
      const double third = glm::length(glm::cross(b - a, c - a)) / 6.0;
      if (!std::isfinite(third)) continue;
      area_[t.x] += third, area_[t.y] += third, area_[t.z] += third;
    }
    total_area_ = std::accumulate(area_.begin(), area_.end(), 0.0);
    build_grid();
  }

  const WallMesh& mesh() const noexcept { return mesh_; }
  /// Per vertex: the `SeenBy` bits of the passes that saw it.
  const std::vector<std::uint8_t>& seen() const noexcept { return seen_; }
  const std::vector<double>& vertex_area_mm2() const noexcept { return area_; }
  double area_mm2() const noexcept { return total_area_; }

  /// Share of the wall's area that a pass among `passes` (SeenBy bits) saw, 0..1.
  [[nodiscard]] double share(std::uint8_t passes) const noexcept {
    if (!(total_area_ > 0)) return 0.0;
    double seen = 0;
    for (std::size_t i = 0; i < seen_.size(); ++i)
      if (seen_[i] & passes) seen += area_[i];
    return seen / total_area_;
  }

  /// Marks with `pass` the vertices that frame `b`, rendered by camera `c`, showed under `rule`,
  /// from every `stride`-th pixel each way (a large frame read coarsely: the marking radius grows
  /// with the stride). Returns the pixels that showed wall.
  std::size_t mark(const RenderBuffers& b, const Camera& c, const SeenRule& rule, std::uint8_t pass, std::uint32_t stride = 1) {
    stride = std::max<std::uint32_t>(stride, 1);
    const double cos_max = std::cos(rule.max_incidence_degrees * 3.14159265358979323846 / 180.0);
    const Camera::Basis basis = c.basis();
    const double half = 0.5 * c.fov_degrees * 3.14159265358979323846 / 180.0;
    std::size_t showing = 0;
    for (std::uint32_t y = stride / 2; y < b.height; y += stride)
      for (std::uint32_t x = stride / 2; x < b.width; x += stride) {
        const std::size_t i = std::size_t(y) * b.width + x;
        if (!shows_wall(b.transition[i])) continue;
        const glm::dvec3 p(b.position[i]), n(b.normal[i]);
        const double d = glm::length(p - c.eye);
        if (!std::isfinite(d) || !(d > 0) || d > rule.max_distance_mm || !std::isfinite(glm::length(n))) continue;
        const glm::dvec3 towards_eye = (c.eye - p) / d;
        const double cos_incidence = glm::dot(towards_eye, n);
        if (!(cos_incidence >= cos_max)) continue;
        // the angle between neighbouring pixels' rays where this one looks
        double pixel_angle = 2.0 * half / double(b.height);  // equidistant fisheye: constant
        if (c.model == Camera::Model::Pinhole) {
          const double cos_off = std::clamp(glm::dot(-towards_eye, basis.f), 1e-3, 1.0);
          pixel_angle = 2.0 * std::tan(half) / double(b.height) * cos_off * cos_off;
        }
        const double footprint = double(stride) * d * pixel_angle / cos_incidence;
        const FrameView view{b, c, rule, cos_max, pixel_angle, double(stride), basis};
        mark_near(view, p, n, 0.71 * footprint + rule.tolerance_mm, pass);
        ++showing;
      }
    return showing;
  }

  /// The connected regions of vertices that no pass among `passes` saw, largest first; `line`
  /// (optional) gives each its nearest arc length.
  [[nodiscard]] std::vector<WallPatch> unseen_patches(std::uint8_t passes, const CentrelineSegment* line = nullptr) const {
    const std::size_t n = seen_.size();
    std::vector<std::uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    auto root = [&](std::uint32_t v) {
      while (parent[v] != v) v = parent[v] = parent[parent[v]];
      return v;
    };
    auto unseen = [&](std::uint32_t v) { return !(seen_[v] & passes); };
    for (const glm::uvec3& t : mesh_.triangles) {
      const std::uint32_t e[3][2] = {{t.x, t.y}, {t.y, t.z}, {t.z, t.x}};
      for (const auto& ab : e)
        if (unseen(ab[0]) && unseen(ab[1])) {
          const std::uint32_t ra = root(ab[0]), rb = root(ab[1]);
          if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
        }
    }
    std::vector<std::uint32_t> patch_of(n, ~0u);
    std::vector<WallPatch> patches;
    std::vector<double> fluid_area;
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!unseen(v) || !(area_[v] > 0)) continue;
      const std::uint32_t r = root(v);
      if (patch_of[r] == ~0u) patch_of[r] = std::uint32_t(patches.size()), patches.emplace_back(), fluid_area.push_back(0);
      WallPatch& p = patches[patch_of[r]];
      const double a = area_[v];
      p.area_mm2 += a, p.centroid_mm += a * glm::dvec3(mesh_.positions[v]), p.normal += a * glm::dvec3(mesh_.normals[v]);
      ++p.vertices;
      if (mesh_.wall[v] == std::uint8_t(Wall::Fluid)) fluid_area[patch_of[r]] += a;
    }
    std::vector<double> best(patches.size(), std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < patches.size(); ++k) {
      WallPatch& p = patches[k];
      p.centroid_mm /= p.area_mm2;
      const double len = glm::length(p.normal);
      p.normal = len > 1e-3 * p.area_mm2 ? p.normal / len : glm::dvec3(0.0);
      p.under_fluid = fluid_area[k] > 0.5 * p.area_mm2;
    }
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!unseen(v) || !(area_[v] > 0)) continue;
      const std::uint32_t k = patch_of[root(v)];
      const double d = glm::length(glm::dvec3(mesh_.positions[v]) - patches[k].centroid_mm);
      if (d < best[k]) best[k] = d, patches[k].anchor = v;
    }
    if (line && !line->points_mm.empty()) {
      std::vector<double> arc(line->points_mm.size(), 0.0);
      for (std::size_t i = 1; i < arc.size(); ++i) arc[i] = arc[i - 1] + glm::length(line->points_mm[i] - line->points_mm[i - 1]);
      for (WallPatch& p : patches) {
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < arc.size(); ++i) {
          const glm::dvec3 d = line->points_mm[i] - p.centroid_mm;
          const double dd = glm::dot(d, d);
          if (dd < nearest) nearest = dd, p.arc_mm = arc[i];
        }
      }
    }
    std::sort(patches.begin(), patches.end(), [](const WallPatch& a, const WallPatch& b) { return a.area_mm2 > b.area_mm2; });
    return patches;
  }

  /// The share of each cell's wall area that no pass among `passes` saw, 0..255, on a grid of
  /// `cell_mm` over the mesh's box (x fastest): what a viewer tints.
  struct UnseenGrid {
    glm::dvec3 origin{0.0};  ///< world mm of the first cell's corner
    double cell_mm = 0;
    glm::ivec3 dims{0};
    std::vector<std::uint8_t> unseen;  ///< 255: all of the cell's wall unseen; 0: all seen, or no wall
  };
  [[nodiscard]] UnseenGrid unseen_grid(std::uint8_t passes, double cell_mm) const {
    if (!(cell_mm > 0.1 && cell_mm < 100)) throw Error("coverage", "the grid cell must be in (0.1, 100) mm");
    UnseenGrid g;
    g.origin = lo_, g.cell_mm = cell_mm;
    glm::dvec3 hi = lo_ + glm::dvec3(dims_[0], dims_[1], dims_[2]) * cell_;
    for (int a = 0; a < 3; ++a) g.dims[a] = std::max(1, int(std::ceil((hi[a] - lo_[a]) / cell_mm)));
    if (double(g.dims.x) * g.dims.y * g.dims.z > 4e8) throw Error("coverage", "the unseen grid would need more than 4e8 cells");
    const std::size_t cells = std::size_t(g.dims.x) * std::size_t(g.dims.y) * std::size_t(g.dims.z);
    std::vector<float> all(cells, 0.0f), unseen(cells, 0.0f);
    for (std::size_t v = 0; v < seen_.size(); ++v) {
      const glm::dvec3 p(mesh_.positions[v]);
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) continue;
      int c[3];
      for (int a = 0; a < 3; ++a) c[a] = std::clamp(int(std::floor((p[a] - g.origin[a]) / cell_mm)), 0, g.dims[a] - 1);
      const std::size_t k = std::size_t(c[0]) + std::size_t(g.dims.x) * (std::size_t(c[1]) + std::size_t(g.dims.y) * std::size_t(c[2]));
      all[k] += float(area_[v]);
      if (!(seen_[v] & passes)) unseen[k] += float(area_[v]);
    }
    g.unseen.assign(cells, 0);
    for (std::size_t k = 0; k < cells; ++k)
      if (all[k] > 0) g.unseen[k] = std::uint8_t(std::lround(255.0f * std::clamp(unseen[k] / all[k], 0.0f, 1.0f)));
    return g;
  }

private:
  // a wall in air, under fluid or reconstructed: what a reader looks at
  static bool shows_wall(std::uint8_t transition) noexcept {
    const auto t = Transition(transition);
    return t == Transition::AirTissue || t == Transition::AirFluidTissue || t == Transition::Reconstructed ||
           t == Transition::FluidTissue;
  }

  void build_grid() {
    lo_ = glm::dvec3(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    for (const glm::vec3& p : mesh_.positions)
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) lo_ = glm::min(lo_, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
    if (!(hi.x >= lo_.x)) lo_ = hi = glm::dvec3(0.0);
    for (int a = 0; a < 3; ++a) {
      const double cells = std::floor((hi[a] - lo_[a]) / cell_) + 1;
      if (cells > 65536) throw Error("coverage", "the mesh spans more than 65536 grid cells along an axis");
      dims_[a] = std::int64_t(cells);
    }
    if (double(dims_[0]) * double(dims_[1]) * double(dims_[2]) > 4e8)
      throw Error("coverage", "the mesh's grid would need more than 4e8 cells; use a larger cell");
    const std::size_t cells = std::size_t(dims_[0] * dims_[1] * dims_[2]);
    start_.assign(cells + 1, 0);
    std::vector<std::uint32_t> cell_of(mesh_.positions.size(), ~0u);
    for (std::size_t v = 0; v < mesh_.positions.size(); ++v) {
      const glm::dvec3 p(mesh_.positions[v]);
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) continue;
      cell_of[v] = std::uint32_t(cell_index(p));
      ++start_[cell_of[v] + 1];
    }
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    members_.assign(start_.back(), 0);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t v = 0; v < cell_of.size(); ++v)
      if (cell_of[v] != ~0u) members_[fill[cell_of[v]]++] = std::uint32_t(v);
  }

  std::size_t cell_index(const glm::dvec3& p) const noexcept {
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::clamp<std::int64_t>(std::int64_t(std::floor((p[a] - lo_[a]) / cell_)), 0, dims_[a] - 1);
    return std::size_t(c[0] + dims_[0] * (c[1] + dims_[1] * c[2]));
  }

  // the vertices near p on the same side of the wall that the rule admits from the eye themselves
  // (so a coarse pixel's radius does not carry the marks past the rule's limits) and that the
  // frame's depth shows (so it does not carry them behind a fold's crest): as a z-buffer test,
  // a vertex counts where it is no farther than the surface its own pixel shows, give or take a
  // footprint and the tolerance
  struct FrameView {
    const RenderBuffers& b;
    const Camera& c;
    const SeenRule& rule;
    double cos_max, pixel_angle, stride;
    Camera::Basis frame;
  };
  bool shows(const FrameView& f, const glm::dvec3& at, const glm::dvec3& normal) const {
    const glm::dvec3 to_eye = f.c.eye - at;
    const double from_eye = glm::length(to_eye);
    if (!(from_eye <= f.rule.max_distance_mm)) return false;
    const double cos_incidence = glm::dot(to_eye, normal) / from_eye;
    if (!(cos_incidence >= f.cos_max)) return false;
    const auto px = f.c.project(at, f.b.width, f.b.height, f.frame);
    if (!px) return false;
    const double x = std::floor(px->x), y = std::floor(px->y);
    if (!(x >= 0 && y >= 0 && x < double(f.b.width) && y < double(f.b.height))) return false;
    const std::size_t i = std::size_t(y) * f.b.width + std::size_t(x);
    if (!shows_wall(f.b.transition[i])) return false;
    const double slack = f.rule.tolerance_mm + f.stride * f.pixel_angle * from_eye / cos_incidence;
    return from_eye <= double(f.b.depth[i]) + slack;
  }

  void mark_near(const FrameView& f, const glm::dvec3& p, const glm::dvec3& n, double radius, std::uint8_t pass) {
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::int64_t(std::floor((p[a] - radius - lo_[a]) / cell_));
      hi[a] = std::int64_t(std::floor((p[a] + radius - lo_[a]) / cell_));
      if (hi[a] < 0 || lo[a] >= dims_[a]) return;
      lo[a] = std::max<std::int64_t>(lo[a], 0), hi[a] = std::min(hi[a], dims_[a] - 1);
    }
    const double r2 = radius * radius;
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
          const std::size_t cell = std::size_t(x + dims_[0] * (y + dims_[1] * z));
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            const std::uint32_t v = members_[k];
            if (seen_[v] & pass) continue;
            const glm::dvec3 at(mesh_.positions[v]), normal(mesh_.normals[v]);
            const glm::dvec3 d = at - p;
            if (glm::dot(d, d) <= r2 && glm::dot(normal, n) > 0 && shows(f, at, normal)) seen_[v] |= pass;
          }
        }
  }

  const WallMesh& mesh_;
  double cell_;
  std::vector<double> area_;
  double total_area_ = 0;
  std::vector<std::uint8_t> seen_;
  glm::dvec3 lo_{0.0};
  std::int64_t dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> start_, members_;
};

/// How the automatic examination flies and looks.
struct CoverageParams {
  SeenRule rule;
  double step_mm = 2.5;           ///< between frames along the centreline
  std::uint32_t width = 96, height = 96;  ///< of each frame, pixels (docs/coverage.md: what coarser costs)
  Camera lens;                    ///< model and field of view (eye and direction are set per frame)
  glm::dvec3 gravity{0.0, 1.0, 0.0};  ///< world (LPS); the cameras look up against it
  double visit_area_mm2 = 100.0;  ///< unseen patches at least this large are visited
  int visit_rounds = 4;           ///< visits, then the patches found again, at most this often
  double visit_distance_mm = 20.0;  ///< a visit's eye, at most this far off the patch along its normal
  /// Hears the fraction done (0 to 1, never decreasing) after each frame; must not throw.
  std::function<void(double)> progress;
  void validate() const {
    rule.validate();
    if (!(step_mm >= 0.25 && step_mm <= 100)) throw Error("coverage", "the step must be 0.25..100 mm");
    if (width < 8 || height < 8 || width > 4096 || height > 4096) throw Error("coverage", "frames must be 8..4096 pixels each way");
    if (!(visit_area_mm2 > 0)) throw Error("coverage", "the visited patch area must be positive");
    if (visit_rounds < 0 || visit_rounds > 10) throw Error("coverage", "visit rounds must be 0..10");
    if (!(visit_distance_mm >= 1 && visit_distance_mm <= 200)) throw Error("coverage", "the visit distance must be 1..200 mm");
    Camera c = lens;
    c.validate();
  }
};

/// The figures of an automatic examination.
struct CoverageResult {
  double antegrade = 0, retrograde = 0, both = 0, after_visits = 0;  ///< shares of the wall's area, 0..1
  double wall_area_mm2 = 0;
  std::vector<WallPatch> unseen_after_flights;  ///< both flights, largest first
  std::vector<WallPatch> unseen_after_visits;   ///< what is still unseen, largest first
  std::size_t frames = 0;         ///< rendered along the flights
  std::size_t visits = 0;         ///< frames rendered for visits
  std::size_t patches_visited = 0;
};

/// A visit's views of a patch: from along its normal (at most `distance_mm` off, less where the
/// free lumen ahead is shorter: `free_mm` says how far it is, or infinity when unknown), and from
/// the centreline point nearest it and 15 mm before and after that point; they look at its
/// anchor (the vertex nearest its centroid: on the wall, where the centroid of a curved patch is
/// not), the nearest centreline point also at its centroid where that lies apart.
inline std::vector<Camera> visit_cameras(const WallPatch& p, const WallMesh& mesh, const CentrelineSegment& line,
                                         const Camera& lens, const glm::dvec3& gravity, double distance_mm, double free_mm) {
  std::vector<Camera> views;
  const glm::dvec3 anchor(mesh.positions[p.anchor]);
  glm::dvec3 n = glm::length(p.normal) > 0.3 ? p.normal : glm::dvec3(mesh.normals[p.anchor]);
  if (glm::length(n) > 0) {
    n = glm::normalize(n);
    const double off = std::clamp(std::isfinite(free_mm) ? 0.6 * free_mm : distance_mm, std::min(3.0, distance_mm), distance_mm);
    Camera c = lens;
    c.eye = anchor + n * off;
    c.direction = -n;
    c.up = up_against_gravity(gravity, c.direction);
    views.push_back(c);
  }
  if (!line.points_mm.empty()) {
    std::size_t nearest = 0;
    double d_nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < line.points_mm.size(); ++i) {
      const double d = glm::length(line.points_mm[i] - anchor);
      if (d < d_nearest) d_nearest = d, nearest = i;
    }
    auto look = [&](const glm::dvec3& from, const glm::dvec3& at) {
      if (!(glm::length(at - from) > 1e-6)) return;
      Camera c = lens;
      c.eye = from;
      c.direction = glm::normalize(at - from);
      c.up = up_against_gravity(gravity, c.direction);
      views.push_back(c);
    };
    // from the nearest centreline point, and 15 mm before and after it along the line
    auto along = [&](double mm) {
      std::size_t i = nearest;
      double s = 0;
      while (s < std::abs(mm) && (mm > 0 ? i + 1 < line.points_mm.size() : i > 0)) {
        const std::size_t j = mm > 0 ? i + 1 : i - 1;
        s += glm::length(line.points_mm[j] - line.points_mm[i]);
        i = j;
      }
      return line.points_mm[i];
    };
    look(line.points_mm[nearest], anchor);
    if (glm::length(p.centroid_mm - anchor) > 2.0) look(line.points_mm[nearest], p.centroid_mm);
    look(along(-15.0), anchor);
    look(along(15.0), anchor);
  }
  return views;
}

/// Flies antegrade and retrograde along `line` (every `step_mm`, looking along it), marking
/// `coverage`; then visits each unseen patch of at least `visit_area_mm2` (`visit_cameras`) and
/// marks what the visits show. `render(camera, width, height)` returns the frame's buffers (the
/// CPU renderer, or the GPU one read back); a 1 x 1 frame along a patch's normal measures the
/// free lumen in front of it. Throws `Error` for invalid parameters or an empty line.
template <class Render>
CoverageResult examine(WallCoverage& coverage, const CentrelineSegment& line, const CoverageParams& q, Render&& render) {
  q.validate();
  if (line.points_mm.size() < 2 || !(line.length_mm > 0)) throw Error("coverage", "the centreline is empty");
  CoverageResult r;
  r.wall_area_mm2 = coverage.area_mm2();
  const std::size_t frames = std::size_t(std::floor(line.length_mm / q.step_mm)) + 1;
  const double expected = 2.0 * double(frames) + 1.0;
  double done = 0;
  auto tick = [&] {
    if (q.progress) q.progress(std::min(1.0, ++done / expected));
  };
  for (int flight = 0; flight < 2; ++flight) {
    const bool back = flight == 1;
    for (std::size_t k = 0; k < frames; ++k) {
      const double s = std::min(line.length_mm, double(k) * q.step_mm);
      auto [eye, along] = line.at(back ? 1.0 - s / line.length_mm : s / line.length_mm);
      if (back) along = -along;
      Camera c = q.lens;
      c.eye = eye, c.direction = along, c.up = up_against_gravity(q.gravity, along);
      coverage.mark(render(c, q.width, q.height), c, q.rule, back ? SeenRetrograde : SeenAntegrade);
      ++r.frames;
      tick();
    }
  }
  r.antegrade = coverage.share(SeenAntegrade);
  r.retrograde = coverage.share(SeenRetrograde);
  r.both = coverage.share(SeenAntegrade | SeenRetrograde);
  r.unseen_after_flights = coverage.unseen_patches(SeenAntegrade | SeenRetrograde, &line);
  auto free_lumen = [&](const glm::dvec3& from, const glm::dvec3& direction) {
    Camera c = q.lens;  // the middle pixel of a 1 x 1 frame looks straight ahead, whatever the lens
    c.eye = from + direction * 0.5, c.direction = direction, c.up = up_against_gravity(q.gravity, direction);
    const RenderBuffers b = render(c, 1u, 1u);
    const auto t = Transition(b.transition[0]);
    if (t == Transition::EyeInTissue) return 0.0;
    if (t == Transition::None || !std::isfinite(b.depth[0])) return std::numeric_limits<double>::infinity();
    return double(b.depth[0]);
  };
  std::vector<glm::dvec3> visited;  // anchors already visited: a patch found again is not revisited
  std::vector<WallPatch> todo = r.unseen_after_flights;
  for (int round = 0; round < q.visit_rounds; ++round) {
    bool any = false;
    for (const WallPatch& p : todo) {
      if (p.area_mm2 < q.visit_area_mm2) break;  // largest first
      const glm::dvec3 anchor(coverage.mesh().positions[p.anchor]);
      if (std::any_of(visited.begin(), visited.end(), [&](const glm::dvec3& v) { return glm::length(v - anchor) < 1.0; })) continue;
      visited.push_back(anchor);
      any = true;
      ++r.patches_visited;
      glm::dvec3 n = glm::length(p.normal) > 0.3 ? p.normal : glm::dvec3(coverage.mesh().normals[p.anchor]);
      const double free_mm = glm::length(n) > 0 ? free_lumen(anchor, glm::normalize(n)) : 0.0;
      for (const Camera& c : visit_cameras(p, coverage.mesh(), line, q.lens, q.gravity, q.visit_distance_mm, free_mm)) {
        coverage.mark(render(c, q.width, q.height), c, q.rule, SeenOnVisit);
        ++r.visits;
      }
    }
    if (!any) break;
    todo = coverage.unseen_patches(SeenAntegrade | SeenRetrograde | SeenOnVisit, &line);
  }
  r.after_visits = coverage.share(SeenAntegrade | SeenRetrograde | SeenOnVisit);
  r.unseen_after_visits = coverage.unseen_patches(SeenAntegrade | SeenRetrograde | SeenOnVisit, &line);
  tick();
  return r;
}

/// The result as JSON (world frame LPS): {"frame": "LPS", "seen_share": {"retrograde": r,
/// "antegrade": a, "both": b, "after_visits": v}, "wall_area_mm2": A, "rule": {...}, "flight":
/// {...}, "unseen_patches": [{"centroid_mm": [x, y, z], "area_mm2": A, "arc_mm": s,
/// "under_fluid": bool, "normal": [x, y, z]}], "unseen_after_visits": [...]}: the patches after
/// both flights and after the visits, largest first, those of at least `list_area_mm2`; the
/// smaller ones are counted in "smaller_patches" and "smaller_after_visits".
inline std::string coverage_json(const CoverageResult& r, const CoverageParams& q, double list_area_mm2) {
  detail::JsonWriter j;
  auto patches = [&](const char* name, const char* smaller, const std::vector<WallPatch>& list) {
    j.key(name); j.array_begin();
    std::size_t small = 0;
    double small_area = 0;
    for (const WallPatch& p : list) {
      if (p.area_mm2 < list_area_mm2) { ++small, small_area += p.area_mm2; continue; }
      j.object_begin();
      j.field("centroid_mm", p.centroid_mm);
      j.field("area_mm2", p.area_mm2);
      j.field("arc_mm", p.arc_mm);
      j.field("under_fluid", p.under_fluid);
      j.field("normal", p.normal);
      j.object_end();
    }
    j.array_end();
    j.key(smaller); j.object_begin();
    j.field("count", double(small));
    j.field("area_mm2", small_area);
    j.object_end();
  };
  j.object_begin();
  j.field("frame", "LPS");
  j.key("seen_share"); j.object_begin();
  j.field("retrograde", r.retrograde);
  j.field("antegrade", r.antegrade);
  j.field("both", r.both);
  j.field("after_visits", r.after_visits);
  j.object_end();
  j.field("wall_area_mm2", r.wall_area_mm2);
  j.key("rule"); j.object_begin();
  j.field("max_distance_mm", q.rule.max_distance_mm);
  j.field("max_incidence_degrees", q.rule.max_incidence_degrees);
  j.field("tolerance_mm", q.rule.tolerance_mm);
  j.object_end();
  j.key("flight"); j.object_begin();
  j.field("step_mm", q.step_mm);
  j.key("size_px"); j.array_begin(); j.number(double(q.width)); j.number(double(q.height)); j.array_end();
  j.field("lens", q.lens.model == Camera::Model::Pinhole ? "pinhole" : "fisheye");
  j.field("fov_degrees", q.lens.fov_degrees);
  j.field("frames", double(r.frames));
  j.field("visit_area_mm2", q.visit_area_mm2);
  j.field("patches_visited", double(r.patches_visited));
  j.field("visit_frames", double(r.visits));
  j.object_end();
  patches("unseen_patches", "smaller_patches", r.unseen_after_flights);
  patches("unseen_after_visits", "smaller_after_visits", r.unseen_after_visits);
  j.object_end();
  return j.str();
}

/// The wall as VTK XML PolyData with point arrays Normals, `seen` (the SeenBy bits: 0 unseen, 1
/// antegrade, 2 retrograde, 4 on a visit, 8 by the reader in the viewer, summed), `area_mm2` and
/// `wall` (0 air, 1 under fluid); binary unless `encoding` asks for text.
inline std::string coverage_vtp(const WallCoverage& c, detail::VtpEncoding encoding = detail::VtpEncoding::Binary) {
  const WallMesh& w = c.mesh();
  std::vector<glm::dvec3> points(w.positions.begin(), w.positions.end());
  std::vector<std::vector<std::uint32_t>> polys;
  polys.reserve(w.triangles.size());
  for (const glm::uvec3& t : w.triangles) polys.push_back({t.x, t.y, t.z});
  detail::VtpArray normals{"Normals", "Float32", 3, {}}, seen{"seen", "Int8", 1, {}}, area{"area_mm2", "Float32", 1, {}},
      wall{"wall", "Int8", 1, {}};
  for (std::size_t i = 0; i < w.positions.size(); ++i) {
    for (int a = 0; a < 3; ++a) normals.values.push_back(double(w.normals[i][a]));
    seen.values.push_back(double(c.seen()[i])), area.values.push_back(c.vertex_area_mm2()[i]), wall.values.push_back(double(w.wall[i]));
  }
  return detail::vtp_document(points, polys, false, {normals, seen, area, wall}, encoding);
}

}  // namespace endocast
