#pragma once
/// @file render/gbuffers.hpp
/// @brief The G-buffers of a frame, as the CPU renderer returns them (`RenderBuffers`) and as
/// the GPU ray program writes them (`GBufferSlot`: floats per pixel in one storage buffer), and
/// the transition codes of each pixel. The slots and codes are defined here once and written
/// into every shader that reads or writes them as `#define`s (`gbuffer_glsl_defines()`).

#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace endocast {

/// Which material transition a pixel's final surface is.
enum class Transition : std::uint8_t {
  None = 0,            ///< the ray met no surface
  AirTissue = 1,       ///< the first surface, kept
  AirFluidTissue = 2,  ///< through the air-fluid layer to the fluid-tissue wall
  Reconstructed = 3,   ///< a surface the partial-volume pass rendered (thin tissue)
  FluidTissue = 4,     ///< the eye is in fluid: the fluid-tissue wall
  EyeInTissue = 5,     ///< the eye is inside tissue
  LeftVolume = 6       ///< the ray left the volume in fluid or in the partial-volume layer: no wall
                       ///< within the data (depth and position at the exit, marked reconstructed)
};

/// The G-buffers of one frame (Figure 8 of the paper and more), row 0 at the top.
struct RenderBuffers {
  std::uint32_t width = 0, height = 0;
  std::vector<float> high_intensity;   ///< p where tagged material was detected, else 0 (Fig. 8a)
  std::vector<float> reconstructed;    ///< 1 where the final surface is not the first one (8b)
  std::vector<float> initial_depth;    ///< distance from the eye to the first surface, mm (8c)
  std::vector<float> depth;            ///< distance to the final surface, mm; +inf where none (8d)
  std::vector<glm::vec3> normal;       ///< unit, towards the eye (8e)
  std::vector<glm::vec3> position;     ///< world mm (8f)
  std::vector<float> fluid_depth;      ///< final minus initial depth, mm
  std::vector<float> p;                ///< transition probability
  std::vector<float> k1, k2;           ///< principal curvatures at the final surface, 1/mm
  std::vector<std::uint8_t> transition;
  void resize(std::uint32_t w, std::uint32_t h) {
    width = w, height = h;
    const std::size_t n = std::size_t(w) * h;
    for (auto* b : {&high_intensity, &reconstructed, &initial_depth, &depth, &fluid_depth, &p, &k1, &k2})
      b->assign(n, 0.0f);
    normal.assign(n, glm::vec3(0.0f));
    position.assign(n, glm::vec3(0.0f));
    transition.assign(n, 0);
  }
};

/// The G-buffer slots of the GPU ray program's storage buffer: `gpu_pixel_floats` floats per
/// pixel, rows from the top; vectors take three consecutive slots (x, y, z).
enum class GBufferSlot : int {
  Depth = 0,           ///< RenderBuffers::depth
  InitialDepth = 1,    ///< RenderBuffers::initial_depth
  FluidDepth = 2,      ///< RenderBuffers::fluid_depth
  P = 3,               ///< RenderBuffers::p
  K1 = 4,              ///< RenderBuffers::k1
  K2 = 5,              ///< RenderBuffers::k2
  HighIntensity = 6,   ///< RenderBuffers::high_intensity
  Reconstructed = 7,   ///< RenderBuffers::reconstructed
  Transition = 8,      ///< RenderBuffers::transition, as a float
  Normal = 9,          ///< RenderBuffers::normal (3 slots)
  Position = 12,       ///< RenderBuffers::position (3 slots)
  RayDirection = 15,   ///< the pixel's ray direction (3 slots; zero outside a fisheye's image circle)
  Count = 20           ///< floats per pixel (2 unused, for alignment)
};

/// Floats per pixel in the GPU ray program's output buffer.
inline constexpr int gpu_pixel_floats = int(GBufferSlot::Count);

/// The slots and transition codes as GLSL `#define`s (ENDOCAST_SLOT_DEPTH, ...,
/// ENDOCAST_PIXEL_FLOATS, ENDOCAST_TRANSITION_AIR_TISSUE, ...), for every shader that reads or
/// writes the G-buffers.
inline std::string gbuffer_glsl_defines() {
  std::string s;
  auto define = [&](const char* name, int value) { s += std::string("#define ") + name + " " + std::to_string(value) + "\n"; };
  define("ENDOCAST_SLOT_DEPTH", int(GBufferSlot::Depth));
  define("ENDOCAST_SLOT_INITIAL_DEPTH", int(GBufferSlot::InitialDepth));
  define("ENDOCAST_SLOT_FLUID_DEPTH", int(GBufferSlot::FluidDepth));
  define("ENDOCAST_SLOT_P", int(GBufferSlot::P));
  define("ENDOCAST_SLOT_K1", int(GBufferSlot::K1));
  define("ENDOCAST_SLOT_K2", int(GBufferSlot::K2));
  define("ENDOCAST_SLOT_HIGH_INTENSITY", int(GBufferSlot::HighIntensity));
  define("ENDOCAST_SLOT_RECONSTRUCTED", int(GBufferSlot::Reconstructed));
  define("ENDOCAST_SLOT_TRANSITION", int(GBufferSlot::Transition));
  define("ENDOCAST_SLOT_NORMAL", int(GBufferSlot::Normal));
  define("ENDOCAST_SLOT_POSITION", int(GBufferSlot::Position));
  define("ENDOCAST_SLOT_RAY_DIRECTION", int(GBufferSlot::RayDirection));
  define("ENDOCAST_PIXEL_FLOATS", gpu_pixel_floats);
  define("ENDOCAST_TRANSITION_NONE", int(Transition::None));
  define("ENDOCAST_TRANSITION_AIR_TISSUE", int(Transition::AirTissue));
  define("ENDOCAST_TRANSITION_AIR_FLUID_TISSUE", int(Transition::AirFluidTissue));
  define("ENDOCAST_TRANSITION_RECONSTRUCTED", int(Transition::Reconstructed));
  define("ENDOCAST_TRANSITION_FLUID_TISSUE", int(Transition::FluidTissue));
  define("ENDOCAST_TRANSITION_EYE_IN_TISSUE", int(Transition::EyeInTissue));
  define("ENDOCAST_TRANSITION_LEFT_VOLUME", int(Transition::LeftVolume));
  return s;
}

}  // namespace endocast
