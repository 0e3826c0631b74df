#pragma once
// What the viewer shows: the volume (a file or the phantom), the ray pass over it, the camera
// with its poses and centreline, and the settings. Shared by the window and the headless path.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <endocast/mesh/polyp_candidates.hpp>
#include <endocast/phantom/phantom.hpp>

#include "input.hpp"
#include "fly_camera.hpp"
#include "frame_renderer.hpp"
#include "seen_wall.hpp"
#include "viewer_settings.hpp"

namespace endocast::viewer {

struct StartPose {
  std::optional<int> pose;                  // a phantom pose
  std::optional<glm::dvec3> eye, look, up;  // or an explicit camera: a direction to look along ...
  std::optional<glm::dvec3> look_at;         // ... or a point to look at
};

class Scene {
public:
  /// Needs a current GL context (uploads the volume). Throws `Error` for a camera outside the
  /// volume or a pose the input does not have.
  Scene(cli::Input input, Settings settings, const StartPose& start);

  /// Puts the camera at evaluation pose n (phantom only); false when there is no such pose.
  bool reset_to_pose(int n);
  /// Advances the automatic flight along the centreline by dt seconds, turning round at either
  /// end (antegrade to the caecum, then retrograde to the rectum, and again); false without one.
  bool fly(double dt);
  /// Flies the other way from here on (antegrade <-> retrograde).
  void reverse_flight() { flight_direction_ = -flight_direction_; }
  [[nodiscard]] bool flying_retrograde() const noexcept { return flight_direction_ < 0; }
  void start_flight() { flight_s_ = camera.nearest_arc_length(centreline_); }
  /// Moves the eye by delta (world mm) avoiding the wall.
  bool move(const glm::dvec3& delta);
  [[nodiscard]] bool has_centreline() const noexcept { return centreline_.size() >= 2; }
  [[nodiscard]] int pose_count() const noexcept { return input_.phantom ? int(input_.phantom->poses().size()) : 0; }
  [[nodiscard]] std::string pose_name(int n) const { return input_.phantom->poses()[std::size_t(n)].name; }
  [[nodiscard]] const std::string& name() const noexcept { return input_.name; }
  [[nodiscard]] Camera current_camera() const { return camera.camera(settings.camera_model(), settings.fov_degrees); }
  [[nodiscard]] bool is_wall(const glm::dvec3& p) const;
  /// Why the picture shows no lumen: the eye in tissue as the ray program decides it (the field
  /// at the eye at or above the wall's threshold and, when cleansing, below the fluid's), with
  /// what to do; empty when the eye is in air or fluid.
  [[nodiscard]] std::string eye_problem() const;

  /// Starts tracking what the frames show of the wall (builds the wall mesh from the centreline:
  /// seconds on a whole colon). False, with why, where there is no centreline or no wall.
  bool track_seen(std::string& why);
  [[nodiscard]] const SeenWall* seen_wall() const noexcept { return seen_.get(); }
  /// Makes the cleansed volume for the MPR plane (cleanse/cleansed_volume.hpp, as `endocast
  /// cleanse` makes it, with the viewer's thresholds and gravity; the lumen from the centreline
  /// and the eye) once the settings show it (mpr_plane and mpr_cleansed), and hands it to the
  /// frame renderer; `summary` says what it did the time it does it. False, with why, when it
  /// cannot be made (asked again, it answers the same without trying).
  bool prepare_cleansed_plane(std::string& summary);
  /// Marks what the last frame showed (its G-buffers read back) and hands the tint to the frame
  /// renderer; nothing while not tracking.
  void mark_seen(const Camera& camera, bool refresh_tint = true);
  /// Puts the camera at a visit of the next unseen patch of at least 100 mm^2 (ahead along the
  /// flight, else the largest): at once, or, with `fly_there`, by a flight along the centreline
  /// and then to the visit (`advance_visit`); false when there is none or nothing is tracked.
  /// `which` says which.
  bool visit_next_unseen(WallPatch* which = nullptr, bool fly_there = false);
  /// Advances the flight to a visit by dt seconds (at least 60 mm/s, at most 2.5 s in all);
  /// false when there is none.
  bool advance_visit(double dt);

