#include "fly_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace endocast::viewer {

namespace {
constexpr double degrees = 3.14159265358979323846 / 180.0;

glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double radians) {
  const glm::dvec3 k = glm::normalize(axis);
  return v * std::cos(radians) + glm::cross(k, v) * std::sin(radians) + k * glm::dot(k, v) * (1 - std::cos(radians));
}
}  // namespace

void FlyCamera::set(const glm::dvec3& eye, const glm::dvec3& direction, const glm::dvec3& up) {
  eye_ = eye;
  forward_ = glm::normalize(direction);
  const glm::dvec3 r = glm::cross(forward_, up);
  up_ = glm::length(r) > 1e-9 ? glm::normalize(glm::cross(glm::normalize(r), forward_)) : up_;
}

glm::dvec3 FlyCamera::right() const { return glm::normalize(glm::cross(forward_, up_)); }

Camera FlyCamera::camera(Camera::Model model, double fov_degrees) const {
  Camera c;
  c.eye = eye_, c.direction = forward_, c.up = up_, c.model = model, c.fov_degrees = fov_degrees;
  return c;
}

bool is_wall_hu(float hu, float hu_below, const WallRule& rule) {
  if (!(hu >= rule.iso_hu)) return false;  // air (and NaN: no wall to collide with)
  if (!rule.cleansing) return true;
  if (hu >= rule.second_iso_hu) return false;  // tagged fluid: the camera may dive into it
  return !(hu_below >= rule.second_iso_hu);    // right above fluid: the air-fluid layer
}

bool FlyCamera::move(const glm::dvec3& delta, double clearance, const IsWall& is_wall) {
  const double length = glm::length(delta);
  if (!(length > 0) || !std::isfinite(length)) return false;
  // free: no wall at the new position, nor at the clearance ahead or along any axis
  auto free = [&](const glm::dvec3& d) {
    const double l = glm::length(d);
    if (l < 1e-12) return false;
    const glm::dvec3 to = eye_ + d;
    if (is_wall(to) || is_wall(to + d * (clearance / l))) return false;
    for (int a = 0; a < 3; ++a)
      for (double s : {-clearance, clearance}) {
        glm::dvec3 o(0.0);
        o[a] = s;
        if (is_wall(to + o)) return false;
      }
    return true;
  };
  if (free(delta)) return eye_ += delta, true;
  // slide: find the wall's direction by probing around the blocked point, drop that component
  const glm::dvec3 ahead = delta / length;
  glm::dvec3 wall(0.0);
  const glm::dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const glm::dvec3 probe = eye_ + ahead * (clearance + length);
  for (const auto& a : axes)
    for (double s : {-1.0, 1.0}) wall += a * s * double(is_wall(probe + a * (s * (clearance + length))));
  if (glm::length(wall) < 1e-9) return false;
  wall = glm::normalize(wall);
  const glm::dvec3 slide = delta - wall * std::max(0.0, glm::dot(delta, wall));
  if (glm::length(slide) > 1e-9 && free(slide)) return eye_ += slide, true;
  return false;
}

void FlyCamera::turn(double yaw_degrees, double pitch_degrees) {
  forward_ = glm::normalize(rotate(forward_, up_, -yaw_degrees * degrees));
  const glm::dvec3 r = right();
  forward_ = glm::normalize(rotate(forward_, r, pitch_degrees * degrees));
  up_ = glm::normalize(glm::cross(r, forward_));
}

void FlyCamera::follow(const std::vector<glm::dvec3>& line, double s, double look_ahead) {
  if (line.size() < 2) return;
  auto at = [&](double arc) {
    arc = std::max(0.0, arc);
    for (std::size_t i = 1; i < line.size(); ++i) {
      const double l = glm::length(line[i] - line[i - 1]);
      if (arc <= l) return line[i - 1] + (line[i] - line[i - 1]) * (l > 0 ? arc / l : 0.0);
      arc -= l;
    }
    return line.back();
  };
  const glm::dvec3 eye = at(s), target = at(s + look_ahead);
  if (glm::length(target - eye) < 1e-6) return;
  const glm::dvec3 f = glm::normalize(target - eye);
  // parallel transport of up: the old up made orthogonal to the new direction
  glm::dvec3 u = up_ - f * glm::dot(up_, f);
  if (glm::length(u) < 1e-6) u = glm::cross(right(), f);
  eye_ = eye, forward_ = f, up_ = glm::normalize(u);
}

std::vector<glm::dvec3> visit_path(const glm::dvec3& from, const std::vector<glm::dvec3>& line, double from_s, double to_s,
                                   const glm::dvec3& eye) {
  std::vector<glm::dvec3> path{from};
  auto add = [&](const glm::dvec3& p) {
    if (glm::length(p - path.back()) >= 0.1) path.push_back(p);
  };
  std::vector<double> arc(line.size(), 0.0);
  for (std::size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + glm::length(line[i] - line[i - 1]);
  auto point_at = [&](double s) {
    for (std::size_t i = 1; i < line.size(); ++i)
      if (s <= arc[i]) {
        const double l = arc[i] - arc[i - 1];
        return line[i - 1] + (line[i] - line[i - 1]) * (l > 0 ? (s - arc[i - 1]) / l : 0.0);
      }
    return line.back();
  };
  if (line.size() >= 2) {
    add(point_at(from_s));
    if (to_s >= from_s) {
      for (std::size_t i = 0; i < line.size(); ++i)
        if (arc[i] > from_s && arc[i] < to_s) add(line[i]);
    } else {
      for (std::size_t i = line.size(); i-- > 0;)
        if (arc[i] < from_s && arc[i] > to_s) add(line[i]);
    }
    add(point_at(to_s));
  }
  add(eye);
  return path;
}

double FlyCamera::nearest_arc_length(const std::vector<glm::dvec3>& line) const {
  double best = std::numeric_limits<double>::infinity(), best_s = 0, s = 0;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const glm::dvec3 a = line[i - 1], d = line[i] - a;
    const double l2 = glm::dot(d, d);
    const double u = l2 > 0 ? std::clamp(glm::dot(eye_ - a, d) / l2, 0.0, 1.0) : 0.0;
    const double dist = glm::length(a + d * u - eye_);
    if (dist < best) best = dist, best_s = s + u * std::sqrt(l2);
    s += std::sqrt(l2);
  }
  return best_s;
}

}  // namespace endocast::viewer
