#pragma once
// The GLSL of the viewer's screen passes for a set of effects: shaders/ with the `#if` blocks of
// the switched-off effects dropped, so they are absent from what the driver compiles.

#include <map>
#include <string>

#include "viewer_settings.hpp"

namespace endocast::viewer {

/// The `#if` features of a pass and whether `s` switches each on.
std::map<std::string, bool> shading_features(const Settings& s, bool ambient_occlusion_pass);
/// A short key that tells the compiled variants apart (the features, on or off), so that a frame
/// finds its program without building the source.
std::string shading_key(const Settings& s, bool ambient_occlusion_pass);
/// The fragment shader of the ambient occlusion pass (`ambient_occlusion_pass`) or of the
/// deferred shading pass, for the effects that `s` switches on.
std::string shading_source(const Settings& s, bool ambient_occlusion_pass);
/// The vertex shader both passes share.
std::string fullscreen_vertex_source();

}  // namespace endocast::viewer
