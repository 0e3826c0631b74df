#pragma once
// The plain loops a reader would write, the yardstick of the speed goals (docs/performance.md):
// the floor, the weights per axis, clamped taps, separable sums (x, then y, then z). Shared by
// bench_kernels and bench_kernel_peers.
#include <endocast/volume.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <glm/vec3.hpp>

template <class T>
struct PlainLoops {
  const T* d;
  std::int64_t n[3];
  explicit PlainLoops(const endocast::VolumeView<const T>& v)
      : d(v.data()), n{std::int64_t(v.size().x), std::int64_t(v.size().y), std::int64_t(v.size().z)} {}
  std::int64_t clamp(std::int64_t i, int a) const { return std::min(std::max(i, std::int64_t(0)), n[a] - 1); }
  float at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return float(d[clamp(x, 0) + n[0] * (clamp(y, 1) + n[1] * clamp(z, 2))]);
  }
  float trilinear(const glm::vec3& p) const {
    const float fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
    const float a = p.x - fx, b = p.y - fy, c = p.z - fz;
    const auto x = std::int64_t(fx), y = std::int64_t(fy), z = std::int64_t(fz);
    const float c00 = at(x, y, z) * (1 - a) + at(x + 1, y, z) * a, c10 = at(x, y + 1, z) * (1 - a) + at(x + 1, y + 1, z) * a;
    const float c01 = at(x, y, z + 1) * (1 - a) + at(x + 1, y, z + 1) * a,
                c11 = at(x, y + 1, z + 1) * (1 - a) + at(x + 1, y + 1, z + 1) * a;
    return (c00 * (1 - b) + c10 * b) * (1 - c) + (c01 * (1 - b) + c11 * b) * c;
  }
  // order 0: value; 1: + gradient; 2: + Hessian. Returns a sum of outputs, to keep them computed.
  template <int order>
  float bspline(const glm::vec3& p) const {
    float w[3][4], dw[3][4], ddw[3][4];
    std::int64_t i[3];
    for (int a = 0; a < 3; ++a) {
      const float f = std::floor(p[a]), t = p[a] - f, s = 1 - t;
      i[a] = std::int64_t(f);
      w[a][0] = s * s * s / 6, w[a][1] = (3 * t * t * t - 6 * t * t + 4) / 6,
      w[a][2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6, w[a][3] = t * t * t / 6;
      dw[a][0] = -s * s / 2, dw[a][1] = (3 * t * t - 4 * t) / 2, dw[a][2] = (-3 * t * t + 2 * t + 1) / 2, dw[a][3] = t * t / 2;
      ddw[a][0] = 1 - t, ddw[a][1] = 3 * t - 2, ddw[a][2] = 1 - 3 * t, ddw[a][3] = t;
    }
    float out[10] = {};
    for (int z = 0; z < 4; ++z) {
      float yz[6] = {};
      for (int y = 0; y < 4; ++y) {
        float x0 = 0, x1 = 0, x2 = 0;
        for (int x = 0; x < 4; ++x) {
          const float r = at(i[0] - 1 + x, i[1] - 1 + y, i[2] - 1 + z);
          x0 += w[0][x] * r;
          if constexpr (order > 0) x1 += dw[0][x] * r;
          if constexpr (order > 1) x2 += ddw[0][x] * r;
        }
        yz[0] += w[1][y] * x0;
        if constexpr (order > 0) yz[1] += w[1][y] * x1, yz[2] += dw[1][y] * x0;
        if constexpr (order > 1) yz[3] += w[1][y] * x2, yz[4] += dw[1][y] * x1, yz[5] += ddw[1][y] * x0;
      }
      out[0] += w[2][z] * yz[0];
      if constexpr (order > 0) out[1] += w[2][z] * yz[1], out[2] += w[2][z] * yz[2], out[3] += dw[2][z] * yz[0];
      if constexpr (order > 1)
        out[4] += w[2][z] * yz[3], out[5] += w[2][z] * yz[4], out[6] += w[2][z] * yz[5], out[7] += dw[2][z] * yz[1],
            out[8] += dw[2][z] * yz[2], out[9] += ddw[2][z] * yz[0];
    }
    return out[0] + out[1] + out[9];
  }
};
