#pragma once
// What the reader has seen of the wall in the viewer: the cleansed wall as a mesh (built once,
// from the centreline), marked from the frames the reader looks at (the G-buffers read back,
// wall_coverage.hpp's rule), the unseen share that the window tints, and the camera that
// visits the next unseen patch. No GL: tested without a context.

#include <functional>
#include <optional>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/mesh/wall_coverage.hpp>
#include <endocast/render/params.hpp>
#include <endocast/volume.hpp>

namespace endocast::viewer {

class SeenWall {
public:
  /// Builds the wall from `line`'s points as seeds (params resolved as the ray program's).
  /// Throws `Error` when no wall is found around the line.
  SeenWall(const AnyVolume& volume, const RenderParams& resolved, const std::vector<glm::dvec3>& line);

  /// Marks what a frame of the reader showed (about 128 pixels across are read, whatever its size).
  void mark(const RenderBuffers& b, const Camera& c);
  /// The camera of a visit to the next unseen patch of at least `min_area_mm2`: the nearest
  /// ahead along the centreline from `arc_mm` in `direction` (+1 towards the line's end), else
  /// the largest; nothing when every such patch is seen. `free_lumen(from, direction)` says how
  /// many mm of lumen lie ahead of a point (the eye stays well inside it). `patch` (optional)
  /// says which.
  using FreeLumen = std::function<double(const glm::dvec3&, const glm::dvec3&)>;
  std::optional<Camera> next_unseen(double arc_mm, double direction, const Camera& lens, const glm::dvec3& gravity,
                                    const FreeLumen& free_lumen, double min_area_mm2 = 100.0, WallPatch* patch = nullptr) const;
  /// Share of the wall's area seen, 0..1, and the unseen patches of at least `min_area_mm2`.
  [[nodiscard]] double seen_share() const { return coverage_.share(SeenByAny); }
  [[nodiscard]] std::size_t unseen_patches(double min_area_mm2 = 100.0) const;
  [[nodiscard]] double wall_area_mm2() const noexcept { return coverage_.area_mm2(); }
  [[nodiscard]] WallCoverage::UnseenGrid unseen_grid(double cell_mm = 3.0) const { return coverage_.unseen_grid(SeenByAny, cell_mm); }
  [[nodiscard]] const WallCoverage& coverage() const noexcept { return coverage_; }
  [[nodiscard]] const CentrelineSegment& line() const noexcept { return line_; }

private:
  WallMesh mesh_;
  WallCoverage coverage_;
  CentrelineSegment line_;
  SeenRule rule_;
};

}  // namespace endocast::viewer
