#pragma once
/// @file slice.hpp
/// @brief Axis-aligned slices of a volume as 8-bit pictures with a window/level in HU.
///
/// Pixels are square in millimetres (the smaller in-plane spacing; bilinear resampling), and
/// the picture is oriented so that +y (against the default gravity) points up:
/// axis z shows x across and y up; axis x shows z across and y up; axis y shows x across and
/// z up. NaN voxels show black.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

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

}  // namespace endocast
