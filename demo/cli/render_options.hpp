#pragma once
// Camera and ray-program options shared by `render` and `report`, and writing the buffers.

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <endocast/render/camera.hpp>
#include <endocast/render/gbuffers.hpp>
#include <endocast/render/params.hpp>

#include "arguments.hpp"
#include "input.hpp"

namespace endocast::cli {

const std::set<std::string>& render_option_names();
const char* render_options_help();

/// The cleansing options (classifier, thresholds, partial-volume pass, gravity) that `render`
/// and `export-mesh` share, their help, and how they set RenderParams (NaN fields stay to be
/// derived from the volume).
const std::set<std::string>& classifier_option_names();
std::string classifier_options_help();
void apply_classifier_options(const Arguments& args, RenderParams& q);
/// The renderer's parameters for a command that follows its classifier without rendering
/// (export-mesh, cleanse): the input's gravity, then the cleansing options, validated (a usage
/// error names a bad value); what is left NaN is derived from the volume.
RenderParams classifier_params(const Arguments& args, const Input& in);
/// One line with every value of resolved parameters (what `render` prints).
std::string describe_params(const RenderParams& q);

struct RenderSetup {
  Camera camera;
  RenderParams params;
  std::uint32_t width = 512, height = 512;
};

/// --size-px WxH (1..8192 each), or the defaults given; throws UsageError naming a bad value.
std::pair<std::uint32_t, std::uint32_t> size_px_option(const Arguments& args, std::uint32_t width, std::uint32_t height);

/// Camera from --pose N (the phantom's evaluation poses) or --eye/--look/--up, and the ray
/// program's knobs. Throws UsageError for bad values, Error for a camera outside the volume.
RenderSetup render_setup(const Arguments& args, const Input& in);

/// DIR/shaded.png, DIR/<buffer>.png and DIR/<buffer>.nrrd for every buffer.
void write_buffers(const std::filesystem::path& dir, const RenderBuffers& b, const Camera& camera);

}  // namespace endocast::cli
