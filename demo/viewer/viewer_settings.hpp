#pragma once
// The viewer's settings: every knob of the camera, the ray program and the shading passes, in
// one table that the settings file, the command line (--set) and the GUI (with its tooltips)
// all read, so a knob is declared once.

#include <cstddef>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include <endocast/render/camera.hpp>
#include <endocast/render/params.hpp>

#include "procedural_textures.hpp"

namespace endocast::viewer {

struct Settings {
  // camera
  bool fisheye = true;
  float fov_degrees = 120;
  float move_speed_mm_s = 15;
  float mouse_degrees_per_px = 0.2f;
  float clearance_mm = 2;
  float flight_speed_mm_s = 12;
  // ray program
  bool cleansing = true;
  bool paper_classifier = false;   // the paper's classifier and fixed values instead of the default
  bool derive_thresholds = true;   // thresholds and cue edges from the volume (off: the values below)
  float iso_hu = -500;
  float second_iso_hu = 300;
  float mip_lo_hu = 250, mip_hi_hu = 450;
  float gradient_lo = 500, gradient_hi = 900;
  float level_tolerance_voxels = 1.5f;
  float decide_lo = 0.35f, decide_hi = 0.65f;
  float w_gradient = 0.5f, w_gravity = 0.5f;
  float align_lo = 0.3f, align_hi = 0.9f;
  float step_voxels = 0.5f;
  int refine_steps = 10;
  int mip_samples = 5;
  int k = 12;
  int subsamples = 4;
  float gravity_x = 0, gravity_y = 1, gravity_z = 0;  // LPS: supine
  float render_scale = 1;
  float motion_scale = 0.5f;
  // lighting
  float shininess = 40;
  float specular = 0.35f;
  float attenuation_per_mm = 0.02f;
  // mucosa
  bool perlin_normals = true;
  float bump_strength = 0.3f;
  float noise_scale_mm = 3;
  bool perlin_colour = true;
  bool vessels = true;
  float vessel_scale_mm = 35;
  // ambient occlusion
  bool ambient_occlusion = true;
  float ao_radius_mm = 6;
  float ao_strength = 1.6f;
  bool ao_halo = false;
  // fluid, mask, polyps
  bool fluid_translucency = true;
  float fluid_density_per_mm = 0.05f;
  bool mask_colouring = true;
  bool polyp_enhancement = true;
  bool unseen_tint = true;  // where what is seen is tracked (--coverage, key U)
  float polyp_curvature_per_mm = PolypLookupDefaults::curvature_per_mm;
  float polyp_roundness = PolypLookupDefaults::roundness;
  // MPR plane
  bool mpr_plane = false;
  bool mpr_cleansed = false;
  float mpr_distance_mm = 18;
  float mpr_size_mm = 16;
  float mpr_border_mm = 4;
  float mpr_yaw_degrees = 65;
  float mpr_pitch_degrees = -15;
  float mpr_cut_mm = 10;
  float mpr_window_hu = 1800;
  float mpr_level_hu = 100;
  // what is shown
  int buffer_view = 0;  // 0 shaded, then the G-buffers one by one
  bool show_gui = true;
  bool show_timings = true;

  /// The ray program's camera model and knobs.
  [[nodiscard]] RenderParams render_params() const;
  [[nodiscard]] Camera::Model camera_model() const { return fisheye ? Camera::Model::Fisheye : Camera::Model::Pinhole; }
};

/// Names of the buffer views (`buffer_view`), 0 first.
const std::vector<const char*>& buffer_view_names();

/// One knob: its name in files and on the command line, its group and tooltip, its range.
struct SettingInfo {
  const char* name;
  const char* group;
  const char* help;
  std::variant<bool Settings::*, int Settings::*, float Settings::*> member;
  double lo = 0, hi = 1;
};
const std::vector<SettingInfo>& setting_table();

/// Sets `name` from text; false (and `why`) when the name is unknown or the value is bad
/// (not a number, not finite, out of range), leaving the setting as it was.
bool set_setting(Settings& s, const std::string& name, const std::string& value, std::string& why);

/// Reads "name = value" lines ('#' starts a comment). Bad lines are skipped with a warning each
/// ("LINE: what"), never an exception; input beyond 1 MiB or lines beyond 4096 characters are
/// warned about and ignored.
Settings parse_settings(const std::string& text, std::vector<std::string>& warnings, Settings base = {});
std::string format_settings(const Settings& s);

/// $XDG_CONFIG_HOME/endocast/viewer.conf, else ~/.config/endocast/viewer.conf; empty when
/// neither variable is set.
std::filesystem::path default_settings_path();
/// Loads a settings file; a missing file gives the defaults without warnings.
Settings load_settings(const std::filesystem::path& path, std::vector<std::string>& warnings);
/// Writes atomically (temporary file and rename). Throws `Error` when it cannot.
void save_settings(const std::filesystem::path& path, const Settings& s);

}  // namespace endocast::viewer
