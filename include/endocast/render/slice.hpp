#pragma once
/// @file slice.hpp
/// @brief Slices of a volume as 8-bit pictures with a window/level in HU: along an index axis
/// (`slice_image`), or in a patient plane, axial, coronal or sagittal, in the radiological
/// convention with orientation letters (`plane_image`), whatever order the file stores the
/// slices in.
///
/// Index-axis slices:
/// Pixels are square in millimetres (the smaller in-plane spacing; bilinear resampling), and
/// the picture is oriented so that +y (against the default gravity) points up:
/// axis z shows x across and y up; axis x shows z across and y up; axis y shows x across and
/// z up. NaN voxels show black.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "../error.hpp"
#include "../volume.hpp"

namespace endocast {

/// An index axis.
enum class Axis : std::uint8_t { X = 0, Y = 1, Z = 2 };

/// An 8-bit picture, rows top to bottom.
struct Image8 {
  std::uint32_t width = 0, height = 0;
  int channels = 1;
  std::vector<std::uint8_t> pixels;
};

/// The slice at integer `index` along `axis`, mapped through a window of `window` HU centred
/// at `level` HU (via the volume's rescale). Throws `Error` if index is outside the volume or
/// the window is not positive.
template <class V>
Image8 slice_image(const V& volume, Axis axis, std::uint64_t index, double window, double level) {
  const auto v = const_view(volume);
  const auto& g = v.geometry();
  const int a = static_cast<int>(axis);
  if (index >= g.size[a])
    throw Error("", "slice " + std::to_string(index) + " is outside the volume (axis has " +
                        std::to_string(g.size[a]) + " voxels)");
  if (!(window > 0) || !std::isfinite(level)) throw Error("", "window must be > 0 and level finite");
  const int across = axis == Axis::Z ? 0 : axis == Axis::X ? 2 : 0;
  const int upward = axis == Axis::Y ? 2 : 1;
  const double pixel = std::min(g.spacing[across], g.spacing[upward]);
  const auto w = static_cast<std::uint32_t>(std::max(1.0, std::floor(g.spacing[across] * double(g.size[across] - 1) / pixel) + 1));
  const auto h = static_cast<std::uint32_t>(std::max(1.0, std::floor(g.spacing[upward] * double(g.size[upward] - 1) / pixel) + 1));
  Image8 img{w, h, 1, std::vector<std::uint8_t>(std::size_t(w) * h)};
  const Rescale r = v.rescale();
  auto voxel = [&](std::uint64_t i, std::uint64_t j) {
    std::uint64_t idx[3];
    idx[a] = index, idx[across] = i, idx[upward] = j;
    return static_cast<double>(v(idx[0], idx[1], idx[2]));
  };
  for (std::uint32_t row = 0; row < h; ++row) {
    const double fj = std::min(double(g.size[upward] - 1), double(h - 1 - row) * pixel / g.spacing[upward]);
    const auto j0 = static_cast<std::uint64_t>(fj);
    const std::uint64_t j1 = std::min<std::uint64_t>(j0 + 1, g.size[upward] - 1);
    const double bj = fj - double(j0);
    for (std::uint32_t col = 0; col < w; ++col) {
      const double fi = std::min(double(g.size[across] - 1), double(col) * pixel / g.spacing[across]);
      const auto i0 = static_cast<std::uint64_t>(fi);
      const std::uint64_t i1 = std::min<std::uint64_t>(i0 + 1, g.size[across] - 1);
      const double bi = fi - double(i0);
      const double value = (1 - bj) * ((1 - bi) * voxel(i0, j0) + bi * voxel(i1, j0)) +
                           bj * ((1 - bi) * voxel(i0, j1) + bi * voxel(i1, j1));
      const double hu = r.to_hu(value);
      const double grey = std::isfinite(hu) ? std::clamp((hu - (level - 0.5 * window)) / window, 0.0, 1.0) : 0.0;
      img.pixels[std::size_t(row) * w + col] = static_cast<std::uint8_t>(std::lround(grey * 255.0));
    }
  }
  return img;
}

/// A patient plane.
enum class Plane : std::uint8_t { Axial, Coronal, Sagittal };

namespace detail {

// The radiological convention, in LPS: the screen's right and down as world directions.
// Axial: seen from the feet, the patient's right on the left, anterior up. Coronal: seen from
// the front, the patient's right on the left, superior up. Sagittal: seen from the patient's
// left, anterior on the left, superior up.
inline void plane_axes(Plane plane, glm::dvec3& right, glm::dvec3& down) {
  switch (plane) {
    case Plane::Axial: right = {1, 0, 0}, down = {0, 1, 0}; return;
    case Plane::Coronal: right = {1, 0, 0}, down = {0, 0, -1}; return;
    case Plane::Sagittal: right = {0, 1, 0}, down = {0, 0, -1}; return;
  }
}

// The letter of the side a world direction points to (L, P, S for +x, +y, +z).
inline char side_letter(const glm::dvec3& d) {
  const int a = std::abs(d.x) >= std::abs(d.y) && std::abs(d.x) >= std::abs(d.z) ? 0 : std::abs(d.y) >= std::abs(d.z) ? 1 : 2;
  static constexpr char plus[] = {'L', 'P', 'S'}, minus[] = {'R', 'A', 'I'};
  return d[a] > 0 ? plus[a] : minus[a];
}

// 5 x 7 glyphs of the six orientation letters, one row per byte (bit 4 the leftmost pixel).
inline const std::uint8_t* letter_glyph(char c) {
  static constexpr std::uint8_t L[7] = {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f};
  static constexpr std::uint8_t R[7] = {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11};
  static constexpr std::uint8_t A[7] = {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11};
  static constexpr std::uint8_t P[7] = {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10};
  static constexpr std::uint8_t S[7] = {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e};
  static constexpr std::uint8_t I[7] = {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e};
  switch (c) {
    case 'L': return L;
    case 'R': return R;
    case 'A': return A;
    case 'P': return P;
    case 'S': return S;
    default: return I;
  }
}

// Draws `c` with its top-left corner at (x0, y0), `scale` pixels per glyph pixel: white on a
// black outline one glyph pixel wide, so that it reads on bright bone and on black air alike.
inline void draw_letter(Image8& img, char c, int x0, int y0, int scale) {
  const std::uint8_t* g = letter_glyph(c);
  auto on = [g](int gx, int gy) { return gx >= 0 && gx < 5 && gy >= 0 && gy < 7 && (g[gy] >> (4 - gx) & 1); };
  for (int gy = -1; gy <= 7; ++gy)
    for (int gx = -1; gx <= 5; ++gx) {
      bool near = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) near = near || on(gx + dx, gy + dy);
      if (!near) continue;
      const std::uint8_t value = on(gx, gy) ? 255 : 0;
      for (int py = 0; py < scale; ++py)
        for (int px = 0; px < scale; ++px) {
          const int x = x0 + gx * scale + px, y = y0 + gy * scale + py;
          if (x >= 0 && y >= 0 && x < int(img.width) && y < int(img.height))
            img.pixels[std::size_t(y) * img.width + std::size_t(x)] = value;
        }
    }
}

}  // namespace detail

