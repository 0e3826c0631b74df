// Million samples per second of each kernel, alone and combined, on a 128^3 float volume (in
// cache) and on the 512 x 512 x 400 uint16 phantom (out of cache), at random points and at
// points along rays, on 1 and 2 threads. Run: build/release/tests/benchmarks/bench_kernels
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/detail/random.hpp>
#include <endocast/sampling/gpu_bspline.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/sampling/trilinear.hpp>

#include <benchmark/benchmark.h>

#include "plain_loops.hpp"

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
      case PlainValue: acc += plain.template bspline<0>(p); break;
      case PlainValueGradient: acc += plain.template bspline<1>(p); break;
      case PlainAll: acc += plain.template bspline<2>(p); break;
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
