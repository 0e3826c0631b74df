#include "procedural_textures.hpp"

#include <algorithm>
#include <cmath>

namespace endocast::viewer {

namespace {
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
};

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}
}  // namespace

std::vector<std::uint8_t> vessel_texture(int size, std::uint64_t seed) {
  std::vector<float> v(std::size_t(size) * std::size_t(size), 0.0f);
  SplitMix rng{seed};
  const double pi = 3.14159265358979323846;
  auto stamp = [&](double cx, double cy, double radius, double strength) {
    const int r = int(std::ceil(radius * 2));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const double d = std::hypot(dx + cx - std::floor(cx), dy + cy - std::floor(cy));
        const double w = strength * std::exp(-0.5 * (d / radius) * (d / radius));
        const int x = ((int(std::floor(cx)) + dx) % size + size) % size;
        const int y = ((int(std::floor(cy)) + dy) % size + size) % size;
        float& p = v[std::size_t(y) * std::size_t(size) + std::size_t(x)];
        p = std::max(p, float(w));
      }
  };
  // a vessel: a wandering path that thins out and forks now and then
  struct Branch {
    double x, y, angle, radius, strength;
  };
  std::vector<Branch> todo;
  for (int trunk = 0; trunk < 5; ++trunk)
    todo.push_back({rng.uniform() * size, rng.uniform() * size, rng.uniform() * 2 * pi, size / 170.0 + rng.uniform() * size / 256.0,
                    0.85 + 0.15 * rng.uniform()});
  while (!todo.empty() && todo.size() < 400) {
    Branch b = todo.back();
    todo.pop_back();
    for (int step = 0; step < size && b.radius > 0.35; ++step) {
      stamp(b.x, b.y, b.radius, b.strength);
      b.angle += (rng.uniform() - 0.5) * 0.35;
      b.x += std::cos(b.angle) * 0.7;
      b.y += std::sin(b.angle) * 0.7;
      b.radius *= 0.9975;
      if (rng.uniform() < 0.012) {
        todo.push_back({b.x, b.y, b.angle + (rng.uniform() < 0.5 ? 1 : -1) * (0.5 + 0.6 * rng.uniform()), b.radius * 0.7,
                        b.strength * 0.85});
      }
    }
  }
  std::vector<std::uint8_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = std::uint8_t(std::lround(std::clamp(v[i], 0.0f, 1.0f) * 255));
  return out;
}

std::vector<std::uint8_t> polyp_lookup(int size, float range, float min_curvature, float min_roundness) {
  std::vector<std::uint8_t> out(std::size_t(size) * std::size_t(size), 0);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double k1 = (2.0 * (x + 0.5) / size - 1.0) * range;
      const double k2 = (2.0 * (y + 0.5) / size - 1.0) * range;
      if (k1 < k2) continue;
      // a cap bends about as much both ways; a ridge (a fold's crest, k2 << k1) is no polyp
      const double roundness = k1 > 0 ? k2 / k1 : 0.0;
      const double round = min_roundness > 0 ? smoothstep(0.6 * min_roundness, min_roundness, roundness) : 1.0;
      const double w = smoothstep(0.5 * min_curvature, min_curvature, k2) * round;
      out[std::size_t(y) * std::size_t(size) + std::size_t(x)] = std::uint8_t(std::lround(w * 255));
    }
  return out;
}

}  // namespace endocast::viewer
