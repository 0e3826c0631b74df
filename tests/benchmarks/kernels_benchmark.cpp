// Million samples per second of each kernel, alone and combined, on a 128^3 float volume (in
// cache) and on the 512 x 512 x 400 uint16 phantom (out of cache), at random points and at
// points along rays, on 1 and 2 threads. Run: build/release/tests/benchmarks/bench_kernels
#include <endocast/cubic_bspline.hpp>
#include <endocast/curvature.hpp>
#include <endocast/detail/random.hpp>
#include <endocast/gpu_bspline.hpp>
#include <endocast/phantom.hpp>
#include <endocast/trilinear.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

using namespace endocast;
using vec3 = glm::vec3;

namespace {

const Volume<float>& small_volume() {
  static const Volume<float> v = [] {
    Geometry g;
    g.size = {128, 128, 128};
    Volume<float> out(g);
    detail::Random rng(1);
    for (std::uint64_t i = 0; i < out.voxel_count(); ++i) out.data()[i] = float(rng.uniform(-1000, 1000));
    return out;
  }();
  return v;
}

const Volume<std::uint16_t>& large_volume() {
  static const Volume<std::uint16_t> v = [] {
    PhantomParams p;
    p.size = {512, 512, 400};
    return Phantom(p).generate();
  }();
  return v;
}

constexpr std::size_t kPoints = 1 << 16;

// random points, or consecutive steps of 0.5 voxel along random rays (cache-friendly)
std::vector<vec3> points(glm::u64vec3 size, bool along_rays) {
  detail::Random rng(2);
  std::vector<vec3> out;
  out.reserve(kPoints);
  while (out.size() < kPoints) {
    vec3 p{float(rng.uniform(2, double(size.x) - 3)), float(rng.uniform(2, double(size.y) - 3)),
           float(rng.uniform(2, double(size.z) - 3))};
    if (!along_rays) {
      out.push_back(p);
      continue;
    }
    const vec3 d = glm::normalize(vec3(float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))));
    for (int s = 0; s < 256 && out.size() < kPoints; ++s, p += 0.5f * d)
      if (p.x > 1 && p.y > 1 && p.z > 1 && p.x < float(size.x) - 2 && p.y < float(size.y) - 2 && p.z < float(size.z) - 2)
        out.push_back(p);
  }
  return out;
}

enum Kernel { Trilinear, Value, ValueGradient, All, AllCurvature, GpuValue, GpuAll, AllK1K2,
              PlainTrilinear, PlainValue, PlainValueGradient, PlainAll };

// The plain loops a reader would write, as the yardstick of the goals: floor, the
// weights per axis, clamped taps, separable sums (x, then y, then z).
template <class T>
struct PlainLoops {
  const T* d;
  std::int64_t n[3];
  explicit PlainLoops(const VolumeView<const T>& v)
      : d(v.data()), n{std::int64_t(v.size().x), std::int64_t(v.size().y), std::int64_t(v.size().z)} {}
  std::int64_t clamp(std::int64_t i, int a) const { return std::min(std::max(i, std::int64_t(0)), n[a] - 1); }
  float at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return float(d[clamp(x, 0) + n[0] * (clamp(y, 1) + n[1] * clamp(z, 2))]);
  }
  float trilinear(const vec3& p) const {
    const float fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
    const float a = p.x - fx, b = p.y - fy, c = p.z - fz;
    const auto x = std::int64_t(fx), y = std::int64_t(fy), z = std::int64_t(fz);
    const float c00 = at(x, y, z) * (1 - a) + at(x + 1, y, z) * a, c10 = at(x, y + 1, z) * (1 - a) + at(x + 1, y + 1, z) * a;
    const float c01 = at(x, y, z + 1) * (1 - a) + at(x + 1, y, z + 1) * a,
                c11 = at(x, y + 1, z + 1) * (1 - a) + at(x + 1, y + 1, z + 1) * a;
    return (c00 * (1 - b) + c10 * b) * (1 - c) + (c01 * (1 - b) + c11 * b) * c;
  }
  static void weights(float t, float w[4], float dw[4], float ddw[4]) {
    const float s = 1 - t;
    w[0] = s * s * s / 6, w[1] = (3 * t * t * t - 6 * t * t + 4) / 6, w[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6,
    w[3] = t * t * t / 6;
    dw[0] = -s * s / 2, dw[1] = (3 * t * t - 4 * t) / 2, dw[2] = (-3 * t * t + 2 * t + 1) / 2, dw[3] = t * t / 2;
    ddw[0] = 1 - t, ddw[1] = 3 * t - 2, ddw[2] = 1 - 3 * t, ddw[3] = t;
  }
  // order 0: value; 1: + gradient; 2: + Hessian. Returns one output, to keep it computed.
  float bspline(const vec3& p, int order) const {
    float w[3][4], dw[3][4], ddw[3][4];
    std::int64_t i[3];
    for (int a = 0; a < 3; ++a) {
      const float f = std::floor(p[a]);
      i[a] = std::int64_t(f);
      weights(p[a] - f, w[a], dw[a], ddw[a]);
    }
    float out[10] = {};
    for (int z = 0; z < 4; ++z) {
      float yz[6] = {};
      for (int y = 0; y < 4; ++y) {
        float x0 = 0, x1 = 0, x2 = 0;
        for (int x = 0; x < 4; ++x) {
          const float r = at(i[0] - 1 + x, i[1] - 1 + y, i[2] - 1 + z);
          x0 += w[0][x] * r;
          if (order > 0) x1 += dw[0][x] * r;
          if (order > 1) x2 += ddw[0][x] * r;
        }
        yz[0] += w[1][y] * x0;
        if (order > 0) yz[1] += w[1][y] * x1, yz[2] += dw[1][y] * x0;
        if (order > 1) yz[3] += w[1][y] * x2, yz[4] += dw[1][y] * x1, yz[5] += ddw[1][y] * x0;
      }
      out[0] += w[2][z] * yz[0];
      if (order > 0) out[1] += w[2][z] * yz[1], out[2] += w[2][z] * yz[2], out[3] += dw[2][z] * yz[0];
      if (order > 1)
        out[4] += w[2][z] * yz[3], out[5] += w[2][z] * yz[4], out[6] += w[2][z] * yz[5], out[7] += dw[2][z] * yz[1],
            out[8] += dw[2][z] * yz[2], out[9] += ddw[2][z] * yz[0];
    }
    return order == 0 ? out[0] : order == 1 ? out[1] : out[6];
  }
};

