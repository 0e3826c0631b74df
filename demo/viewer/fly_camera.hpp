#pragma once
// The flying camera: keyboard flight with collision avoidance, mouse look, and the automatic
// flight along a centreline. World frame, mm. Knows the volume only through a function that
// tells whether a point is wall (so it is tested without a volume or a GL context).

#include <functional>
#include <vector>

#include <glm/vec3.hpp>

#include <endocast/render/camera.hpp>

namespace endocast::viewer {

/// What counts as wall for the camera: tissue between the two thresholds. With cleansing the
/// tagged fluid is no wall, and neither is the thin air-fluid partial-volume layer, recognised
/// by fluid just below it (`hu_below`: the field a little along gravity).
struct WallRule {
  float iso_hu = -500, second_iso_hu = 300;
  bool cleansing = true;
};
bool is_wall_hu(float hu, float hu_below, const WallRule& rule);

/// One step of the automatic flight both ways along a path `length` mm long: `s` moves by `ds`
/// mm in `direction` (+1 along the path, -1 back) and turns round 5 mm from the start and 10 mm
/// from the end (the antegrade flight, then the retrograde one, and again). Returns the new s.
inline double advance_flight(double s, double& direction, double length, double ds) {
  s += direction * ds;
  if (s > length - 10) s = length - 10, direction = -1;
  if (s < 5) s = 5, direction = 1;
  return s;
}

/// The way to a visit: from `from` to the polyline point at arc `from_s`, along `line` to arc
/// `to_s` (either way), then straight to `eye`, as one polyline (points closer than 0.1 mm to the
/// previous one left out). The camera flies it through the lumen instead of jumping.
std::vector<glm::dvec3> visit_path(const glm::dvec3& from, const std::vector<glm::dvec3>& line, double from_s, double to_s,
                                   const glm::dvec3& eye);

class FlyCamera {
public:
  using IsWall = std::function<bool(const glm::dvec3&)>;

  FlyCamera() = default;
  FlyCamera(const glm::dvec3& eye, const glm::dvec3& direction, const glm::dvec3& up) { set(eye, direction, up); }
  void set(const glm::dvec3& eye, const glm::dvec3& direction, const glm::dvec3& up);

  /// Moves by `delta` (world mm) unless the new position is wall or has wall within
  /// `clearance` ahead or along an axis; then slides along the wall (drops the part of the move
  /// towards it), or stays. Non-finite or zero moves are ignored. Returns whether the eye moved.
  bool move(const glm::dvec3& delta, double clearance, const IsWall& is_wall);
  /// Turns by yaw about up and pitch about right (degrees). There is no world up inside a
  /// colon: the frame turns freely and stays orthonormal.
  void turn(double yaw_degrees, double pitch_degrees);

  /// Follows a polyline (e.g. the phantom's centreline) at arc length s (mm, clamped to the
  /// line), looking `look_ahead` mm ahead; up is carried along (parallel transport).
  void follow(const std::vector<glm::dvec3>& line, double s, double look_ahead = 8.0);
  /// Arc length of the polyline point closest to the eye (to start a flight where one is).
  [[nodiscard]] double nearest_arc_length(const std::vector<glm::dvec3>& line) const;

  [[nodiscard]] const glm::dvec3& eye() const noexcept { return eye_; }
  [[nodiscard]] const glm::dvec3& forward() const noexcept { return forward_; }
  [[nodiscard]] const glm::dvec3& up() const noexcept { return up_; }
  [[nodiscard]] glm::dvec3 right() const;
  [[nodiscard]] Camera camera(Camera::Model model, double fov_degrees) const;

private:
  glm::dvec3 eye_{0.0}, forward_{0.0, 0.0, 1.0}, up_{0.0, 1.0, 0.0};
};

}  // namespace endocast::viewer
