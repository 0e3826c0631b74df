// Frames per second of the GPU ray program, with cleansing and with the plain first-hit
// baseline in the same run, and their ratio. On llvmpipe (this machine) the times come from the
// wall clock around glFinish; on a real GPU from GL timer queries (each line says which).
//
//   bench_gpu [--device] [--phantom-size XxYxZ] [--sizes 512x512,1024x1024,1920x1080] [--frames N]
//
// --device uses the EGL device platform (an NVIDIA GPU without a display), else Mesa's
// surfaceless platform.
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>
#include <endocast/phantom/phantom.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace endocast;

int main(int argc, char** argv) {
  bool device = false;
  glm::u64vec3 size{512, 512, 400};
  std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes{{512, 512}};
  int frames = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--device") device = true;
    else if (a == "--frames" && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else if (a == "--phantom-size" && i + 1 < argc) {
      unsigned x, y, z;
      if (std::sscanf(argv[++i], "%ux%ux%u", &x, &y, &z) == 3) size = {x, y, z};
    } else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::string list = argv[++i];
      for (std::size_t p = 0; p <= list.size();) {
        const std::size_t q = std::min(list.find(',', p), list.size());
        unsigned w, h;
        if (std::sscanf(list.substr(p, q - p).c_str(), "%ux%u", &w, &h) == 2) sizes.emplace_back(w, h);
        p = q + 1;
      }
    } else {
      std::fprintf(stderr, "usage: bench_gpu [--device] [--phantom-size XxYxZ] [--sizes WxH,...] [--frames N]\n");
      return 2;
    }
  }
  try {
    gl::HeadlessContext context(device ? gl::HeadlessContext::Platform::Device : gl::HeadlessContext::Platform::Surfaceless);
    PhantomParams params;
    params.size = size;
    const Phantom phantom(params);
    const Volume<std::uint16_t> ct = phantom.generate();
    gl::GpuRenderer<std::uint16_t> gpu(ct);
    RenderParams q;
    q.gravity = phantom.gravity();
    const RenderPlan plan = plan_from_histogram(ct);
    std::printf("renderer: %s; phantom %llux%llux%llu; %d frames per pose and mode, poses with the eye in air\n",
                gl::HeadlessContext::renderer().c_str(), (unsigned long long)size.x, (unsigned long long)size.y,
                (unsigned long long)size.z, frames);
    for (const auto& [w, h] : sizes) {
      double base_ms = 0, clean_ms = 0;
      bool timer = false;
      int poses = 0;
      for (const auto& pose : phantom.poses()) {
        if (phantom.height(pose.position) < phantom.fluid_level()) continue;
        Camera cam;
        cam.eye = pose.position, cam.direction = pose.direction, cam.up = pose.up;
        for (bool baseline : {true, false}) {
          (void)gpu.render(cam, w, h, q, plan, baseline);  // compile and warm up
          double best = 1e300;
          for (int f = 0; f < frames; ++f) {
            (void)gpu.render(cam, w, h, q, plan, baseline);
            best = std::min(best, gpu.last_timing().milliseconds);
            timer = gpu.last_timing().timer_query;
          }
          (baseline ? base_ms : clean_ms) += best;
        }
        ++poses;
      }
      base_ms /= poses, clean_ms /= poses;
      std::printf("%ux%u: baseline %.2f ms (%.1f fps), cleansing %.2f ms (%.1f fps), ratio %.2f [%s]\n", w, h, base_ms,
                  1000 / base_ms, clean_ms, 1000 / clean_ms, clean_ms / base_ms,
                  timer ? "GL timer queries" : "wall clock around glFinish");
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_gpu: %s\n", e.what());
    return 1;
  }
  return 0;
}
