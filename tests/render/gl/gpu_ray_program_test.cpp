// The emitted ray program on Mesa's llvmpipe against the CPU reference, buffer by buffer, on
// evaluation poses of the phantom at 256 x 256; and what each plan leaves out of the source.
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>
#include <endocast/phantom/phantom.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "../../test_util.hpp"

using namespace endocast;

namespace {

const Volume<std::uint16_t>& phantom_volume() {
  static const Volume<std::uint16_t> v = Phantom(PhantomParams{}).generate();
  return v;
}

Camera camera_at(const CameraPose& pose) {
  Camera c;
  c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  return c;
}

struct Agreement {
  std::size_t pixels = 0, surface_ok = 0, class_ok = 0, p_ok = 0;
  double worst_position = 0, worst_angle = 0, worst_p = 0;
  std::size_t worst_position_pixel = 0;
};

Agreement compare(const RenderBuffers& cpu, const RenderBuffers& gpu, double voxel_mm) {
  Agreement a;
  for (std::size_t i = 0; i < cpu.depth.size(); ++i) {
    ++a.pixels;
    const bool both_none = std::isinf(cpu.depth[i]) && std::isinf(gpu.depth[i]);
    const bool same_class = cpu.transition[i] == gpu.transition[i] && cpu.reconstructed[i] == gpu.reconstructed[i] &&
                            (cpu.high_intensity[i] > 0) == (gpu.high_intensity[i] > 0);
    a.class_ok += same_class;
    const double dp = std::abs(double(cpu.p[i]) - double(gpu.p[i]));
    a.p_ok += dp <= 0.02;
    a.worst_p = std::max(a.worst_p, dp);
    if (both_none) {
      ++a.surface_ok;
      continue;
    }
    if (!std::isfinite(cpu.depth[i]) || !std::isfinite(gpu.depth[i])) continue;
    const double position = glm::length(glm::dvec3(cpu.position[i]) - glm::dvec3(gpu.position[i])) / voxel_mm;
    const double c = std::clamp(double(glm::dot(cpu.normal[i], gpu.normal[i])), -1.0, 1.0);
    const double angle = std::acos(c) * 180 / 3.14159265358979;
    if (position <= 0.05 && angle <= 1.0) ++a.surface_ok;
    if (position > a.worst_position) a.worst_position = position, a.worst_position_pixel = i;
    a.worst_angle = std::max(a.worst_angle, angle);
  }
  return a;
}

}  // namespace

TEST(GpuRayProgram, MatchesTheCpuReferenceOnThePhantom) {
  gl::HeadlessContext context;
  std::printf("renderer: %s\n", gl::HeadlessContext::renderer().c_str());
  const Phantom phantom(PhantomParams{});
  gl::GpuRenderer<std::uint16_t> gpu(phantom_volume());
  const CleansingRenderer<std::uint16_t> cpu(phantom_volume());
  const RenderPlan plan = plan_from_histogram(phantom_volume());
  RenderParams q;
  q.gravity = phantom.gravity();
  const double voxel = cpu.mean_spacing();
  for (const char* name : {"fluid_pool", "polyp_level_0", "in_fluid", "air_1"}) {
    const CameraPose* pose = nullptr;
    for (const auto& p : phantom.poses())
      if (p.name == name) pose = &p;
    ASSERT_NE(pose, nullptr);
    const Camera cam = camera_at(*pose);
    for (bool baseline : {false, true}) {
      const RenderBuffers c = cpu.render(cam, 256, 256, q, plan, baseline);
      const RenderBuffers g = gpu.render(cam, 256, 256, q, plan, baseline);
      const Agreement a = compare(c, g, voxel);
      const double surface = double(a.surface_ok) / double(a.pixels), cls = double(a.class_ok) / double(a.pixels),
                   pk = double(a.p_ok) / double(a.pixels);
      std::printf("  %-14s %-9s surface %.4f, class %.4f, p %.4f; worst position %.3g voxel (pixel %zu), normal %.3g deg, p %.3g; %.0f ms (%s)\n",
                  name, baseline ? "baseline" : "cleansing", surface, cls, pk, a.worst_position, a.worst_position_pixel,
                  a.worst_angle, a.worst_p, gpu.last_timing().milliseconds,
                  gpu.last_timing().timer_query ? "timer query" : "wall clock around glFinish");
      EXPECT_GE(surface, 0.999) << name;
      EXPECT_GE(cls, 0.995) << name;
      EXPECT_GE(pk, 0.995) << name;
    }
  }
}

