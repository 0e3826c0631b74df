// The B-spline point kernels side by side with Teem's gage (the uniform cubic B-spline, BC
// cubic with B = 1, C = 0, and its derivatives) and with the plain separable loop, on a 128^3
// float volume of random values at 65536 random interior points, 1 thread: million samples per
// second, best of 5 rounds (this machine's timings vary by tens of percent between runs), and
// how far gage's answers lie from endocast's double sampler. Built when Debian's libteem-dev is
// found. Run: build/release/tests/benchmarks/bench_kernel_peers
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/cubic_bspline_batch.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/detail/random.hpp>

#include <teem/gage.h>

#include "plain_loops.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

using namespace endocast;

namespace {

double best_msamples(std::size_t n, const std::function<float()>& run) {
  double best = 0;
  volatile float sink = 0;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    sink = sink + run();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, double(n) / s / 1e6);
  }
  return best;
}

}  // namespace

int main() {
  constexpr std::uint64_t n = 128;
  Geometry geo;
  geo.size = {n, n, n};
  Volume<float> v(geo);
  detail::Random rng(1);
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) v.data()[i] = float(rng.uniform(-1000, 1000));
  std::vector<glm::dvec3> pts(1 << 16);
  for (auto& p : pts) p = {rng.uniform(3, n - 4), rng.uniform(3, n - 4), rng.uniform(3, n - 4)};
  std::vector<glm::vec3> ptsf(pts.begin(), pts.end());

  Nrrd* nin = nrrdNew();
  if (nrrdWrap_va(nin, v.data(), nrrdTypeFloat, 3, std::size_t(n), std::size_t(n), std::size_t(n))) {
    std::fprintf(stderr, "nrrdWrap failed\n");
    return 1;
  }
  nrrdAxisInfoSet_va(nin, nrrdAxisInfoSpacing, 1.0, 1.0, 1.0);  // index frame: gage probes in index space
  gageContext* ctx = gageContextNew();
  double kparm[NRRD_KERNEL_PARMS_NUM] = {1.0, 1.0, 0.0};  // scale, B, C: the uniform cubic B-spline
  gageParmSet(ctx, gageParmRenormalize, AIR_FALSE);
  gageParmSet(ctx, gageParmCheckIntegrals, AIR_TRUE);
  gageParmSet(ctx, gageParmOrientationFromSpacing, AIR_TRUE);  // else the volume is scaled into the bi-unit cube
  gagePerVolume* pvl = gagePerVolumeNew(ctx, nin, gageKindScl);
  if (!pvl || gagePerVolumeAttach(ctx, pvl) || gageKernelSet(ctx, gageKernel00, nrrdKernelBCCubic, kparm) ||
      gageKernelSet(ctx, gageKernel11, nrrdKernelBCCubicD, kparm) || gageKernelSet(ctx, gageKernel22, nrrdKernelBCCubicDD, kparm)) {
    std::fprintf(stderr, "gage set-up failed: %s\n", biffGetDone(GAGE));
    return 1;
  }
  const double* gv = gageAnswerPointer(ctx, pvl, gageSclValue);
  const double* gg = gageAnswerPointer(ctx, pvl, gageSclGradVec);
  const double* gh = gageAnswerPointer(ctx, pvl, gageSclHessian);
  const double* gk1 = gageAnswerPointer(ctx, pvl, gageSclK1);
  const double* gk2 = gageAnswerPointer(ctx, pvl, gageSclK2);
  auto gage_with = [&](std::vector<int> items) {
    gageQueryReset(ctx, pvl);
    for (int item : items) gageQueryItemOn(ctx, pvl, item);
    if (gageUpdate(ctx)) {
      std::fprintf(stderr, "gageUpdate failed: %s\n", biffGetDone(GAGE));
      std::exit(1);
    }
  };
  auto gage_run = [&](const double* answer) {
    return [&, answer] {
      float acc = 0;
      for (const auto& p : pts) {
        gageProbe(ctx, p.x, p.y, p.z);
        acc += float(*answer);
      }
      return acc;
    };
  };

  const CubicBSplineSampler<float, float> fs(v);
  const CubicBSplineSampler<float, double> ds(v);
  const PlainLoops<float> plain(v.view());
  auto ours = [&](auto kind) {
    return [&, kind] {
      float acc = 0;
      for (const auto& p : ptsf) acc += kind(p);
      return acc;
    };
  };
  const std::size_t count = pts.size();
  std::printf("128^3 float, 65536 random points, 1 thread, M samples/s (best of 5); ratio = endocast / peer\n");
  std::printf("| request | endocast | plain separable loop | ratio | Teem gage | ratio |\n| --- | --- | --- | --- | --- | --- |\n");
  struct Request {
    const char* name;
    std::function<float()> ours, plain;
    std::vector<int> items;
    const double* answer;
  };
  const std::vector<Request> requests = {
      {"value", ours([&](const glm::vec3& p) { return fs.sample<NeedValue>(p).value; }),
       ours([&](const glm::vec3& p) { return plain.bspline<0>(p); }), {gageSclValue}, gv},
      {"value + gradient", ours([&](const glm::vec3& p) { return fs.sample<NeedValue | NeedGradient>(p).gradient.x; }),
       ours([&](const glm::vec3& p) { return plain.bspline<1>(p); }), {gageSclValue, gageSclGradVec}, gg},
      {"+ Hessian", ours([&](const glm::vec3& p) { return fs.sample<NeedAll>(p).hessian[1][2]; }),
       ours([&](const glm::vec3& p) { return plain.bspline<2>(p); }), {gageSclValue, gageSclGradVec, gageSclHessian}, gh},
      {"+ k1, k2", ours([&](const glm::vec3& p) {
         const auto d = fs.sample<NeedAll>(p);
         return principal_curvatures(d.gradient, d.hessian).k1;
       }),
       nullptr, {gageSclValue, gageSclGradVec, gageSclHessian, gageSclK1, gageSclK2}, gk1},
  };
  for (const Request& r : requests) {
    gage_with(r.items);
    const double a = best_msamples(count, r.ours), b = r.plain ? best_msamples(count, r.plain) : 0.0;
    const double c = best_msamples(count, gage_run(r.answer));
    if (r.plain)
      std::printf("| %s | %.2f | %.2f | %.2fx | %.2f | %.2fx |\n", r.name, a, b, a / b, c, a / c);
    else
      std::printf("| %s | %.2f | - | - | %.2f | %.2fx |\n", r.name, a, c, a / c);
  }
  // the batched API over the same points, per SIMD path, with the plain loop again in this run
  std::vector<Derivatives<float>> outs(count);
  std::vector<PrincipalCurvatures<float>> ks(count);
  auto batched = [&](unsigned request, SimdPath path) {
    return [&, request, path] {
      if (request == 0) sample_many<NeedValue>(fs, ptsf.data(), count, outs.data(), path);
      else if (request == 1) sample_many<NeedValue | NeedGradient>(fs, ptsf.data(), count, outs.data(), path);
      else if (request == 2) sample_many<NeedAll>(fs, ptsf.data(), count, outs.data(), path);
      else sample_many(fs, ptsf.data(), count, outs.data(), ks.data(), Orientation::FromLow, 1e-6f, path);
      return outs[count / 2].value + ks[count / 2].k1;
    };
  };
  std::printf("\nbatched (sample_many, %zu points per call), M samples/s; ratio = best path / plain loop\n", count);
  std::printf("| request | scalar | avx2 | avx512 | plain separable loop | ratio |\n| --- | --- | --- | --- | --- | --- |\n");
  for (unsigned r = 0; r < requests.size(); ++r) {
    double rate[3] = {0, 0, 0};
    const SimdPath paths[3] = {SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512};
    for (int k = 0; k < 3; ++k)
      if (resolved_simd_path(paths[k]) == paths[k]) rate[k] = best_msamples(count, batched(r, paths[k]));
    const double b = requests[r].plain ? best_msamples(count, requests[r].plain) : 0.0;
    const double best = std::max({rate[0], rate[1], rate[2]});
    auto cell = [](double x) {
      char text[32];
      std::snprintf(text, sizeof text, "%.2f", x);
      return x > 0 ? std::string(text) : std::string("-");
    };
    std::printf("| %s | %s | %s | %s | %s | %s |\n", requests[r].name, cell(rate[0]).c_str(), cell(rate[1]).c_str(),
                cell(rate[2]).c_str(), cell(b).c_str(), b > 0 ? (cell(best / b) + "x").c_str() : "-");
  }
  // agreement: gage against the double sampler (same kernel, same index frame)
  gage_with({gageSclValue, gageSclGradVec, gageSclHessian, gageSclK1, gageSclK2});
  double dv = 0, dg = 0, dh = 0, dk = 0, fk = 0, fkf = 0;
  for (std::size_t i = 0; i < 4096; ++i) {
    const auto& p = pts[i];
    gageProbe(ctx, p.x, p.y, p.z);
    const auto d = ds.sample<NeedAll>(p);
    dv = std::max(dv, std::abs(d.value - gv[0]) / 1000.0);
    for (int a = 0; a < 3; ++a) {
      dg = std::max(dg, std::abs(d.gradient[a] - gg[a]) / 1000.0);
      for (int b = 0; b < 3; ++b) dh = std::max(dh, std::abs(d.hessian[a][b] - gh[3 * a + b]) / 1000.0);
    }
    // gage's sign convention is ours seen from the low side (normal against the gradient)
    const auto k = principal_curvatures(d.gradient, d.hessian, Orientation::FromLow, 1e-9);
    if (!k.valid) continue;
    const double scale = std::max(1.0, std::abs(k.k1));
    dk = std::max(dk, std::max(std::abs(k.k1 - gk1[0]), std::abs(k.k2 - gk2[0])) / scale);
    // the float sampler, at the double point and at the point rounded to float
    for (int rounded = 0; rounded < 2; ++rounded) {
      const auto f = rounded ? fs.sample<NeedAll>(glm::vec3(p)) : fs.sample<NeedAll>(p);
      const auto kf = principal_curvatures(f.gradient, f.hessian, Orientation::FromLow, 1e-9f);
      (rounded ? fkf : fk) = std::max(rounded ? fkf : fk, std::max(std::abs(kf.k1 - gk1[0]), std::abs(kf.k2 - gk2[0])) / scale);
    }
  }
  std::printf("gage vs endocast double, relative to the data range 1000: value %.2g, gradient %.2g, Hessian %.2g; k1, k2 %.2g "
              "(relative to max(1, |k1|))\n", dv, dg, dh, dk);
  std::printf("gage vs endocast float: k1, k2 %.2g at double points, %.2g at points rounded to float\n", fk, fkf);
  gageContextNix(ctx);
  nrrdNix(nin);
  return 0;
}
