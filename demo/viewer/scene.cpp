#include "scene.hpp"

#include <endocast/cleanse/cleansed_volume.hpp>
#include "messages.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <endocast/analysis/centreline.hpp>
#include <endocast/error.hpp>
#include <endocast/io/detail/file_io.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <variant>

namespace endocast::viewer {

FlyCamera find_start(const RayPass& rays, float iso_hu) {
  const Geometry& g = rays.geometry();
  const glm::dvec3 hi = glm::dvec3(g.size) - 1.0;
  const glm::dvec3 centre = g.index_to_world(hi * 0.5);
  double best = std::numeric_limits<double>::infinity();
  glm::dvec3 start = centre;
  const double step = 8;
  for (double z = 4; z < hi.z - 4; z += step)
    for (double y = 4; y < hi.y - 4; y += step)
      for (double x = 4; x < hi.x - 4; x += step) {
        const glm::dvec3 w = g.index_to_world({x, y, z});
        const double d = glm::length(w - centre);
        if (d >= best || !(rays.hu(w) < iso_hu - 300)) continue;
        bool open = true;
        for (int a = 0; a < 3 && open; ++a)
          for (double s : {-5.0, 5.0}) {
            glm::dvec3 o(0.0);
            o[a] = s;
            open = open && rays.hu(w + o) < iso_hu;
          }
        if (open) best = d, start = w;
      }
  return FlyCamera(start, {0, 0, 1}, {0, 1, 0});
}

Scene::Scene(cli::Input input, Settings s, const StartPose& start) : settings(s), input_(std::move(input)) {
  rays = make_ray_pass(input_.volume);
  frames = std::make_unique<FrameRenderer>(*rays);
  if (input_.phantom) {
    centreline_ = input_.phantom->centreline_polyline();
    centreline_length_ = input_.phantom->centreline_length();
  }
  if (input_.gravity) {  // a property of the scan, not a preference: it wins over the settings file
    const glm::dvec3 g = *input_.gravity;
    settings.gravity_x = float(g.x), settings.gravity_y = float(g.y), settings.gravity_z = float(g.z);
  }
  if (start.eye) {
    if (!start.look && !start.look_at) throw Error("camera", "--eye needs --look or --look-at");
    const glm::dvec3 along = start.look ? *start.look : *start.look_at - *start.eye;
    if (!(glm::length(along) > 1e-9)) throw Error("camera", "--look-at is the eye itself: there is no direction to look");
    const glm::dvec3 gravity(settings.gravity_x, settings.gravity_y, settings.gravity_z);
    camera.set(*start.eye, along, start.up.value_or(up_against_gravity(gravity, along)));  // fluid at the bottom
    const Geometry& g = rays->geometry();
    if (!g.contains_index(g.world_to_index(*start.eye)))
      throw Error("camera", "the eye lies outside the volume; put it inside the colon");
  } else if (input_.phantom) {
    const int n = start.pose.value_or(0);
    if (!reset_to_pose(n))
      throw Error("camera", "there is no pose " + std::to_string(n) + " (the phantom has 0.." + std::to_string(pose_count() - 1) + ")");
  } else {
    if (start.pose) throw Error("camera", "--pose needs the phantom; give a file's camera with --eye and --look");
    // a file: start on its lumen's centreline, near one end, looking along it
    const Centreline line = std::visit([](const auto& v) { return find_centreline(v); }, input_.volume);
    if (!line.segments.empty() && line.segments.front().points_mm.size() >= 2) {
      centreline_ = line.segments.front().points_mm;
      centreline_length_ = line.segments.front().length_mm;
      const auto [eye, along] = line.segments.front().at(0.05);
      glm::dvec3 up = -glm::dvec3(settings.gravity_x, settings.gravity_y, settings.gravity_z);
      up -= along * glm::dot(up, along);
      if (glm::length(up) < 1e-6) up = std::abs(along.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
      camera.set(eye, along, glm::normalize(up));
    } else {
      cli::print_message("warning: %s: no colon lumen found for a centreline (%s); starting at the widest open air\n",
                   input_.name.c_str(), line.note.c_str());
      camera = find_start(*rays, float(rays->resolve(settings.render_params()).iso_hu));
    }
  }
}

bool Scene::reset_to_pose(int n) {
  if (n < 0 || n >= pose_count()) return false;
  const CameraPose& p = input_.phantom->poses()[std::size_t(n)];
  camera.set(p.position, p.direction, p.up);
  pose = n;
  return true;
}

bool Scene::is_wall(const glm::dvec3& p) const {
  const Geometry& g = rays->geometry();
  if (!g.contains_index(g.world_to_index(p))) return true;  // the volume's box is a wall too
  glm::dvec3 down(settings.gravity_x, settings.gravity_y, settings.gravity_z);
  down = glm::length(down) > 0 ? glm::normalize(down) : down;
  const RenderParams q = rays->resolve(settings.render_params());  // the thresholds the ray program uses
  const WallRule rule{float(q.iso_hu), float(q.second_iso_hu), settings.cleansing};
  return is_wall_hu(rays->hu(p), rays->hu(p + down * (1.5 * rays->geometry().spacing.y)), rule);
}

std::string Scene::eye_problem() const {
  const RenderParams q = rays->resolve(settings.render_params());
  const glm::dvec3 eye = camera.eye();
  if (!rays->geometry().contains_index(rays->geometry().world_to_index(eye))) return {};
  const double hu = rays->hu(eye);
  const bool in_fluid = settings.cleansing && hu >= q.second_iso_hu;
  if (!(hu >= q.iso_hu) || in_fluid) return {};
  char text[256];
  std::snprintf(text, sizeof text,
                "the eye lies in tissue (%.0f HU there, at or above the wall's threshold %.0f HU): the picture shows no "
                "lumen; move it into the colon (key N: the next pose, Space: the flight along the centreline)",
                hu, q.iso_hu);
  return text;
}

bool Scene::move(const glm::dvec3& delta) {
  return camera.move(delta, settings.clearance_mm, [this](const glm::dvec3& p) { return is_wall(p); });
}

RenderParams Scene::resolved_params() const {
  RenderParams q = rays->resolve(settings.render_params());
  q.gravity = glm::dvec3(settings.gravity_x, settings.gravity_y, settings.gravity_z);
  return q;
}

bool Scene::wall_from_centreline(std::string& why) const {
  if (has_centreline()) return true;
  why = "no centreline to grow the wall from";
  return false;
}

bool Scene::track_seen(std::string& why) {
  if (seen_) return true;
  if (!wall_from_centreline(why)) return false;
  try {
    seen_ = std::make_unique<SeenWall>(input_.volume, resolved_params(), centreline_);
  } catch (const Error& e) {
    why = e.what();
    return false;
  }
  const WallCoverage::UnseenGrid grid = seen_->unseen_grid();
  frames->set_unseen(&grid);
  return true;
}

bool Scene::prepare_cleansed_plane(std::string& summary) {
  summary.clear();
  if (!settings.mpr_plane || !settings.mpr_cleansed || (cleansed_tried_ && cleansed_problem_.empty())) return true;
  if (cleansed_tried_) {
    summary = cleansed_problem_;
    return false;
  }
  cleansed_tried_ = true;
  try {
    CleanseParams c = CleanseParams::like(resolved_params());
    c.extra_seeds = centreline_;
    c.extra_seeds.push_back(camera.eye());  // those in tissue or outside are passed over
    std::visit(
        [&](const auto& v) {
          const auto out = cleanse_volume(v, c);
          std::vector<float> hu(std::size_t(out.volume.voxel_count()));
          const Rescale r = out.volume.rescale();
          for (std::size_t k = 0; k < hu.size(); ++k) hu[k] = float(r.to_hu(double(out.volume.data()[k])));
          frames->set_mpr_volume(hu);
          summary = out.note.empty() ? "MPR plane: the cleansed volume (" + std::to_string(out.tagged) + " tagged voxels, " +
                                           std::to_string(out.layer) + " of the air-fluid layer and " + std::to_string(out.wall) +
                                           " of the wall under them changed)"
                                     : "MPR plane: nothing cleansed: " + out.note;
        },
        input_.volume);
  } catch (const Error& e) {
    cleansed_problem_ = std::string("MPR plane: no cleansed volume: ") + e.what();
    summary = cleansed_problem_;
    return false;
  }
  return true;
}

void Scene::mark_seen(const Camera& c, bool refresh_tint) {
  if (!seen_) return;
  seen_->mark(frames->read_gbuffers(), c);
  if (!refresh_tint) return;
  const WallCoverage::UnseenGrid grid = seen_->unseen_grid();
  frames->set_unseen(&grid);
}

bool Scene::visit_next_unseen(WallPatch* which, bool fly_there) {
  if (!seen_) return false;
  Camera lens = current_camera();
  const glm::dvec3 gravity(settings.gravity_x, settings.gravity_y, settings.gravity_z);
  WallPatch patch;
  auto free_lumen = [this](const glm::dvec3& from, const glm::dvec3& direction) {
    double s = 0.5;  // from just off the wall, in half-millimetre steps, until the next wall
    while (s < 60.0 && !is_wall(from + direction * s)) s += 0.5;
    return s - 0.5;
  };
  const auto visit =
      seen_->next_unseen(camera.nearest_arc_length(centreline_), flight_direction_, lens, gravity, free_lumen, 100.0, &patch);
  if (which) *which = patch;
  if (!visit) return false;
  fly_to(*visit, patch.arc_mm, fly_there);
  return true;
}

void Scene::fly_to(const Camera& target, double arc_mm, bool fly_there) {
  pose = -1;
  if (!fly_there || !has_centreline() || !std::isfinite(arc_mm)) {
    visit_path_.clear();
    camera.set(target.eye, target.direction, target.up);
    return;
  }
  visit_path_ = visit_path(camera.eye(), centreline_, camera.nearest_arc_length(centreline_), arc_mm, target.eye);
  visit_length_ = 0;
  for (std::size_t i = 1; i < visit_path_.size(); ++i) visit_length_ += glm::length(visit_path_[i] - visit_path_[i - 1]);
  visit_s_ = 0;
  visit_target_ = target;
  if (visit_path_.size() < 2) visit_path_.clear(), camera.set(target.eye, target.direction, target.up);
}

bool Scene::find_polyps(std::string& why) {
  if (polyps_found_) return true;
  if (!wall_from_centreline(why)) return false;
  try {
    ExtractionParams x = ExtractionParams::like(resolved_params());
    x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    x.extra_seeds = centreline_;
    Centreline line;
    line.segments.emplace_back();
    line.segments.back().points_mm = centreline_;
    const WallMesh mesh = std::visit([&](const auto& v) { return extract_wall(v, x); }, input_.volume);
    polyps_ = std::visit([&](const auto& v) { return find_polyp_candidates(mesh, v, line); }, input_.volume);
  } catch (const Error& e) {
    why = e.what();
    return false;
  }
  verdicts_.assign(polyps_.size(), 0);
  polyps_found_ = true;
  return true;
}

bool Scene::visit_polyp(std::size_t k, bool fly_there) {
  if (k >= polyps_.size()) return false;
  const PolypCandidate& c = polyps_[k];
  const glm::dvec3 n = glm::length(c.normal) > 0 ? c.normal : -camera.forward();
  const glm::dvec3 top = c.centre_mm + n * (0.5 * c.height_mm);
  double free = 0.5;  // from just off the lesion along its normal, in half-millimetre steps
  while (free < 20.0 && !is_wall(top + n * (free + 0.5))) free += 0.5;
  const double back = std::max(2.0, std::min(free - 1.0, 4.0 + 1.5 * c.diameter_mm));
  const glm::dvec3 direction = -n;
  Camera target = current_camera();
  target.eye = top + n * back;
  target.direction = direction;
  target.up = up_against_gravity(glm::dvec3(settings.gravity_x, settings.gravity_y, settings.gravity_z), direction);
  fly_to(target, c.arc_mm, fly_there);
  return true;
}

std::filesystem::path Scene::findings_path() const {
  if (!findings_path_.empty()) return findings_path_;
  if (input_.phantom) return "phantom.findings.json";
  std::filesystem::path p(input_.name);
  while (!p.empty() && !p.has_filename()) p = p.parent_path();  // a folder given with a trailing slash
  return p.string() + ".findings.json";
}

void Scene::record_verdict(std::size_t k, bool accepted) {
  if (k >= polyps_.size()) throw Error("findings", "there is no candidate " + std::to_string(k + 1));
  verdicts_[k] = accepted ? 1 : -1;
  detail::JsonWriter j;
  j.object_begin();
  j.field("scan", input_.name);
  j.field("frame", std::string("LPS"));
  j.objects("candidates", std::vector<std::size_t>([&] {
              std::vector<std::size_t> all(polyps_.size());
              for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
              return all;
            }()),
            [&](std::size_t i) {
              const PolypCandidate& c = polyps_[i];
              j.field("candidate", double(i + 1));
              j.field("verdict", std::string(verdicts_[i] > 0 ? "accepted" : verdicts_[i] < 0 ? "rejected" : "open"));
              detail::write_polyp_candidate_fields(j, c);
            });
  j.object_end();
  detail::AtomicOutputFile f(findings_path());
  f.write(j.str() + "\n");
  f.close();
  f.commit();
}

bool Scene::advance_visit(double dt) {
  if (visit_path_.empty()) return false;
  visit_s_ += std::max(60.0, visit_length_ / 2.5) * dt;
  const double left = visit_length_ - visit_s_;
  if (left <= 0.5) {
    camera.set(visit_target_.eye, visit_target_.direction, visit_target_.up);
    visit_path_.clear();
    return true;
  }
  camera.follow(visit_path_, visit_s_, 8.0);
  if (left < 15.0) {  // turn towards the patch over the last 15 mm
    const double w = 1.0 - left / 15.0;
    const glm::dvec3 d = glm::normalize(camera.forward() * (1.0 - w) + visit_target_.direction * w);
    camera.set(camera.eye(), d, up_against_gravity(glm::dvec3(settings.gravity_x, settings.gravity_y, settings.gravity_z), d));
  }
  return true;
}

bool Scene::fly(double dt) {
  if (!has_centreline()) return false;
  flight_s_ = advance_flight(flight_s_, flight_direction_, centreline_length_, settings.flight_speed_mm_s * dt);
  camera.follow(centreline_, flight_s_, 8.0 * flight_direction_);
  pose = -1;
  return true;
}

std::vector<Scene::PolypMark> Scene::polyp_marks(const Camera& lens, std::uint32_t width, std::uint32_t height) const {
  std::vector<PolypMark> marks;
  const Camera::Basis frame = lens.basis();
  for (std::size_t k = 0; k < polyps_.size(); ++k) {
    const PolypCandidate& c = polyps_[k];
    const glm::dvec3 top = c.centre_mm + c.normal * (0.5 * c.height_mm + 0.5);
    const auto at = lens.project(top, width, height, frame);
    if (!at) continue;
    const glm::dvec3 to = top - lens.eye;
    const double far = glm::length(to);
    bool hidden = false;  // a wall between the eye and the lesion
    for (double s = 0.5; s < far - 1.0 && !hidden; s += 0.5) hidden = is_wall(lens.eye + to * (s / far));
    if (hidden) continue;
    const auto side = lens.project(top + frame.r * (0.5 * c.diameter_mm), width, height, frame);
    const double r = side ? glm::length(*side - *at) : 0.0;
    marks.push_back({*at, std::max(6.0, r), k, verdict(k)});
  }
  return marks;
}

void print_polyp_candidates(const Scene& scene) {
  const auto& list = scene.polyp_candidates();
  std::printf("polyps: %zu candidate%s\n", list.size(), list.size() == 1 ? "" : "s");
  for (std::size_t k = 0; k < list.size(); ++k) {
    const PolypCandidate& c = list[k];
    std::printf("  %2zu  score %.2f  %4.1f mm, %4.1f mm high, arc %.0f mm%s%s\n", k + 1, c.score, c.diameter_mm, c.height_mm, c.arc_mm,
                c.under_fluid ? ", under fluid" : c.at_fluid_line ? ", at the fluid line" : "",
                c.near_resolution ? ", a head smaller than the scan resolves" : "");
  }
}

void draw_polyp_marks(std::vector<std::uint8_t>& rgb, std::uint32_t width, std::uint32_t height,
                      const std::vector<Scene::PolypMark>& marks) {
  for (const Scene::PolypMark& m : marks) {
    const std::uint8_t colour[3] = {std::uint8_t(m.verdict < 0 ? 230 : m.verdict > 0 ? 40 : 255),
                                    std::uint8_t(m.verdict < 0 ? 40 : m.verdict > 0 ? 220 : 220), 40};
    const int x0 = int(std::floor(m.pixel.x - m.radius_px - 2)), x1 = int(std::ceil(m.pixel.x + m.radius_px + 2));
    const int y0 = int(std::floor(m.pixel.y - m.radius_px - 2)), y1 = int(std::ceil(m.pixel.y + m.radius_px + 2));
    for (int y = std::max(0, y0); y <= std::min(int(height) - 1, y1); ++y)
      for (int x = std::max(0, x0); x <= std::min(int(width) - 1, x1); ++x) {
        const double d = std::hypot(x + 0.5 - m.pixel.x, y + 0.5 - m.pixel.y);
        if (std::abs(d - m.radius_px) > 1.2) continue;
        std::uint8_t* p = &rgb[(std::size_t(y) * width + std::size_t(x)) * 3];
        for (int c = 0; c < 3; ++c) p[c] = colour[c];
      }
  }
}

}  // namespace endocast::viewer
