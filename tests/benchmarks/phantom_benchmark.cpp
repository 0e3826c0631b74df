// Phantom generation time (goal: 512 x 512 x 400 in under 10 s on 2 cores; the whole colon,
// 512 x 512 x 480, in under 30 s), split into its stages. Run: build/release/tests/benchmarks/bench_phantom
#include <endocast/phantom/phantom.hpp>

#include <benchmark/benchmark.h>

#include <thread>

using namespace endocast;

namespace {

PhantomParams params_for(benchmark::State& state) {
  PhantomParams p;
  p.size = {static_cast<std::uint64_t>(state.range(0)), static_cast<std::uint64_t>(state.range(1)),
            static_cast<std::uint64_t>(state.range(2))};
  return p;
}

void BM_PhantomGenerate(benchmark::State& state) {
  const Phantom phantom(params_for(state));
  for (auto _ : state) {
    auto v = phantom.generate(static_cast<unsigned>(state.range(3)));
    benchmark::DoNotOptimize(v.data());
  }
  state.counters["Mvoxel/s"] = benchmark::Counter(
      double(state.range(0) * state.range(1) * state.range(2)) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_PhantomIdealImage(benchmark::State& state) {
  const Phantom phantom(params_for(state));
  for (auto _ : state) {
    auto v = phantom.ideal_image(static_cast<unsigned>(state.range(3)));
    benchmark::DoNotOptimize(v.data());
  }
}

void BM_PhantomGeometry(benchmark::State& state) {
  const PhantomParams p = params_for(state);
  for (auto _ : state) {
    Phantom phantom(p);
    benchmark::DoNotOptimize(&phantom);
  }
}

void BM_WholeColonGenerate(benchmark::State& state) {
  const Phantom phantom(phantom_preset("colon"));
  for (auto _ : state) {
    auto v = phantom.generate(static_cast<unsigned>(state.range(0)));
    benchmark::DoNotOptimize(v.data());
  }
}

void BM_WholeColonGeometry(benchmark::State& state) {
  for (auto _ : state) {
    Phantom phantom(phantom_preset("colon"));
    benchmark::DoNotOptimize(&phantom);
  }
}

}  // namespace

BENCHMARK(BM_WholeColonGenerate)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_WholeColonGeometry)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhantomGenerate)->Args({256, 256, 256, 2})->Args({512, 512, 400, 1})->Args({512, 512, 400, 2})
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_PhantomIdealImage)->Args({512, 512, 400, 2})->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_PhantomGeometry)->Args({512, 512, 400, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
