// Compiled by the test packaging.temporaries_refused once per ENDOCAST_CASE: case 0 (a volume
// that lives) must compile; every other case hands a temporary volume to a class that keeps a
// view of it, which would read freed memory, and must not compile.
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/sampling/bspline_prefilter.hpp>
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/gpu_bspline.hpp>
#include <endocast/sampling/trilinear.hpp>

using namespace endocast;

Volume<float> make() { return Volume<float>(Geometry{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}, glm::dmat3(1.0), "", {}}, 0.0f); }

int main() {
  const Volume<float> lives = make();
#if ENDOCAST_CASE == 0
  const CubicBSplineSampler<float, double> a(lives);
  const TrilinearSampler<float> b(lives);
  const GpuBSplineSampler<float> c(lives);
  const SharedTapsSampler<float> d(lives);
  const CleansingRenderer<float> e(lives);
  const Volume<float> filtered = bspline_prefilter(lives);
  const CubicBSplineSampler<float, double> f(filtered);
  const CubicBSplineSampler<float, double> g(lives.view());  // a view of a volume that lives
  (void)a, (void)b, (void)c, (void)d, (void)e, (void)f, (void)g;
#elif ENDOCAST_CASE == 1
  const CubicBSplineSampler<float, double> s(bspline_prefilter(lives));
#elif ENDOCAST_CASE == 2
  const TrilinearSampler<float> s(make());
#elif ENDOCAST_CASE == 3
  const GpuBSplineSampler<float> s(make(), 8);
#elif ENDOCAST_CASE == 4
  const SharedTapsSampler<float> s(make());
#elif ENDOCAST_CASE == 5
  const CleansingRenderer<float> s(make(), 2);
#elif ENDOCAST_CASE == 6
  const CubicBSplineSampler<float, double> s(static_cast<const Volume<float>&&>(make()));
#endif
  return 0;
}
