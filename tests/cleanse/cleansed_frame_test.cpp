// A frame of the cleansed volume composed with the original's first surface: exact on
// hand-made buffers, and on the phantom against its truth and against the ray program.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/cleanse/cleansed_frame.hpp>
#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

using namespace endocast;

namespace {
constexpr float inf = std::numeric_limits<float>::infinity();

RenderBuffers buffers(const std::vector<float>& depth, const std::vector<Transition>& transition) {
  RenderBuffers b;
  b.resize(std::uint32_t(depth.size()), 1);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    b.depth[i] = depth[i];
    b.transition[i] = std::uint8_t(transition[i]);
    b.normal[i] = {0, 0, -1};
  }
  return b;
}
}  // namespace

TEST(CleansedFrame, ComposesTheCleansedSurfaceWithTheOriginalsFirstOne) {
  using T = Transition;
  const RenderBuffers original = buffers({10, 10, 10, inf, 10, 0, std::nanf("")},
                                         {T::AirTissue, T::AirTissue, T::AirTissue, T::None, T::AirTissue, T::EyeInTissue, T::None});
  RenderBuffers cleansed = buffers({10.1f, 10.3f, inf, 12, std::nanf(""), 7, 9},
                                   {T::AirTissue, T::AirTissue, T::None, T::AirTissue, T::None, T::AirTissue, T::AirTissue});
  CleansedFrameParams q;
  q.mean_spacing_mm = 1.0;  // tolerance 0.25 mm
  compose_cleansed_frame(original, cleansed, q);
  // 0: within the tolerance, the first surface kept
  EXPECT_EQ(cleansed.transition[0], std::uint8_t(T::AirTissue));
  EXPECT_EQ(cleansed.reconstructed[0], 0.0f);
  EXPECT_EQ(cleansed.p[0], 0.0f);
  EXPECT_EQ(cleansed.fluid_depth[0], 0.0f);
  EXPECT_EQ(cleansed.initial_depth[0], 10.0f);
  // 1: 0.3 mm beyond: reconstructed, through the layer to the wall
  EXPECT_EQ(cleansed.transition[1], std::uint8_t(T::AirFluidTissue));
  EXPECT_EQ(cleansed.reconstructed[1], 1.0f);
  EXPECT_EQ(cleansed.p[1], 1.0f);
  EXPECT_EQ(cleansed.high_intensity[1], 1.0f);
  EXPECT_NEAR(cleansed.fluid_depth[1], 0.3f, 1e-6f);
  EXPECT_EQ(cleansed.depth[1], 10.3f);
  // 2: no cleansed surface (tagged material ran out of the volume): none, not the original's
  EXPECT_EQ(cleansed.transition[2], std::uint8_t(T::None));
  EXPECT_TRUE(std::isinf(cleansed.depth[2]));
  EXPECT_EQ(cleansed.reconstructed[2], 0.0f);
  // 3: a surface where the original had none: reconstructed, no fluid depth to measure
  EXPECT_EQ(cleansed.transition[3], std::uint8_t(T::AirFluidTissue));
  EXPECT_EQ(cleansed.fluid_depth[3], 0.0f);
  EXPECT_TRUE(std::isinf(cleansed.initial_depth[3]));
  // 4: a NaN depth is no surface
  EXPECT_EQ(cleansed.transition[4], std::uint8_t(T::None));
  EXPECT_TRUE(std::isinf(cleansed.depth[4]));
  // 5: the original's eye in tissue (its fluid) is a first surface at 0
  EXPECT_EQ(cleansed.initial_depth[5], 0.0f);
  EXPECT_EQ(cleansed.transition[5], std::uint8_t(T::AirFluidTissue));
  EXPECT_EQ(cleansed.fluid_depth[5], 7.0f);
  // 6: a NaN first surface is none: the cleansed one counts as reconstructed
  EXPECT_EQ(cleansed.transition[6], std::uint8_t(T::AirFluidTissue));

  // the eye in fluid: every surface is reconstructed, from the fluid
  RenderBuffers from_fluid = buffers({5, inf}, {T::AirTissue, T::None});
  q.eye_in_fluid = true;
  compose_cleansed_frame(buffers({0, 0}, {T::EyeInTissue, T::EyeInTissue}), from_fluid, q);
  EXPECT_EQ(from_fluid.transition[0], std::uint8_t(T::FluidTissue));
  EXPECT_EQ(from_fluid.reconstructed[0], 1.0f);
  EXPECT_EQ(from_fluid.fluid_depth[0], 5.0f);
  EXPECT_EQ(from_fluid.transition[1], std::uint8_t(T::None));
  // an eye in tissue of the cleansed volume stays so, with nothing reconstructed
  RenderBuffers in_tissue = buffers({0}, {T::EyeInTissue});
  compose_cleansed_frame(buffers({0}, {T::EyeInTissue}), in_tissue, q);
  EXPECT_EQ(in_tissue.transition[0], std::uint8_t(T::EyeInTissue));
  EXPECT_EQ(in_tissue.reconstructed[0], 0.0f);
}