/// What `plane_image` drew: the picture, its pixel size, and the letters at its left, right,
/// top and bottom edges (the side of the patient each edge faces: "R", "L", "A", ...).
struct PlaneImage {
  Image8 image;
  double pixel_mm = 0;
  char left = 0, right = 0, top = 0, bottom = 0;
};

/// The `plane` (axial, coronal, sagittal: LPS world axes) through the world point `at_mm`, in
/// the radiological convention (axial and coronal show the patient's right on the picture's
/// left; sagittal shows anterior on the left; superior is up), covering the volume's whole
/// extent in that plane, `pixel_mm` per pixel (default, 0: the smallest spacing), trilinear in
/// the stored values, mapped through a window of `window` HU centred at `level` HU. Outside the
/// volume, and where a NaN voxel is used, black. The side letters are drawn at the middle of
/// each edge (`letters`). The volume's world is taken as LPS (a file without orientation: as
/// the readers take it). Throws `Error` for a window that is not positive, a point or pixel
/// that is not finite, a picture over 8192 pixels a side, or a point whose plane misses the
/// volume.
template <class V>
PlaneImage plane_image(const V& volume, Plane plane, const glm::dvec3& at_mm, double window, double level,
                       double pixel_mm = 0, bool letters = true) {
  const auto v = const_view(volume);
  const Geometry& g = v.geometry();
  if (!(window > 0) || !std::isfinite(level)) throw Error("", "window must be > 0 and level finite");
  if (!std::isfinite(at_mm.x) || !std::isfinite(at_mm.y) || !std::isfinite(at_mm.z)) throw Error("", "the slice's point is not finite");
  if (pixel_mm == 0) pixel_mm = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  if (!(pixel_mm > 0) || !std::isfinite(pixel_mm)) throw Error("", "the pixel size must be positive");
  glm::dvec3 right, down;
  detail::plane_axes(plane, right, down);
  const glm::dvec3 normal = glm::cross(right, down);
  // the extent of the volume's corners along the picture's axes, and whether the plane meets it
  double lo_r = 1e300, hi_r = -1e300, lo_d = 1e300, hi_d = -1e300, lo_n = 1e300, hi_n = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 corner = g.index_to_world({c & 1 ? double(g.size.x) - 1 : 0.0, c & 2 ? double(g.size.y) - 1 : 0.0,
                                                c & 4 ? double(g.size.z) - 1 : 0.0});
    lo_r = std::min(lo_r, glm::dot(corner, right)), hi_r = std::max(hi_r, glm::dot(corner, right));
    lo_d = std::min(lo_d, glm::dot(corner, down)), hi_d = std::max(hi_d, glm::dot(corner, down));
    lo_n = std::min(lo_n, glm::dot(corner, normal)), hi_n = std::max(hi_n, glm::dot(corner, normal));
  }
  const double depth = glm::dot(at_mm, normal);
  if (depth < lo_n - 1e-9 || depth > hi_n + 1e-9) throw Error("", "the slice's point lies outside the volume");
  const double w_px = std::floor((hi_r - lo_r) / pixel_mm) + 1, h_px = std::floor((hi_d - lo_d) / pixel_mm) + 1;
  if (w_px > 8192 || h_px > 8192) throw Error("", "the slice would be over 8192 pixels a side: give a larger pixel size");
  const auto w = static_cast<std::uint32_t>(w_px), h = static_cast<std::uint32_t>(h_px);
  PlaneImage out;
  out.pixel_mm = pixel_mm;
  out.image = Image8{w, h, 1, std::vector<std::uint8_t>(std::size_t(w) * h, 0)};
  const Rescale r = v.rescale();
  const glm::dvec3 origin = right * lo_r + down * lo_d + normal * depth;
  for (std::uint32_t row = 0; row < h; ++row)
    for (std::uint32_t col = 0; col < w; ++col) {
      const glm::dvec3 world = origin + right * (double(col) * pixel_mm) + down * (double(row) * pixel_mm);
      const glm::dvec3 f = g.world_to_index(world);
      if (!g.contains_index(f)) continue;
      std::uint64_t i0[3], i1[3];
      double b[3];
      for (int a = 0; a < 3; ++a) {
        const double c = std::clamp(f[a], 0.0, double(g.size[a]) - 1);
        i0[a] = static_cast<std::uint64_t>(c);
        i1[a] = std::min<std::uint64_t>(i0[a] + 1, g.size[a] - 1);
        b[a] = c - double(i0[a]);
      }
      double value = 0;
      for (int k = 0; k < 8; ++k) {
        const double weight = (k & 1 ? b[0] : 1 - b[0]) * (k & 2 ? b[1] : 1 - b[1]) * (k & 4 ? b[2] : 1 - b[2]);
        if (weight == 0) continue;  // a NaN beside the point but out of the stencil stays out
        value += weight * double(v(k & 1 ? i1[0] : i0[0], k & 2 ? i1[1] : i0[1], k & 4 ? i1[2] : i0[2]));
      }
      const double hu = r.to_hu(value);
      const double grey = std::isfinite(hu) ? std::clamp((hu - (level - 0.5 * window)) / window, 0.0, 1.0) : 0.0;
      out.image.pixels[std::size_t(row) * w + col] = static_cast<std::uint8_t>(std::lround(grey * 255.0));
    }
  out.left = detail::side_letter(-right), out.right = detail::side_letter(right);
  out.top = detail::side_letter(-down), out.bottom = detail::side_letter(down);
  if (letters) {
    const int scale = std::max(1, int(std::min(w, h)) / 120), lw = 7 * scale, lh = 9 * scale;  // a glyph with its outline
    if (int(w) >= 3 * lw && int(h) >= 3 * lh) {
      detail::draw_letter(out.image, out.left, scale, int(h) / 2 - lh / 2, scale);
      detail::draw_letter(out.image, out.right, int(w) - lw, int(h) / 2 - lh / 2, scale);
      detail::draw_letter(out.image, out.top, int(w) / 2 - lw / 2, scale, scale);
      detail::draw_letter(out.image, out.bottom, int(w) / 2 - lw / 2, int(h) - lh, scale);
    }
  }
  return out;
}

}  // namespace endocast