// The same on the harder presets (docs/phantom.md), with the default classifier (levels, film
// cue, layer walk, half maximum, rays that leave the volume) and with the paper's.
TEST(GpuRayProgram, MatchesTheCpuReferenceOnThePresets) {
  gl::HeadlessContext context;
  for (const char* preset : {"clinical", "thin-pools", "low-tag", "prone"}) {
    const Phantom phantom(phantom_preset(preset));
    const Volume<std::uint16_t> ct = phantom.generate();
    gl::GpuRenderer<std::uint16_t> gpu(ct);
    const CleansingRenderer<std::uint16_t> cpu(ct);
    const RenderPlan plan = plan_from_histogram(ct);
    RenderParams levels, paper = RenderParams::paper();
    levels.gravity = paper.gravity = phantom.gravity();
    const double voxel = cpu.mean_spacing();
    // in_fluid (the eye in the deepest pool, where it is deep enough) walks the fluid from
    // inside: the second surface and the level seen from below beside a shore
    for (const char* name : {"fluid_pool", "grazing", "in_fluid"}) {
      const CameraPose* pose = nullptr;
      for (const auto& p : phantom.poses())
        if (p.name == name) pose = &p;
      if (!pose && std::string(name) == "in_fluid") continue;
      ASSERT_NE(pose, nullptr) << preset << " " << name;
      for (const RenderParams* q : {&levels, &paper}) {
        if (q == &paper && std::string(name) != "fluid_pool") continue;
        const Camera cam = camera_at(*pose);
        const RenderBuffers c = cpu.render(cam, 192, 192, *q, plan);
        const RenderBuffers g = gpu.render(cam, 192, 192, *q, plan);
        const Agreement a = compare(c, g, voxel);
        const double surface = double(a.surface_ok) / double(a.pixels), cls = double(a.class_ok) / double(a.pixels),
                     pk = double(a.p_ok) / double(a.pixels);
        std::size_t left = 0;
        for (std::uint8_t t : c.transition) left += t == std::uint8_t(Transition::LeftVolume);
        std::printf("  %-10s %-10s %-6s surface %.4f, class %.4f, p %.4f; worst position %.3g voxel, normal %.3g deg; %zu left the volume\n",
                    preset, name, q == &levels ? "levels" : "paper", surface, cls, pk, a.worst_position, a.worst_angle, left);
        EXPECT_GE(surface, 0.998) << preset << " " << name;
        EXPECT_GE(cls, 0.995) << preset << " " << name;
        EXPECT_GE(pk, 0.995) << preset << " " << name;
      }
    }
  }
}

