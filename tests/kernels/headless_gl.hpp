#pragma once
// The library's headless context and compute-program compiler, plus storage-buffer helpers for
// the GL tests.

#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>

#include <vector>

namespace endocast::test {

using HeadlessGl = gl::HeadlessContext;
using gl::compile_compute;

/// A shader storage buffer holding `data`, bound at `binding`.
template <class T>
GLuint storage_buffer(const std::vector<T>& data, GLuint binding) {
  GLuint b = 0;
  glCreateBuffers(1, &b);
  glNamedBufferData(b, static_cast<GLsizeiptr>(data.size() * sizeof(T)), data.data(), GL_DYNAMIC_COPY);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, b);
  return b;
}

template <class T>
std::vector<T> read_buffer(GLuint b, std::size_t count) {
  std::vector<T> out(count);
  glGetNamedBufferSubData(b, 0, static_cast<GLsizeiptr>(count * sizeof(T)), out.data());
  return out;
}

}  // namespace endocast::test
