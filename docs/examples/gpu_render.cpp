// The GPU path without a window: an EGL context, the emitted ray program, and the agreement of
// its G-buffers with the CPU reference.
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>
#include <endocast/phantom/phantom.hpp>

#include <cmath>
#include <cstdio>

int main() {
  try {
    endocast::gl::HeadlessContext context;  // throws endocast::Error naming what is missing
    endocast::PhantomParams params;
    params.size = {96, 96, 128};
    params.spacing = {1.5, 1.5, 1.5};
    const endocast::Phantom phantom(params);
    const endocast::Volume<std::uint16_t> ct = phantom.generate();
    endocast::gl::GpuRenderer<std::uint16_t> gpu(ct);
    const endocast::CleansingRenderer<std::uint16_t> cpu(ct);  // the CPU reference, for comparison

    const endocast::CameraPose& pose = phantom.poses()[3];
    endocast::Camera camera;
    camera.eye = pose.position, camera.direction = pose.direction, camera.up = pose.up;
    endocast::RenderParams q;
    q.gravity = phantom.gravity();
    const endocast::RenderPlan plan = endocast::plan_from_histogram(ct);
    const endocast::RenderBuffers g = gpu.render(camera, 128, 128, q, plan);
    const endocast::RenderBuffers c = cpu.render(camera, 128, 128, q, plan);
    std::size_t same = 0;
    for (std::size_t i = 0; i < c.depth.size(); ++i)
      same += (std::isinf(c.depth[i]) && std::isinf(g.depth[i])) || glm::length(c.position[i] - g.position[i]) < 0.05f * 1.5f;
    std::printf("GPU and CPU agree within 0.05 voxel on %zu of %zu pixels\n", same, c.depth.size());
  } catch (const endocast::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
