#pragma once
/// @file simple_shading.hpp
/// @brief A plain picture of G-buffers for the CPU renderer and the reports: Blinn-Phong with the
/// light at the eye and distance attenuation, reconstructed areas tinted (Figure 6 of the paper),
/// and false-colour pictures of single buffers. (The viewer's deferred shading adds texture,
/// ambient occlusion and fluid translucency.)

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>

#include "camera.hpp"
#include "gbuffers.hpp"
#include "slice.hpp"

namespace endocast {

/// Shades a frame: mucosa pink, reconstructed pixels brown where `show_mask`, rays that left the
/// volume in fluid slate blue, background black.
inline Image8 shade(const RenderBuffers& b, const Camera& camera, bool show_mask = true) {
  Image8 img{b.width, b.height, 3, std::vector<std::uint8_t>(std::size_t(b.width) * b.height * 3, 0)};
  for (std::size_t i = 0; i < std::size_t(b.width) * b.height; ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::vec3 to_eye = glm::vec3(camera.eye) - b.position[i];
    const float dist = glm::length(to_eye);
    const glm::vec3 l = dist > 0 ? to_eye / dist : glm::vec3(0.0f);
    const float diffuse = std::max(0.0f, glm::dot(b.normal[i], l));
    const float specular = std::pow(diffuse, 40.0f);  // headlight: the half vector is l
    const float attenuation = 1.0f / (1.0f + 0.0004f * dist * dist);
    glm::vec3 albedo(0.85f, 0.55f, 0.5f);
    if (show_mask && b.reconstructed[i] > 0) albedo = glm::vec3(0.6f, 0.42f, 0.25f);
    if (b.transition[i] == std::uint8_t(Transition::LeftVolume)) {  // no wall within the data: flat slate, never tissue
      for (int k = 0; k < 3; ++k) img.pixels[3 * i + std::size_t(k)] = std::uint8_t(k == 2 ? 120 : 70);
      continue;
    }
    const glm::vec3 c = (albedo * (0.12f + 0.88f * diffuse) + glm::vec3(0.35f * specular)) * attenuation;
    for (int k = 0; k < 3; ++k) img.pixels[3 * i + std::size_t(k)] = std::uint8_t(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255));
  }
  return img;
}

/// A scalar buffer as grey, mapped from [lo, hi]; non-finite values black.
inline Image8 buffer_image(const std::vector<float>& v, std::uint32_t w, std::uint32_t h, float lo, float hi) {
  Image8 img{w, h, 1, std::vector<std::uint8_t>(std::size_t(w) * h, 0)};
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i])) img.pixels[i] = std::uint8_t(std::lround(std::clamp((v[i] - lo) / (hi - lo), 0.0f, 1.0f) * 255));
  return img;
}

/// A vector buffer (normals in [-1, 1], or positions in [lo, hi]) as RGB.
inline Image8 buffer_image(const std::vector<glm::vec3>& v, std::uint32_t w, std::uint32_t h, glm::vec3 lo, glm::vec3 hi) {
  Image8 img{w, h, 3, std::vector<std::uint8_t>(std::size_t(w) * h * 3, 0)};
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (std::isfinite(v[i][k]))
        img.pixels[3 * i + std::size_t(k)] = std::uint8_t(std::lround(std::clamp((v[i][k] - lo[k]) / (hi[k] - lo[k]), 0.0f, 1.0f) * 255));
  return img;
}

}  // namespace endocast
