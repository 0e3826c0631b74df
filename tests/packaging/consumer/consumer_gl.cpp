// A consumer of endocast::gl: a headless OpenGL context and the emitted ray program compiled on it.
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>

#include <cstdio>

int main() {
  try {
    endocast::gl::HeadlessContext context;
    const GLuint program = endocast::gl::compile_compute(endocast::emit_ray_program(endocast::GpuPlan{}));
    glDeleteProgram(program);
    std::printf("gl consumer ok on %s\n", endocast::gl::HeadlessContext::renderer().c_str());
  } catch (const endocast::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
