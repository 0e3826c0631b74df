#pragma once
// The kernels written once for C++ and GLSL (kernels/*.inl; the words of the shared source:
// kernels/shared_begin.inl), compiled as members of
// SharedKernels<real, Source>. `Source` supplies what differs per use:
//   real fetch_texel(glm::ivec3)          voxel at an integer index, clamped to the edge
//   real fetch_linear(glm::vec<3, real>)  trilinear interpolation at an index position
//   real field(glm::vec<3, real>)         the scalar field that hit search and MIP sample
// Only the members a caller uses are instantiated, so a Source provides only what it needs.

#include <cmath>

#include <glm/common.hpp>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace endocast::detail::shared {

// The shared code calls GLSL's built-ins unqualified; GLM provides them under the same names.
using namespace glm;  // NOLINT(google-build-using-namespace): confined to this namespace

template <class real_t, class Source>
struct SharedKernels {
  using real = real_t;
  using vec2 = glm::vec<2, real>;
  using vec3 = glm::vec<3, real>;
  using vec4 = glm::vec<4, real>;
  using mat3 = glm::mat<3, 3, real>;
  using ivec3 = glm::ivec3;

  const Source* source = nullptr;

  real endocast_fetch_texel(ivec3 i) { return source->fetch_texel(i); }
  real endocast_fetch_linear(vec3 p) { return source->fetch_linear(p); }
  real endocast_field(vec3 p) { return source->field(p); }

#include "shared_begin.inl"
#include "bspline_weights.inl"
#include "bspline_taps.inl"
#include "gpu_bspline.inl"
#include "curvature.inl"
#include "hit_search.inl"
#include "transition_classifier.inl"
#include "shared_end.inl"
};

/// The GLSL text of every shared unit, independent of the scalar type.
using Sources = SharedKernels<float, void>;

}  // namespace endocast::detail::shared
