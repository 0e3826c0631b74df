#pragma once
// A headless OpenGL 4.5 core context for tests: EGL on the surfaceless platform (Mesa's
// llvmpipe on machines without a GPU), functions loaded by glad. Also compute-shader helpers.

#include <glad/gl.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace endocast::test {

class HeadlessGl {
public:
  HeadlessGl() {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) throw std::runtime_error("EGL has no eglGetPlatformDisplayEXT");
    display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr))
      throw std::runtime_error("no EGL surfaceless display (install libegl-mesa0 and libgl1-mesa-dri)");
    eglBindAPI(EGL_OPENGL_API);
    const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attrs);
    if (context_ == EGL_NO_CONTEXT) throw std::runtime_error("cannot create an OpenGL 4.5 core context");
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw std::runtime_error("cannot make the context current");
    if (!gladLoadGL(reinterpret_cast<GLADloadfunc>(eglGetProcAddress)))
      throw std::runtime_error("cannot load OpenGL functions");
  }
  ~HeadlessGl() {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  HeadlessGl(const HeadlessGl&) = delete;
  HeadlessGl& operator=(const HeadlessGl&) = delete;
  [[nodiscard]] std::string renderer() const { return reinterpret_cast<const char*>(glGetString(GL_RENDERER)); }

private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

/// Compiles and links a compute program; throws with the log and the numbered source.
inline GLuint compile_compute(const std::string& source) {
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[8192];
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    std::string numbered;
    int line = 1;
    numbered += "1: ";
    for (char c : source) {
      numbered += c;
      if (c == '\n') numbered += std::to_string(++line) + ": ";
    }
    throw std::runtime_error(std::string("compute shader does not compile:\n") + log + "\n" + numbered);
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, shader);
  glLinkProgram(program);
  glDeleteShader(shader);
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) throw std::runtime_error("compute program does not link");
  return program;
}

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
