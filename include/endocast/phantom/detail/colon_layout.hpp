#pragma once
// The whole colon of the `colon` presets (docs/phantom.md, "The whole colon"): its centreline as a
// natural cubic spline through an anatomical layout, local displacements that make three pairs of
// loops touch at a stated gap, the lumen radius along it and the collapsed segment. Model frame
// (phantom.hpp): x towards the patient's left, y anterior, z superior, mm. Include phantom.hpp.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace endocast::detail {

/// One natural cubic spline per component through knots at chord-length parameters.
class NaturalSpline4 {
public:
  NaturalSpline4() = default;
  explicit NaturalSpline4(const std::vector<glm::dvec4>& points) : y_(points) {
    const std::size_t n = points.size();
    u_.assign(n, 0.0);
    for (std::size_t i = 1; i < n; ++i) u_[i] = u_[i - 1] + glm::length(glm::dvec3(points[i] - points[i - 1]));
    m_.assign(n, glm::dvec4(0.0));
    // tridiagonal system for the second derivatives, zero at both ends (Thomas algorithm)
    std::vector<double> c(n, 0.0);
    std::vector<glm::dvec4> d(n, glm::dvec4(0.0));
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const double h0 = u_[i] - u_[i - 1], h1 = u_[i + 1] - u_[i];
      const glm::dvec4 r = 6.0 * ((y_[i + 1] - y_[i]) / h1 - (y_[i] - y_[i - 1]) / h0);
      const double b = 2.0 * (h0 + h1) - h0 * c[i - 1];
      c[i] = h1 / b;
      d[i] = (r - h0 * d[i - 1]) / b;
    }
    for (std::size_t i = n - 2; i >= 1; --i) m_[i] = d[i] - c[i] * m_[i + 1];
  }
  [[nodiscard]] double length() const noexcept { return u_.back(); }
  [[nodiscard]] double knot(std::size_t i) const noexcept { return u_[i]; }
  /// Value and first and second derivatives with respect to the chord parameter u.
  void evaluate(double u, glm::dvec4& v, glm::dvec4& d1, glm::dvec4& d2) const noexcept {
    u = std::clamp(u, 0.0, u_.back());
    const std::size_t i = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(u_.begin(), u_.end(), u) - u_.begin()) - 1, u_.size() - 2);
    const double h = u_[i + 1] - u_[i], a = (u_[i + 1] - u) / h, b = (u - u_[i]) / h;
    v = a * y_[i] + b * y_[i + 1] + ((a * a * a - a) * m_[i] + (b * b * b - b) * m_[i + 1]) * (h * h / 6.0);
    d1 = (y_[i + 1] - y_[i]) / h + (-(3 * a * a - 1) * m_[i] + (3 * b * b - 1) * m_[i + 1]) * (h / 6.0);
    d2 = a * m_[i] + b * m_[i + 1];
  }

private:
  std::vector<glm::dvec4> y_, m_;
  std::vector<double> u_;
};

/// The whole colon's centreline x(t), t in [0, 1] from the anal verge to the caecal pole, and the
/// lumen radius r(t).
class ColonLayout {
public:
  /// A local displacement of the centreline: v * (1 - x^2)^3 with x = (t - t0) / half_width.
  struct Displacement {
    double t0 = 0, half_width = 1;
    glm::dvec3 v{0.0};
  };
  /// Where a segment of the colon ends, as an index into `knots()` (rectum first).
  struct SegmentEnd {
    const char* name;
    std::size_t knot;
  };

