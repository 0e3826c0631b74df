// Getting started, step 2: make a small phantom and render one frame with tagged-material
// cleansing on the CPU, from its fluid-pool pose; write the shaded picture.
// Usage: first_render OUT.png
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/io/png.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/simple_shading.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: first_render OUT.png\n");
    return 2;
  }
  endocast::PhantomParams params;
  params.size = {96, 96, 128};
  params.spacing = {1.5, 1.5, 1.5};
  const endocast::Phantom phantom(params);
  const endocast::Volume<std::uint16_t> ct = phantom.generate();

  const endocast::CameraPose& pose = phantom.poses()[3];  // "fluid_pool"
  endocast::Camera camera;
  camera.eye = pose.position, camera.direction = pose.direction, camera.up = pose.up;

  const endocast::CleansingRenderer<std::uint16_t> renderer(ct);
  const endocast::RenderPlan plan = endocast::plan_from_histogram(ct);  // fluid found: cleansing on
  endocast::RenderParams q;
  q.gravity = phantom.gravity();
  const endocast::RenderBuffers b = renderer.render(camera, 160, 160, q, plan);

  std::size_t surface = 0, reconstructed = 0;
  for (std::size_t i = 0; i < b.depth.size(); ++i) surface += std::isfinite(b.depth[i]), reconstructed += b.reconstructed[i] > 0;
  std::printf("pose %s: %zu of %zu pixels see the wall, %zu of them under removed fluid\n", pose.name.c_str(), surface,
              b.depth.size(), reconstructed);
  const endocast::Image8 picture = endocast::shade(b, camera);
  endocast::write_png(argv[1], picture.width, picture.height, picture.channels, picture.pixels.data());
  std::printf("wrote %s\n", std::filesystem::path(argv[1]).filename().c_str());
  return 0;
}
