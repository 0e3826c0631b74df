#pragma once
/// @file view_mesh.hpp
/// @brief The surface seen from one pose as a mesh: the G-buffer positions as a grid, two
/// triangles per 2 x 2 block of pixels with surfaces, split where the depth jumps (more than
/// `max_jump` of the depth, or 1 mm, between neighbours), with the buffers' analysis per vertex.

#include <cmath>
#include <cstdint>
#include <vector>

#include "../render/gbuffers.hpp"
#include "surface_extraction.hpp"

namespace endocast {

inline WallMesh view_mesh(const RenderBuffers& b, double max_jump = 0.03) {
  WallMesh m;
  std::vector<std::int64_t> id(b.depth.size(), -1);
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i]) || b.transition[i] == std::uint8_t(Transition::EyeInTissue)) continue;
    id[i] = std::int64_t(m.positions.size());
    m.positions.push_back(b.position[i]);
    m.normals.push_back(b.normal[i]);
    m.k1.push_back(b.k1[i]);
    m.k2.push_back(b.k2[i]);
    m.p.push_back(b.p[i]);
    const auto t = Transition(b.transition[i]);
    m.wall.push_back(std::uint8_t(t == Transition::AirFluidTissue || t == Transition::FluidTissue ? Wall::Fluid : Wall::Air));
    m.reconstructed.push_back(std::uint8_t(b.reconstructed[i] > 0));
  }
  auto joined = [&](std::size_t a, std::size_t c) {
    const double da = b.depth[a], dc = b.depth[c];
    return std::abs(da - dc) <= std::max(1.0, max_jump * std::min(da, dc));
  };
  for (std::uint32_t y = 0; y + 1 < b.height; ++y)
    for (std::uint32_t x = 0; x + 1 < b.width; ++x) {
      const std::size_t i00 = std::size_t(y) * b.width + x, i10 = i00 + 1, i01 = i00 + b.width, i11 = i01 + 1;
      // image rows go down and x right, so (00, 01, 10) winds towards the eye
      if (id[i00] >= 0 && id[i01] >= 0 && id[i10] >= 0 && joined(i00, i01) && joined(i00, i10) && joined(i01, i10))
        m.triangles.emplace_back(std::uint32_t(id[i00]), std::uint32_t(id[i01]), std::uint32_t(id[i10]));
      if (id[i10] >= 0 && id[i01] >= 0 && id[i11] >= 0 && joined(i10, i11) && joined(i01, i11) && joined(i01, i10))
        m.triangles.emplace_back(std::uint32_t(id[i10]), std::uint32_t(id[i01]), std::uint32_t(id[i11]));
    }
  return m;
}

}  // namespace endocast