  /// The layout in LPS millimetres relative to the body's axis (x patient's left, y posterior,
  /// z superior) and the lumen radius: a colon of about 1.55 m (docs/phantom.md).
  static const std::vector<glm::dvec4>& anatomy() {
    static const std::vector<glm::dvec4> points{
        // rectum, from the anal verge
        {0, 42, 18, 7}, {0, 48, 42, 20}, {2, 52, 72, 24}, {6, 46, 102, 18},
        // sigmoid loops
        {-18, 22, 122, 13}, {-44, -6, 118, 13}, {-42, -36, 140, 12}, {-30, -56, 170, 12}, {-6, -64, 186, 12},
        {16, -56, 170, 12}, {28, -36, 140, 12}, {46, -14, 108, 12}, {60, 14, 128, 14}, {72, 38, 165, 15},
        // descending colon, up the left flank
        {100, 52, 205, 16}, {112, 56, 260, 16}, {112, 52, 320, 16}, {108, 46, 372, 17},
        // splenic flexure, high under the left lung base
        {114, 38, 404, 17}, {108, 10, 436, 17}, {90, -22, 408, 18},
        // transverse colon, anterior, sagging low
        {60, -48, 320, 21}, {30, -74, 262, 22}, {-14, -86, 228, 20}, {-58, -70, 272, 22},
        // hepatic flexure
        {-94, -32, 336, 22}, {-114, -6, 400, 19}, {-130, 26, 382, 21},
        // ascending colon, down the right flank
        {-126, 32, 310, 23}, {-120, 26, 245, 24},
        // caecum
        {-112, 12, 196, 26}, {-106, 0, 170, 26}};
    return points;
  }
  static const std::array<SegmentEnd, 8>& segment_ends() {
    static const std::array<SegmentEnd, 8> ends{{{"rectum", 3},
                                                 {"sigmoid", 13},
                                                 {"descending", 17},
                                                 {"splenic_flexure", 20},
                                                 {"transverse", 25},
                                                 {"hepatic_flexure", 27},
                                                 {"ascending", 29},
                                                 {"caecum", 31}}};
    return ends;
  }

  ColonLayout() = default;
  /// `mid`: the body's axis in the model frame (x, y; z unused).
  explicit ColonLayout(const glm::dvec3& mid) {
    std::vector<glm::dvec4> model;
    for (const glm::dvec4& a : anatomy()) model.emplace_back(mid.x + a.x, mid.y - a.y, a.z, a.w);
    spline_ = NaturalSpline4(model);
  }

  [[nodiscard]] double parameter_length() const noexcept { return spline_.length(); }
  [[nodiscard]] double knot_t(std::size_t i) const noexcept { return spline_.knot(i) / spline_.length(); }

  [[nodiscard]] glm::dvec3 curve(double t) const noexcept { return eval(t, 0); }
  [[nodiscard]] glm::dvec3 curve_d1(double t) const noexcept { return eval(t, 1); }
  [[nodiscard]] glm::dvec3 curve_d2(double t) const noexcept { return eval(t, 2); }
  [[nodiscard]] double radius(double t) const noexcept { return radius_eval(t, 0); }
  [[nodiscard]] double radius_d1(double t) const noexcept { return radius_eval(t, 1); }

  std::vector<Displacement>& displacements() noexcept { return displacements_; }

private:
  [[nodiscard]] glm::dvec3 eval(double t, int order) const noexcept {
    const double L = spline_.length();
    glm::dvec4 v, d1, d2;
    spline_.evaluate(t * L, v, d1, d2);
    glm::dvec3 out = order == 0 ? glm::dvec3(v) : order == 1 ? glm::dvec3(d1) * L : glm::dvec3(d2) * (L * L);
    for (const Displacement& d : displacements_) {
      const double x = (t - d.t0) / d.half_width;
      if (std::abs(x) >= 1.0) continue;
      const double q = 1.0 - x * x;
      const double w = order == 0   ? q * q * q
                       : order == 1 ? -6.0 * x * q * q / d.half_width
                                    : -6.0 * q * (1.0 - 5.0 * x * x) / (d.half_width * d.half_width);
      out += d.v * w;
    }
    return out;
  }
  [[nodiscard]] double radius_eval(double t, int order) const noexcept {
    const double L = spline_.length();
    glm::dvec4 v, d1, d2;
    spline_.evaluate(t * L, v, d1, d2);
    return order == 0 ? v.w : d1.w * L;
  }

  NaturalSpline4 spline_;
  std::vector<Displacement> displacements_;
};

}  // namespace endocast::detail