TEST(GpuRayProgram, EmitsOnlyWhatThePlanNeedsAndEveryPlanCompiles) {
  GpuPlan dry;
  dry.fluid = false;
  const std::string no_fluid = emit_ray_program(dry);
  for (const char* absent : {"endocast_transition_probability", "endocast_tf_density", "endocast_second_hit", "endocast_levels",
                             "endocast_half_maximum", "endocast_level_probability", "endocast_junction_normal",
                             "endocast_shore_above_level"})
    EXPECT_EQ(no_fluid.find(absent), std::string::npos) << absent;
  GpuPlan paper;
  paper.levels = paper.half_maximum = false;
  const std::string paper_source = emit_ray_program(paper);
  for (const char* absent : {"endocast_levels", "endocast_half_maximum(", "endocast_level_probability(p", "endocast_junction_normal",
                             "endocast_shore_above_level"})
    EXPECT_EQ(paper_source.find(absent), std::string::npos) << absent;
  GpuPlan flat;
  flat.curvature = false;
  const std::string no_curvature = emit_ray_program(flat);
  for (const char* absent : {"endocast_gpu_hessian", "endocast_curvature("})
    EXPECT_EQ(no_curvature.find(absent), std::string::npos) << absent;
  const std::string full = emit_ray_program(GpuPlan{});
  for (const char* present : {"endocast_transition_probability", "endocast_gpu_hessian", "endocast_second_hit", "endocast_junction_normal",
                              "endocast_shore_above_level"})
    EXPECT_NE(full.find(present), std::string::npos) << present;
  if (std::system("glslangValidator --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "glslangValidator missing";
  const auto dir = endocast::test::temp_dir();
  int n = 0;
  for (bool fluid : {false, true})
    for (bool curvature : {false, true})
      for (bool baseline : {false, true})
        for (auto model : {Camera::Model::Pinhole, Camera::Model::Fisheye})
          for (auto refinement : {Refinement::Bisection, Refinement::Illinois})
            for (int levels = 0; levels < (fluid && !baseline ? 3 : 1); ++levels) {
            GpuPlan p{fluid, curvature, baseline, model, refinement, 10, 5, 4};
            p.levels = levels != 1;           // 0: the default, 1: the paper's classifier,
            p.half_maximum = levels != 2;     // 2: levels without the half maximum
            const auto file = dir / ("p" + std::to_string(n++) + ".comp");
            std::ofstream(file) << emit_ray_program(p);
            const std::string cmd = "glslangValidator " + file.string() + " > " + file.string() + ".log 2>&1";
            EXPECT_EQ(std::system(cmd.c_str()), 0) << p.key() << "\n" << endocast::test::read_file(file.string() + ".log");
          }
}

TEST(GpuRayProgram, CompileErrorsShowTheSourceAroundThem) {
  gl::HeadlessContext context;
  try {
    (void)gl::compile_compute("#version 450\nlayout(local_size_x = 1) in;\nvoid main() {\n  float x = nope;\n}\n");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("float x = nope"), std::string::npos) << e.what();
  }
}

// The ray directions the program leaves for the screen passes (floats 15-17) are Camera::ray's;
// zero outside a fisheye's circle.
TEST(GpuRayProgram, WritesTheRayDirections) {
  gl::HeadlessContext context;
  PhantomParams p;
  p.size = {64, 64, 64};
  p.spacing = {2.0, 2.0, 2.0};
  const Phantom phantom(p);
  const Volume<std::uint16_t> ct = phantom.generate();
  gl::GpuRenderer<std::uint16_t> gpu(ct);
  for (Camera::Model model : {Camera::Model::Fisheye, Camera::Model::Pinhole}) {
    Camera cam = camera_at(phantom.poses().front());
    cam.model = model;
    cam.fov_degrees = model == Camera::Model::Fisheye ? 180 : 90;
    const std::uint32_t w = 40, h = 30;
    gpu.dispatch(cam, w, h, RenderParams{}, RenderPlan{false, false});
    std::vector<float> raw(std::size_t(w) * h * gpu_pixel_floats);
    glGetNamedBufferSubData(gpu.pixel_buffer(), 0, GLsizeiptr(raw.size() * sizeof(float)), raw.data());
    double worst = 0;
    int outside = 0;
    for (std::uint32_t y = 0; y < h; ++y)
      for (std::uint32_t x = 0; x < w; ++x) {
        const float* o = &raw[(std::size_t(y) * w + x) * gpu_pixel_floats];
        const float* d = o + int(GBufferSlot::RayDirection);
        const glm::dvec3 got(d[0], d[1], d[2]);
        if (const auto ray = cam.ray(x, y, w, h)) worst = std::max(worst, glm::length(got - *ray));
        else outside += glm::length(got) == 0;
      }
    EXPECT_LT(worst, 1e-5);
    if (model == Camera::Model::Fisheye) {
      EXPECT_GT(outside, 100);  // the corners beyond the circle
    }
  }
}