  /// Finds the polyp candidates on the wall (mesh/polyp_candidates.hpp, as `endocast polyps`
  /// finds them: the wall from the centreline, the viewer's thresholds and gravity; seconds on a
  /// whole colon), once. False, with why, where there is no centreline or no wall.
  bool find_polyps(std::string& why);
  [[nodiscard]] const std::vector<PolypCandidate>& polyp_candidates() const noexcept { return polyps_; }
  /// Puts the camera in front of candidate k, looking at it along its normal from up to 20 mm
  /// off the wall (less where the lumen is narrower): at once, or, with `fly_there`, by a flight
  /// along the centreline as to an unseen patch (`advance_visit`). False without such a candidate.
  bool visit_polyp(std::size_t k, bool fly_there);
  /// The reader's verdict on candidate k: +1 accepted, -1 rejected, 0 none yet.
  [[nodiscard]] int verdict(std::size_t k) const { return k < verdicts_.size() ? verdicts_[k] : 0; }
  /// Records the verdict and writes every candidate with its verdict to `findings_path()` (JSON,
  /// through a temporary file). Throws `Error` when it cannot be written.
  void record_verdict(std::size_t k, bool accepted);
  /// Beside the scan: FILE.findings.json (a DICOM folder: FOLDER.findings.json), for the phantom
  /// phantom.findings.json in the current directory; or the path set.
  [[nodiscard]] std::filesystem::path findings_path() const;
  void set_findings_path(std::filesystem::path p) { findings_path_ = std::move(p); }
  /// Where the candidates the camera sees lie in a picture of width x height (pixels, row 0 at
  /// the top): those in front, within the lens and with no wall between the eye and them.
  struct PolypMark {
    glm::dvec2 pixel{0.0};
    double radius_px = 0;  // half the largest diameter, at least 6
    std::size_t candidate = 0;
    int verdict = 0;
  };
  [[nodiscard]] std::vector<PolypMark> polyp_marks(const Camera& lens, std::uint32_t width, std::uint32_t height) const;

  Settings settings;
  FlyCamera camera;
  int pose = -1;
  std::unique_ptr<RayPass> rays;
  std::unique_ptr<FrameRenderer> frames;

private:
  cli::Input input_;
  std::vector<glm::dvec3> centreline_;
  double flight_s_ = 0, centreline_length_ = 0;
  double flight_direction_ = 1;  // +1 along the centreline (from the rectum), -1 back
  std::unique_ptr<SeenWall> seen_;
  bool cleansed_tried_ = false;
  std::string cleansed_problem_;
  std::vector<glm::dvec3> visit_path_;  // empty: no flight to a visit
  double visit_s_ = 0, visit_length_ = 0;
  Camera visit_target_;
  bool polyps_found_ = false;
  std::vector<PolypCandidate> polyps_;
  std::vector<int> verdicts_;
  std::filesystem::path findings_path_;
  // the renderer's parameters resolved for this volume, with the viewer's gravity
  [[nodiscard]] RenderParams resolved_params() const;
  // false, with why, without a centreline to grow the wall from
  bool wall_from_centreline(std::string& why) const;
  // a flight to `target` through the centreline's point nearest `arc_mm`
  void fly_to(const Camera& target, double arc_mm, bool fly_there);
};

/// Prints the candidates, one line each (best first).
void print_polyp_candidates(const Scene& scene);
/// Draws the marks into an RGB picture (row 0 at the top): a ring per candidate, yellow while
/// open, green accepted, red rejected.
void draw_polyp_marks(std::vector<std::uint8_t>& rgb, std::uint32_t width, std::uint32_t height,
                      const std::vector<Scene::PolypMark>& marks);

/// A start for a volume without poses: the air point nearest the centre that has air 5 mm
/// around it, looking along +z; the centre when there is none.
FlyCamera find_start(const RayPass& rays, float iso_hu);

}  // namespace endocast::viewer
