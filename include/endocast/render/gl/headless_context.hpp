#pragma once
/// @file gl/headless_context.hpp
/// @brief An OpenGL 4.5 core context without a window: EGL on Mesa's surfaceless platform
/// (llvmpipe where there is no GPU), or on the EGL device platform (the way to an NVIDIA GPU
/// without a display). Needs the endocast::gl CMake target (EGL and the glad loader).
/// Throws `endocast::Error` naming what is missing when no context can be made.

#include <glad/gl.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <string>

#include "../../error.hpp"

namespace endocast::gl {

/// A current OpenGL 4.5 core context on this thread, for rendering into buffers and textures.
class HeadlessContext {
public:
  enum class Platform { Surfaceless, Device };

  explicit HeadlessContext(Platform platform = Platform::Surfaceless) {
    auto get_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw Error("OpenGL", "EGL lacks eglGetPlatformDisplayEXT (install libegl1 and a driver)");
    if (platform == Platform::Device) {
      auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
      EGLDeviceEXT devices[8];
      EGLint count = 0;
      if (!query_devices || !query_devices(8, devices, &count) || count == 0)
        throw Error("OpenGL", "no EGL device (no GPU driver with EGL_EXT_device_enumeration)");
      display_ = get_display(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
    } else {
      display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr))
      throw Error("OpenGL", "cannot open an EGL display (for software GL install libegl-mesa0 and libgl1-mesa-dri)");
    if (!eglBindAPI(EGL_OPENGL_API)) throw Error("OpenGL", "EGL has no desktop OpenGL");
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
    if (context_ == EGL_NO_CONTEXT) {
      eglTerminate(display_);
      throw Error("OpenGL", "cannot create an OpenGL 4.5 core context");
    }
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) ||
        !gladLoadGL(reinterpret_cast<GLADloadfunc>(eglGetProcAddress))) {
      eglDestroyContext(display_, context_);
      eglTerminate(display_);
      throw Error("OpenGL", "cannot make the context current or load its functions");
    }
  }
  ~HeadlessContext() {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  [[nodiscard]] static std::string renderer() { return reinterpret_cast<const char*>(glGetString(GL_RENDERER)); }

private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace endocast::gl
