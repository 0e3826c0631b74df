#pragma once
/// @file glsl_emitter.hpp
/// @brief GLSL 4.50 for the kernels, from the same source as their C++ (kernels/*.inl via
/// kernels/shared_begin.inl). Only the units a request names, and the units they need, are
/// emitted; constants are written once, in their unit.
///
/// The texture layer (emitted unless `texture_layer` is false) declares
///   uniform sampler3D endocast_volume;       // linear filtering, GL_CLAMP_TO_EDGE
///   uniform float endocast_value_scale;      // field = scale * texel + offset, e.g. HU:
///   uniform float endocast_value_offset;     //   R16 uint16 HU+1024: 65535 and -1024
/// and the fetch functions the kernels call; `endocast_field(p)` samples the filter named by
/// `field`. Positions are index space, voxel centres at integers.

#include <algorithm>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../error.hpp"

#include "shared_kernels.hpp"

namespace endocast {

/// The filter that endocast_field() samples (for hit search and MIP).
enum class GlslField { Trilinear, CubicBSpline, CubicBSplineTaps };

/// Which kernels to emit.
struct GlslRequest {
  bool bspline_taps = false;           ///< endocast_bspline_taps(p, out value, out gradient, out hessian)
  bool gpu_value = false;              ///< endocast_gpu_value(p)
  bool gpu_gradient = false;           ///< endocast_gpu_gradient(p)
  bool gpu_hessian = false;            ///< endocast_gpu_hessian(p)
  bool curvature = false;              ///< endocast_curvature(...), endocast_shape_index, endocast_curvedness
  bool hit_search = false;             ///< endocast_find_crossing, endocast_refine_*, endocast_max_along
  bool transition_classifier = false;  ///< endocast_transition_probability
  GlslField field = GlslField::CubicBSpline;
  bool texture_layer = true;
};

namespace detail {

/// Turns shared source (one line, C++ spellings) into formatted GLSL.
inline std::string to_glsl(const std::string& shared) {
  std::string s = std::regex_replace(shared, std::regex(R"(\bENDOCAST_FN\s+)"), "");
  s = std::regex_replace(s, std::regex(R"(\bENDOCAST_CONST\b)"), "const");
  s = std::regex_replace(s, std::regex(R"(\bENDOCAST_OUT\s*\(\s*(\w+)\s*\))"), "out $1");
  s = std::regex_replace(s, std::regex(R"(\bENDOCAST_INOUT\s*\(\s*(\w+)\s*\))"), "inout $1");
  s = std::regex_replace(s, std::regex(R"(\breal\b)"), "float");
  std::string out;
  int depth = 0, parens = 0;
  bool line_start = true;
  auto newline = [&] {
    while (!out.empty() && out.back() == ' ') out.pop_back();
    out += '\n';
    line_start = true;
  };
  for (char c : s) {
    if (line_start) {
      if (c == ' ') continue;
      if (c == '}') --depth;
      out.append(static_cast<std::size_t>(2 * std::max(depth, 0)), ' ');
      line_start = false;
      if (c == '}') {
        out += c;
        newline();
        continue;
      }
    }
    out += c;
    if (c == '(') ++parens;
    if (c == ')') --parens;
    if (c == '{') {
      ++depth;
      newline();
    } else if (c == '}') {
      newline();
    } else if (c == ';' && parens == 0) {
      newline();
    }
  }
  return out;
}


/// Keeps the lines of `#if FEATURE` / `#else` / `#endif` blocks that the plan's features select
/// and drops the rest, so that the emitted source holds only what the plan needs (the per-backend
/// GLSL text: the GPU ray program's main, the viewer's shading passes).
inline std::string resolve_features(const std::string& text, const std::map<std::string, bool>& features) {
  std::string out, line;
  std::vector<bool> keep;
  std::istringstream in(text);
  auto active = [&] { return std::all_of(keep.begin(), keep.end(), [](bool k) { return k; }); };
  while (std::getline(in, line)) {
    if (line.rfind("#if ", 0) == 0) {
      const auto it = features.find(line.substr(4));
      if (it == features.end()) throw Error("GLSL", "unknown feature in a GLSL template: " + line);
      keep.push_back(it->second);
    } else if (line.rfind("#else", 0) == 0 && !keep.empty()) {
      keep.back() = !keep.back();
    } else if (line.rfind("#endif", 0) == 0 && !keep.empty()) {
      keep.pop_back();
    } else if (active()) {
      out += line + "\n";
    }
  }
  return out;
}

/// Resolves the shared source's `ENDOCAST_WHEN(feature) { ... }` blocks (kernels/shared_begin.inl):
/// a block of a feature the plan has stays (as a compound statement), the others go. Throws
/// `Error` for an unknown feature or an unbalanced block.
inline std::string resolve_when(const std::string& shared, const std::map<std::string, bool>& features) {
  static const std::string marker = "ENDOCAST_WHEN(";
  std::string s = shared;
  for (std::size_t at = s.find(marker); at != std::string::npos; at = s.find(marker, at)) {
    const std::size_t close = s.find(')', at);
    const std::string name = s.substr(at + marker.size(), close - at - marker.size());
    const auto it = features.find(name);
    if (close == std::string::npos || it == features.end()) throw Error("GLSL", "unknown feature in shared source: " + name);
    const std::size_t open = s.find_first_not_of(' ', close + 1);
    if (open == std::string::npos || s[open] != '{') throw Error("GLSL", "ENDOCAST_WHEN(" + name + ") is not followed by a block");
    std::size_t end = open;
    for (int depth = 0; end < s.size(); ++end) {
      if (s[end] == '{') ++depth;
      if (s[end] == '}' && --depth == 0) break;
    }
    if (end == s.size()) throw Error("GLSL", "unbalanced block after ENDOCAST_WHEN(" + name + ")");
    s.replace(at, end + 1 - at, it->second ? s.substr(open, end + 1 - open) : std::string());
  }
  return s;
}

}  // namespace detail

/// GLSL 4.50 source (without the version directive) with the requested kernels and what they need.
inline std::string emit_glsl(const GlslRequest& r) {
  using S = detail::shared::Sources;
  const bool taps = r.bspline_taps || (r.hit_search && r.field == GlslField::CubicBSplineTaps);
  const bool value = r.gpu_value || (r.hit_search && r.field == GlslField::CubicBSpline);
  const bool gpu = value || r.gpu_gradient || r.gpu_hessian;
  const bool linear = gpu || (r.hit_search && r.field == GlslField::Trilinear);
  std::string out = "// endocast kernels, emitted from the shared C++/GLSL source\n";
  if (r.texture_layer && (linear || taps)) {
    out +=
        "uniform sampler3D endocast_volume;\n"
        "uniform float endocast_value_scale;\n"
        "uniform float endocast_value_offset;\n";
    if (linear)
      out +=
          "float endocast_fetch_linear(vec3 p) {\n"
          "  return endocast_value_scale * texture(endocast_volume, (p + 0.5) / vec3(textureSize(endocast_volume, 0))).r"
          " + endocast_value_offset;\n}\n";
    if (taps)
      out +=
          "float endocast_fetch_texel(ivec3 i) {\n"
          "  ivec3 n = textureSize(endocast_volume, 0);\n"
          "  return endocast_value_scale * texelFetch(endocast_volume, clamp(i, ivec3(0), n - 1), 0).r"
          " + endocast_value_offset;\n}\n";
  }
  if (taps || gpu) out += detail::to_glsl(S::bspline_weights_glsl);
  if (taps) out += detail::to_glsl(S::bspline_second_weights_glsl) + detail::to_glsl(S::bspline_taps_glsl);
  if (gpu) out += detail::to_glsl(S::gpu_bspline_common_glsl);
  if (value) out += detail::to_glsl(S::gpu_bspline_value_glsl);
  if (r.gpu_gradient) out += detail::to_glsl(S::gpu_bspline_gradient_glsl);
  if (r.gpu_hessian) out += detail::to_glsl(S::gpu_bspline_hessian_glsl);
  if (r.curvature) out += detail::to_glsl(S::curvature_glsl);
  if (r.hit_search) {
    switch (r.field) {
      case GlslField::Trilinear: out += "float endocast_field(vec3 p) {\n  return endocast_fetch_linear(p);\n}\n"; break;
      case GlslField::CubicBSpline: out += "float endocast_field(vec3 p) {\n  return endocast_gpu_value(p);\n}\n"; break;
      case GlslField::CubicBSplineTaps:
        out += "float endocast_field(vec3 p) {\n  float v;\n  vec3 g;\n  mat3 h;\n"
               "  endocast_bspline_taps(p, v, g, h);\n  return v;\n}\n";
        break;
    }
    out += detail::to_glsl(S::hit_search_glsl);
  }
  if (r.transition_classifier) out += detail::to_glsl(S::transition_classifier_glsl);
  return out;
}

}  // namespace endocast
