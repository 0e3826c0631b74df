#pragma once
/// @file cleanse/cleansed_frame.hpp
/// @brief A frame of the cleansed volume (cleanse/cleansed_volume.hpp) with the G-buffers the
/// ray program writes: the fluid line from a volume cleansed once, instead of decided per ray.
///
/// Method: render the plain first iso-surface of the cleansed volume and of the original with
/// any backend (the CPU renderer or the GPU path, `baseline` on, the same camera, size and
/// resolved iso), then `compose_cleansed_frame` takes the cleansed frame's surface, normal and
/// curvature and the original's first surface as the initial depth (Figure 8c). A pixel is
/// reconstructed where the cleansed surface lies more than a quarter of the mean spacing beyond
/// the original's (the ray program's own criterion), where the original has none, or where the
/// eye is in fluid; there p and
/// the high-intensity mask are 1 and the transition is AirFluidTissue (FluidTissue with the eye
/// in fluid).
/// Why: at the air-fluid-tissue junction the ray program sees, per ray, the sum of the wall's
/// and the level's edges (section 6 of the paper); the cleansed volume has removed the level's
/// edge once for the whole volume, so the wall there is a plain air-tissue edge, its gradient
/// the wall's normal. Measured on the presets in docs/cleansing-report.md (method `cleansed`).
/// Frame: the buffers' (world mm, distances along the ray in mm). Error: the cleansed volume's
/// (docs/volume-cleansing-report.md) plus the plain iso-surface's hit refinement.
/// Degenerate cases: a pixel without a cleansed surface keeps depth +inf and transition None
/// (where the original has one, tagged material reached the volume's border along the ray);
/// buffers of different sizes are refused with an Error; a NaN depth counts as no surface.

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "../error.hpp"
#include "../render/camera.hpp"
#include "../render/gbuffers.hpp"
#include "../render/params.hpp"

namespace endocast {

/// What `compose_cleansed_frame` needs besides the two frames.
struct CleansedFrameParams {
  double mean_spacing_mm = 1.0;  ///< the volume's mean voxel spacing; a quarter of it is the tolerance
  bool eye_in_fluid = false;     ///< the original's field at the eye is at or above the second iso
};

/// Composes the frame of the cleansed volume (`cleansed`, rewritten in place) with the frame of
/// the original (`original`), both plain first iso-surfaces of the same camera and size.
inline void compose_cleansed_frame(const RenderBuffers& original, RenderBuffers& cleansed, const CleansedFrameParams& q) {
  if (original.width != cleansed.width || original.height != cleansed.height)
    throw Error("cleansed frame", "the original frame is " + std::to_string(original.width) + " x " +
                                      std::to_string(original.height) + " but the cleansed one " +
                                      std::to_string(cleansed.width) + " x " + std::to_string(cleansed.height));
  if (!(q.mean_spacing_mm > 0) || !std::isfinite(q.mean_spacing_mm))
    throw Error("cleansed frame", "the mean spacing must be positive and finite");
  const float tolerance = float(0.25 * q.mean_spacing_mm);
  const float inf = std::numeric_limits<float>::infinity();
  const std::size_t n = std::size_t(cleansed.width) * cleansed.height;
  for (std::size_t i = 0; i < n; ++i) {
    const bool in_tissue_original = original.transition[i] == std::uint8_t(Transition::EyeInTissue);
    const float first = in_tissue_original ? 0.0f : (std::isfinite(original.depth[i]) ? original.depth[i] : inf);
    const float final_depth = std::isfinite(cleansed.depth[i]) ? cleansed.depth[i] : inf;
    if (cleansed.transition[i] == std::uint8_t(Transition::EyeInTissue)) {
      cleansed.initial_depth[i] = 0, cleansed.fluid_depth[i] = 0;
      cleansed.p[i] = cleansed.high_intensity[i] = cleansed.reconstructed[i] = 0;
      continue;
    }
    cleansed.depth[i] = final_depth;
    cleansed.initial_depth[i] = first;
    const bool has_surface = final_depth < inf;
    const bool reconstructed = has_surface && (q.eye_in_fluid || first == inf || final_depth > first + tolerance);
    if (!has_surface) {
      cleansed.transition[i] = std::uint8_t(Transition::None);
      cleansed.fluid_depth[i] = 0, cleansed.p[i] = cleansed.high_intensity[i] = cleansed.reconstructed[i] = 0;
      continue;
    }
    cleansed.fluid_depth[i] = reconstructed && first < inf ? final_depth - first : 0.0f;
    cleansed.p[i] = cleansed.high_intensity[i] = cleansed.reconstructed[i] = reconstructed ? 1.0f : 0.0f;
    cleansed.transition[i] = std::uint8_t(!reconstructed    ? Transition::AirTissue
                                          : q.eye_in_fluid ? Transition::FluidTissue
                                                           : Transition::AirFluidTissue);
  }
}

/// The whole method with a pair of CPU renderers (render/cleansing_renderer.hpp: `render(camera,
/// width, height, params, plan, baseline, threads)`, `mean_spacing()`, `hu(world)`) of the
/// original and of its cleansed volume: both plain frames at the original's `resolved`
/// thresholds (the cleansed histogram has lost the fluid's peak), composed.
template <class Renderer>
RenderBuffers render_cleansed_frame(const Renderer& original, const Renderer& cleansed, const Camera& camera, std::uint32_t width,
                                    std::uint32_t height, const RenderParams& resolved, const RenderPlan& plan,
                                    unsigned threads = 0) {
  const RenderBuffers first = original.render(camera, width, height, resolved, plan, true, threads);
  RenderBuffers out = cleansed.render(camera, width, height, resolved, plan, true, threads);
  CleansedFrameParams q;
  q.mean_spacing_mm = original.mean_spacing();
  q.eye_in_fluid = plan.fluid && original.hu(camera.eye) >= resolved.second_iso_hu;
  compose_cleansed_frame(first, out, q);
  return out;
}

}  // namespace endocast
