// A consumer's Debug build: the CPU renderer compiled without optimisation (-O0), which g++ 12
// could not compile while the SIMD lane kernels were in it, renders a frame of the phantom.
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include <cmath>
#include <cstdio>

int main() {
  endocast::PhantomParams p;
  p.size = {48, 48, 64};
  p.spacing = {2, 2, 2};
  const endocast::Phantom ph(p);
  const auto v = ph.generate(1);
  const endocast::CleansingRenderer<std::uint16_t> r(v, 1);
  endocast::Camera c;
  c.eye = ph.poses()[0].position, c.direction = ph.poses()[0].direction, c.up = ph.poses()[0].up;
  const auto b = r.render(c, 16, 16, endocast::RenderParams{}, endocast::plan_from_histogram(v));
  const float d = b.depth[8 * 16 + 8];
  if (!std::isfinite(d)) return 1;
  std::printf("ok: the centre pixel's surface at %.2f mm\n", double(d));
  return 0;
}
