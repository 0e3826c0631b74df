#pragma once
/// @file camera.hpp
/// @brief Cameras inside the volume: pinhole and equidistant fisheye (up to 180 degrees, as an
/// endoscope). World frame, mm. Rays start at the eye.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "../error.hpp"

namespace endocast {

/// A camera: eye position, view direction and up (world mm, unit vectors), projection model and
/// field of view across the image height (pinhole) or the image circle (fisheye).
struct Camera {
  enum class Model : std::uint8_t { Pinhole, Fisheye };
  glm::dvec3 eye{0.0};
  glm::dvec3 direction{0.0, 0.0, 1.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  Model model = Model::Fisheye;
  double fov_degrees = 120.0;  ///< pinhole: vertical, < 179; fisheye: diameter of the circle, <= 180

  /// Throws `Error` for non-finite or degenerate values.
  void validate() const {
    auto finite = [](const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
    if (!finite(eye) || !finite(direction) || !finite(up)) throw Error("camera", "eye, direction and up must be finite");
    if (glm::length(direction) < 1e-9) throw Error("camera", "view direction is zero");
    if (glm::length(glm::cross(direction, up)) < 1e-9 * glm::length(direction) * glm::length(up))
      throw Error("camera", "up is parallel to the view direction");
    const double max_fov = model == Model::Pinhole ? 179.0 : 180.0;
    if (!(fov_degrees > 0 && fov_degrees <= max_fov))
      throw Error("camera", "field of view must be in (0, " + std::to_string(int(max_fov)) + "] degrees");
  }

  /// Unit world direction of the ray through pixel centre (x + 0.5, y + 0.5) of a width x height
  /// image (row 0 at the top), or nothing outside a fisheye's image circle.
  [[nodiscard]] std::optional<glm::dvec3> ray(std::uint32_t x, std::uint32_t y, std::uint32_t width,
                                              std::uint32_t height) const noexcept {
    const glm::dvec3 f = glm::normalize(direction);
    const glm::dvec3 r = glm::normalize(glm::cross(f, up));
    const glm::dvec3 u = glm::cross(r, f);
    const double aspect = double(width) / double(height);
    const double sx = (2.0 * (x + 0.5) / width - 1.0) * aspect;  // square pixels
    const double sy = 1.0 - 2.0 * (y + 0.5) / height;
    const double half = 0.5 * fov_degrees * 3.14159265358979323846 / 180.0;
    if (model == Model::Pinhole) {
      const double s = std::tan(half);
      return glm::normalize(f + r * (sx * s) + u * (sy * s));
    }
    const double rho = std::sqrt(sx * sx + sy * sy);
    if (rho > 1.0) return std::nullopt;
    const double theta = rho * half;  // equidistant: angle proportional to the radius
    if (rho < 1e-12) return f;
    return glm::normalize(f * std::cos(theta) + (r * (sx / rho) + u * (sy / rho)) * std::sin(theta));
  }

  /// Where a world point lands in a width x height image, in pixel coordinates (pixel x's centre
  /// at x + 0.5, row 0 at the top): the inverse of `ray`. Nothing for a point at the eye, behind a
  /// pinhole, or outside a fisheye's field of view. The point may land outside the image.
  [[nodiscard]] std::optional<glm::dvec2> project(const glm::dvec3& world, std::uint32_t width,
                                                  std::uint32_t height) const noexcept {
    return project(world, width, height, basis());
  }
  /// The camera's orthonormal frame: forward, right and up as the image shows them.
  struct Basis {
    glm::dvec3 f, r, u;
  };
  [[nodiscard]] Basis basis() const noexcept {
    const glm::dvec3 f = glm::normalize(direction);
    const glm::dvec3 r = glm::normalize(glm::cross(f, up));
    return {f, r, glm::cross(r, f)};
  }
  /// `project` with the frame computed once (`basis()`), for many points.
  [[nodiscard]] std::optional<glm::dvec2> project(const glm::dvec3& world, std::uint32_t width, std::uint32_t height,
                                                  const Basis& frame) const noexcept {
    const glm::dvec3 &f = frame.f, &r = frame.r, &u = frame.u;
    const glm::dvec3 d = world - eye;
    const double x = glm::dot(d, r), y = glm::dot(d, u), z = glm::dot(d, f);
    const double aspect = double(width) / double(height);
    const double half = 0.5 * fov_degrees * 3.14159265358979323846 / 180.0;
    double sx = 0, sy = 0;
    if (model == Model::Pinhole) {
      if (!(z > 0)) return std::nullopt;
      const double s = std::tan(half);
      sx = x / (z * s), sy = y / (z * s);
    } else {
      const double lateral = std::sqrt(x * x + y * y);
      if (!(lateral > 0 || z > 0)) return std::nullopt;
      const double theta = std::atan2(lateral, z);
      if (theta > half) return std::nullopt;
      const double rho = theta / half;
      if (lateral > 0) sx = rho * x / lateral, sy = rho * y / lateral;
    }
    return glm::dvec2((sx / aspect + 1.0) * 0.5 * width, (1.0 - sy) * 0.5 * height);
  }
};

/// The camera's up vector against `gravity` (world), made orthogonal to the view `direction`:
/// fluid lies at the bottom of the picture. Unit length. Where the two are parallel (looking
/// straight down or up) it is any unit vector orthogonal to `direction`; a zero gravity is taken
/// as such a case too.
inline glm::dvec3 up_against_gravity(const glm::dvec3& gravity, const glm::dvec3& direction) noexcept {
  const glm::dvec3 d = glm::length(direction) > 0 ? glm::normalize(direction) : glm::dvec3(0, 0, 1);
  glm::dvec3 up = -gravity - d * glm::dot(-gravity, d);
  if (!(glm::length(up) > 1e-6 * std::max(1.0, glm::length(gravity))))
    up = glm::cross(d, std::abs(d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
  return glm::normalize(up);
}

}  // namespace endocast