template <class T>
float run(const VolumeView<const T>& v, const std::vector<vec3>& pts, std::size_t begin, std::size_t end, Kernel k) {
  const CubicBSplineSampler<T, float> s(v);
  const TrilinearSampler<T, float> t(v);
  const GpuBSplineSampler<T, float> g(v);
  const PlainLoops<T> plain(v);
  float acc = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const vec3& p = pts[i];
    switch (k) {
      case Trilinear: acc += t.value(p); break;
      case Value: acc += s.template sample<NeedValue>(p).value; break;
      case ValueGradient: acc += s.template sample<NeedValue | NeedGradient>(p).gradient.x; break;
      case All: acc += s.template sample<NeedAll>(p).hessian[1][2]; break;
      case AllCurvature: {
        const auto d = s.template sample<NeedAll>(p);
        acc += curvature(d.gradient, d.hessian, Orientation::FromLow, 1e-3f).k1;
        break;
      }
      case AllK1K2: {
        const auto d = s.template sample<NeedAll>(p);
        acc += principal_curvatures(d.gradient, d.hessian, Orientation::FromLow, 1e-3f).k1;
        break;
      }
      case PlainTrilinear: acc += plain.trilinear(p); break;
      case PlainValue: acc += plain.bspline(p, 0); break;
      case PlainValueGradient: acc += plain.bspline(p, 1); break;
      case PlainAll: acc += plain.bspline(p, 2); break;
      case GpuValue: acc += g.template sample<NeedValue>(p).value; break;
      case GpuAll: acc += g.template sample<NeedAll>(p).hessian[1][2]; break;
    }
  }
  return acc;
}

template <class T>
void bench(benchmark::State& state, const Volume<T>& volume) {
  const auto kernel = static_cast<Kernel>(state.range(0));
  const bool rays = state.range(1) != 0;
  const auto threads = static_cast<unsigned>(state.range(2));
  const auto pts = points(volume.size(), rays);
  const VolumeView<const T> v = volume.view();
  for (auto _ : state) {
    if (threads == 1) {
      benchmark::DoNotOptimize(run(v, pts, 0, pts.size(), kernel));
    } else {
      std::vector<std::thread> pool;
      std::vector<float> sink(threads);
      for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back([&, t] { sink[t] = run(v, pts, pts.size() * t / threads, pts.size() * (t + 1) / threads, kernel); });
      for (auto& th : pool) th.join();
      benchmark::DoNotOptimize(sink.data());
    }
  }
  state.counters["Msamples/s"] = benchmark::Counter(double(pts.size()) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Float128(benchmark::State& state) { bench(state, small_volume()); }
void BM_Phantom512(benchmark::State& state) { bench(state, large_volume()); }

void args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"kernel", "rays", "threads"});
  for (int k : {Trilinear, Value, ValueGradient, All, AllCurvature, AllK1K2, GpuValue, GpuAll, PlainTrilinear, PlainValue,
                PlainValueGradient, PlainAll})
    for (int rays : {0, 1})
      for (int threads : {1, 2}) b->Args({k, rays, threads});
  b->UseRealTime()->Unit(benchmark::kMillisecond);
}

}  // namespace

// kernel: 0 trilinear, 1 value, 2 value+gradient, 3 value+gradient+Hessian, 4 the same + k1,k2,
// 5 GPU formulation value, 6 GPU formulation value+gradient+Hessian, 7 value+gradient+Hessian
// + k1,k2 alone (principal_curvatures), 8-11 the plain loops: trilinear, value, + gradient, + Hessian
BENCHMARK(BM_Float128)->Apply(args);
BENCHMARK(BM_Phantom512)->Apply(args);
BENCHMARK_MAIN();
