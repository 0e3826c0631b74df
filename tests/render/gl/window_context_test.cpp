// The GPU ray program in a window's context (GLFW, OpenGL 4.5 core), as the viewer will run it:
// the same buffers as the CPU reference. Run under Xvfb (ctest does: xvfb-run).
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/phantom/phantom.hpp>

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "../../small_phantom.hpp"

using namespace endocast;

TEST(GpuRayProgram, RunsInAWindowsContext) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no display: run under xvfb-run";
  ASSERT_TRUE(glfwInit());
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(64, 64, "endocast test", nullptr, nullptr);
  ASSERT_NE(window, nullptr) << "no OpenGL 4.5 core window";
  glfwMakeContextCurrent(window);
  ASSERT_TRUE(gladLoadGL(reinterpret_cast<GLADloadfunc>(glfwGetProcAddress)));
  {
    PhantomParams p = test::small_phantom_params();
    const Phantom phantom(p);
    const Volume<std::uint16_t> ct = phantom.generate();
    gl::GpuRenderer<std::uint16_t> gpu(ct);
    const CleansingRenderer<std::uint16_t> cpu(ct);
    Camera cam;
    cam.eye = phantom.poses().front().position, cam.direction = phantom.poses().front().direction;
    cam.up = phantom.poses().front().up;
    const RenderPlan plan = plan_from_histogram(ct);
    const RenderBuffers g = gpu.render(cam, 48, 48, RenderParams{}, plan);
    const RenderBuffers c = cpu.render(cam, 48, 48, RenderParams{}, plan);
    int same = 0;
    for (std::size_t i = 0; i < c.depth.size(); ++i)
      same += (std::isinf(c.depth[i]) && std::isinf(g.depth[i])) ||
              glm::length(c.position[i] - g.position[i]) < 0.05f * 1.5f;
    EXPECT_GE(same, int(c.depth.size()) - 2);
  }
  glfwDestroyWindow(window);
  glfwTerminate();
}
