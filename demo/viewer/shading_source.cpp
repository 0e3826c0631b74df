#include "shading_source.hpp"

#include <endocast/render/gbuffers.hpp>
#include <endocast/kernels/glsl_emitter.hpp>

#include "viewer_shaders.hpp"

namespace endocast::viewer {

std::map<std::string, bool> shading_features(const Settings& s, bool ambient_occlusion_pass) {
  if (ambient_occlusion_pass) return {{"ENDOCAST_AO_HALO", s.ao_halo}};
  return {{"ENDOCAST_PERLIN_COLOUR", s.perlin_colour}, {"ENDOCAST_PERLIN_NORMALS", s.perlin_normals},
          {"ENDOCAST_VESSELS", s.vessels},             {"ENDOCAST_POLYPS", s.polyp_enhancement},
          {"ENDOCAST_MASK", s.mask_colouring},         {"ENDOCAST_AO", s.ambient_occlusion},
          {"ENDOCAST_FLUID", s.fluid_translucency},    {"ENDOCAST_MPR", s.mpr_plane},
          {"ENDOCAST_UNSEEN", s.unseen_tint}};
}

std::string shading_key(const Settings& s, bool ambient_occlusion_pass) {
  std::string key = ambient_occlusion_pass ? "ao:" : "shading:";
  for (const auto& [name, on] : shading_features(s, ambient_occlusion_pass)) key += on ? '1' : '0';
  return key;
}

std::string shading_source(const Settings& s, bool ambient_occlusion_pass) {
  std::string text = "#version 450\n" + gbuffer_glsl_defines();
  text += shader_sources::gbuffer_access;
  const auto features = shading_features(s, ambient_occlusion_pass);
  if (ambient_occlusion_pass) return text + detail::resolve_features(shader_sources::ambient_occlusion, features);
  if (s.perlin_normals || s.perlin_colour) text += shader_sources::perlin_noise;
  return text + detail::resolve_features(shader_sources::deferred_shading, features);
}

std::string fullscreen_vertex_source() { return shader_sources::fullscreen; }

}  // namespace endocast::viewer