TEST(CleansedFrame, RefusesFramesThatDoNotMatch) {
  RenderBuffers a, b;
  a.resize(4, 4), b.resize(4, 3);
  EXPECT_THROW(compose_cleansed_frame(a, b, {}), Error);
  b.resize(4, 4);
  CleansedFrameParams q;
  q.mean_spacing_mm = 0;
  EXPECT_THROW(compose_cleansed_frame(a, b, q), Error);
  q.mean_spacing_mm = std::nan("");
  EXPECT_THROW(compose_cleansed_frame(a, b, q), Error);
}

TEST(CleansedFrame, OnThePhantomTheWallUnderTheFluidIsShownWhereItIs) {
  PhantomParams pp = phantom_preset("clinical");
  pp.size = {144, 144, 160};
  const Phantom ph(pp);
  const Volume<std::uint16_t> ct = ph.generate();
  const CleansingRenderer<std::uint16_t> renderer(ct);
  RenderParams q;
  q.gravity = ph.gravity();
  const RenderParams resolved = renderer.resolve(q);
  CleanseParams cq = CleanseParams::like(resolved);
  for (const auto& pose : ph.poses()) cq.extra_seeds.push_back(pose.position);
  const CleansedVolume<std::uint16_t> cleansed = cleanse_volume(ct, cq);
  ASSERT_TRUE(cleansed.note.empty()) << cleansed.note;
  const CleansingRenderer<std::uint16_t> cleansed_renderer(cleansed.volume);
  const RenderPlan plan = plan_from_histogram(ct);
  std::vector<double> under_fluid;
  std::size_t reconstructed = 0;
  for (const auto& pose : ph.poses()) {
    if (pose.name != "grazing" && pose.name != "fluid_pool") continue;
    Camera cam;
    cam.eye = pose.position, cam.direction = pose.direction, cam.up = pose.up;
    cam.model = Camera::Model::Fisheye, cam.fov_degrees = 120;
    const RenderBuffers first = renderer.render(cam, 64, 64, resolved, plan, true);
    RenderBuffers b = cleansed_renderer.render(cam, 64, 64, resolved, plan, true);
    CleansedFrameParams fq;
    fq.mean_spacing_mm = renderer.mean_spacing();
    compose_cleansed_frame(first, b, fq);
    for (std::size_t i = 0; i < b.depth.size(); ++i) {
      if (b.reconstructed[i] == 0) continue;
      ++reconstructed;
      const glm::dvec3 x(b.position[i]);
      const glm::dvec3 m = ph.closest_mucosa_point(x);
      if (ph.height(m) < ph.fluid_level() - 2.0) under_fluid.push_back(glm::length(x - m));
    }
  }
  ASSERT_GT(under_fluid.size(), 200u);
  EXPECT_GT(reconstructed, under_fluid.size());
  std::sort(under_fluid.begin(), under_fluid.end());
  std::printf("under fluid: %zu pixels, median %.3f mm, p95 %.3f mm\n", under_fluid.size(), under_fluid[under_fluid.size() / 2],
              under_fluid[under_fluid.size() * 95 / 100]);
  // the cleansed volume's own goals (docs/volume-cleansing-report.md), seen through the frame
  EXPECT_LT(under_fluid[under_fluid.size() / 2], 0.3);
  EXPECT_LT(under_fluid[under_fluid.size() * 95 / 100], 1.5);
}
