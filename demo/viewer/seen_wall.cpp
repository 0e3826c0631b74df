#include "seen_wall.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace endocast::viewer {

namespace {

WallMesh build_wall(const AnyVolume& volume, const RenderParams& r, const std::vector<glm::dvec3>& line) {
  ExtractionParams x = ExtractionParams::like(r);
  x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  x.extra_seeds = line;
  return std::visit([&](const auto& v) { return extract_wall(v, x); }, volume);
}

CentrelineSegment segment_of(const std::vector<glm::dvec3>& points) {
  CentrelineSegment s;
  s.points_mm = points;
  for (std::size_t i = 1; i < points.size(); ++i) s.length_mm += glm::length(points[i] - points[i - 1]);
  return s;
}

}  // namespace

SeenWall::SeenWall(const AnyVolume& volume, const RenderParams& resolved, const std::vector<glm::dvec3>& line)
    : mesh_(build_wall(volume, resolved, line)), coverage_(mesh_), line_(segment_of(line)) {}

void SeenWall::mark(const RenderBuffers& b, const Camera& c) {
  coverage_.mark(b, c, rule_, SeenByReader, std::max<std::uint32_t>(1, b.height / 128));
}

std::size_t SeenWall::unseen_patches(double min_area_mm2) const {
  std::size_t n = 0;
  for (const WallPatch& p : coverage_.unseen_patches(SeenByAny)) n += p.area_mm2 >= min_area_mm2;
  return n;
}

std::optional<Camera> SeenWall::next_unseen(double arc_mm, double direction, const Camera& lens, const glm::dvec3& gravity,
                                            const FreeLumen& free_lumen, double min_area_mm2, WallPatch* which) const {
  const std::vector<WallPatch> patches = coverage_.unseen_patches(SeenByAny, &line_);
  const WallPatch* best = nullptr;
  double best_ahead = std::numeric_limits<double>::infinity();
  for (const WallPatch& p : patches) {
    if (p.area_mm2 < min_area_mm2) break;  // largest first
    const double ahead = (p.arc_mm - arc_mm) * (direction < 0 ? -1.0 : 1.0);
    if (ahead >= 0 && ahead < best_ahead) best_ahead = ahead, best = &p;
  }
  if (!best && !patches.empty() && patches.front().area_mm2 >= min_area_mm2) best = &patches.front();
  if (!best) return std::nullopt;
  if (which) *which = *best;
  const glm::dvec3 anchor(mesh_.positions[best->anchor]);
  glm::dvec3 n = glm::length(best->normal) > 0.3 ? best->normal : glm::dvec3(mesh_.normals[best->anchor]);
  const double free_mm = glm::length(n) > 0 && free_lumen ? free_lumen(anchor, glm::normalize(n)) : 0.0;
  const std::vector<Camera> views = visit_cameras(*best, mesh_, line_, lens, gravity, 20.0, free_mm);
  if (views.empty()) return std::nullopt;
  return views.front();
}

}  // namespace endocast::viewer
