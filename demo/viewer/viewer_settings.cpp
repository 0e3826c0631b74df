#include "viewer_settings.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

#include <endocast/error.hpp>

namespace endocast::viewer {

RenderParams Settings::render_params() const {
  RenderParams q = paper_classifier ? RenderParams::paper() : RenderParams{};
  if (!derive_thresholds || paper_classifier) {
    q.iso_hu = iso_hu;
    q.second_iso_hu = second_iso_hu;
    q.classifier.mip_lo_hu = mip_lo_hu, q.classifier.mip_hi_hu = mip_hi_hu;
    q.classifier.gradient_lo = gradient_lo, q.classifier.gradient_hi = gradient_hi;
  }
  q.classifier.level_tolerance_voxels = level_tolerance_voxels;
  q.classifier.decide_lo = std::min(decide_lo, decide_hi), q.classifier.decide_hi = std::max(decide_lo, decide_hi);
  q.classifier.w_gradient = w_gradient, q.classifier.w_gravity = w_gravity;
  q.classifier.align_lo = align_lo, q.classifier.align_hi = align_hi;
  q.step_voxels = step_voxels;
  q.refine_steps = refine_steps;
  q.classifier.mip_samples = mip_samples;
  q.k = k;
  q.subsamples = subsamples;
  q.gravity = glm::dvec3(gravity_x, gravity_y, gravity_z);
  return q;
}

const std::vector<const char*>& buffer_view_names() {
  static const std::vector<const char*> names{"shaded",     "depth",         "initial depth", "fluid depth",
                                              "normal",     "position",      "high intensity", "reconstructed",
                                              "curvature k1, k2", "ambient occlusion"};
  return names;
}

const std::vector<SettingInfo>& setting_table() {
  using S = Settings;
  static const std::vector<SettingInfo> table{
      {"fisheye", "Camera", "Equidistant fisheye lens (as an endoscope); off: pinhole", &S::fisheye},
      {"fov_degrees", "Camera", "Field of view: the image circle (fisheye) or the image height (pinhole), degrees", &S::fov_degrees, 20, 179},
      {"move_speed_mm_s", "Camera", "Flight speed for W/A/S/D, mm per second (mouse wheel changes it)", &S::move_speed_mm_s, 0.5, 200},
      {"mouse_degrees_per_px", "Camera", "Mouse look: degrees per pixel of mouse motion (drag with the right button)", &S::mouse_degrees_per_px, 0.01, 2},
      {"clearance_mm", "Camera", "The camera keeps this distance from the wall when flying", &S::clearance_mm, 0, 20},
      {"flight_speed_mm_s", "Camera", "Speed of the automatic flight along the centreline, mm per second", &S::flight_speed_mm_s, 0.5, 200},
      {"cleansing", "Ray program", "Cleansing of tagged fluid (off: the plain first iso-surface, the baseline)", &S::cleansing},
      {"paper_classifier", "Ray program", "The paper's classifier with its fixed thresholds and cue edges, blended (off: levels found once per volume, decided)", &S::paper_classifier},
      {"derive_thresholds", "Ray program", "Thresholds and cue edges derived from the volume (its histogram, fluid and edges); off: the values below", &S::derive_thresholds},
      {"iso_hu", "Ray program", "First surface threshold (air to soft tissue), HU (when not derived)", &S::iso_hu, -1000, 200},
      {"second_iso_hu", "Ray program", "Second, inverted surface threshold (tagged fluid to soft tissue), HU (when not derived)", &S::second_iso_hu, 0, 2000},
      {"mip_lo_hu", "Ray program", "Classifier: MIP behind the surface below this is no tagged material, HU (when not derived)", &S::mip_lo_hu, 0, 2000},
      {"mip_hi_hu", "Ray program", "Classifier: MIP above this is tagged material for sure, HU (when not derived)", &S::mip_hi_hu, 0, 2000},
      {"gradient_lo", "Ray program", "Classifier: gradient below this lowers p, HU/mm (when not derived)", &S::gradient_lo, 0, 5000},
      {"gradient_hi", "Ray program", "Classifier: gradient of an air-fluid edge, HU/mm (when not derived)", &S::gradient_hi, 0, 5000},
      {"level_tolerance_voxels", "Ray program", "Classifier: a hit this close to a measured fluid level lies on it, voxels", &S::level_tolerance_voxels, 0.1, 8},
      {"decide_lo", "Ray program", "Classifier: p below this becomes 0 (decided)", &S::decide_lo, 0, 1},
      {"decide_hi", "Ray program", "Classifier: p above this becomes 1 (decided); between, blended", &S::decide_hi, 0, 1},
      {"w_gradient", "Ray program", "Classifier: how much a soft edge lowers p", &S::w_gradient, 0, 1},
      {"w_gravity", "Ray program", "Classifier: how much a normal tilted from gravity lowers p", &S::w_gravity, 0, 1},
      {"align_lo", "Ray program", "Classifier: dot(normal, up) below which the gravity cue is 0", &S::align_lo, -1, 1},
      {"align_hi", "Ray program", "Classifier: dot(normal, up) above which the gravity cue is 1", &S::align_hi, -1, 1},
      {"step_voxels", "Ray program", "March step of the first search, voxels", &S::step_voxels, 0.05, 2},
      {"refine_steps", "Ray program", "Hitpoint refinement (bisection) steps; each halves the error", &S::refine_steps, 0, 30},
      {"mip_samples", "Ray program", "n: samples of the maximum intensity behind the surface (the classifier)", &S::mip_samples, 1, 16},
      {"k", "Ray program", "Partial-volume steps at normal incidence: s = floor(k |N.D|)", &S::k, 0, 64},
      {"subsamples", "Ray program", "Linear sub-samples between successive tricubic samples of the partial-volume pass", &S::subsamples, 0, 16},
      {"gravity_x", "Ray program", "Gravity direction, x (the fluid level is orthogonal to it)", &S::gravity_x, -1, 1},
      {"gravity_y", "Ray program", "Gravity direction, y", &S::gravity_y, -1, 1},
      {"gravity_z", "Ray program", "Gravity direction, z", &S::gravity_z, -1, 1},
      {"render_scale", "Ray program", "Ray program resolution as a fraction of the window (lower is faster)", &S::render_scale, 0.125, 1},
      {"motion_scale", "Ray program", "While the camera moves, the resolution is render_scale times this; the full picture follows when it stops (1: always full)", &S::motion_scale, 0.125, 1},
      {"shininess", "Lighting", "Blinn-Phong exponent of the headlight's highlight", &S::shininess, 1, 256},
      {"specular", "Lighting", "Strength of the specular highlight", &S::specular, 0, 2},
      {"attenuation_per_mm", "Lighting", "Headlight distance attenuation 1 / (1 + a d + (a d)^2 / 4), a per mm", &S::attenuation_per_mm, 0, 0.2},
      {"perlin_normals", "Mucosa", "Perlin-noise distortion of the normals (wet, uneven highlights)", &S::perlin_normals},
      {"bump_strength", "Mucosa", "Strength of the normal distortion", &S::bump_strength, 0, 1},
      {"noise_scale_mm", "Mucosa", "Size of the noise features, mm", &S::noise_scale_mm, 0.3, 30},
      {"perlin_colour", "Mucosa", "Procedural Perlin-noise colour variation of the mucosa", &S::perlin_colour},
      {"vessels", "Mucosa", "Tri-planar vessel texture (procedural), blended by the normal", &S::vessels},
      {"vessel_scale_mm", "Mucosa", "Size of one vessel texture tile, mm", &S::vessel_scale_mm, 5, 200},
      {"ambient_occlusion", "Ambient occlusion", "Screen-space ambient occlusion from the depth buffer", &S::ambient_occlusion},
      {"ao_radius_mm", "Ambient occlusion", "Sampling radius, mm at the surface", &S::ao_radius_mm, 0.5, 30},
      {"ao_strength", "Ambient occlusion", "How dark occluded areas get", &S::ao_strength, 0, 3},
      {"ao_halo", "Ambient occlusion", "Alternative parameterisation: no range check, so depth discontinuities cast halo shadows", &S::ao_halo},
      {"fluid_translucency", "Fluid", "Show the removed fluid as a translucent layer, by the depth between the first and the final surface", &S::fluid_translucency},
      {"fluid_density_per_mm", "Fluid", "Opacity of the fluid per mm of its depth", &S::fluid_density_per_mm, 0.005, 2},
      {"mask_colouring", "Fluid", "Colour the reconstructed areas (where the surface is not the first one: artifacts possible)", &S::mask_colouring},
      {"polyp_enhancement", "Polyps", "Colour polyp-like caps (both principal curvatures positive) through a k1-k2 lookup", &S::polyp_enhancement},
      {"polyp_curvature_per_mm", "Polyps", "Smallest curvature of a highlighted cap, 1/mm (1/radius)", &S::polyp_curvature_per_mm, 0.01, 1},
      {"polyp_roundness", "Polyps", "Smallest k2 / k1 of a highlighted cap: higher leaves elongated bumps and fold crests plain (0: off)", &S::polyp_roundness, 0, 1},
      {"unseen_tint", "Coverage", "Tint the wall that no frame has shown yet at a usable distance and angle (while what is seen is tracked: --coverage or key U)", &S::unseen_tint},
      {"mpr_plane", "MPR plane", "A plane with the original intensities that moves and rotates with the camera", &S::mpr_plane},
      {"mpr_cleansed", "MPR plane", "The plane shows the cleansed volume (tagged material turned to air, as `endocast cleanse` writes it; made when first shown)", &S::mpr_cleansed},
      {"mpr_distance_mm", "MPR plane", "Distance of the plane's centre ahead of the camera, mm", &S::mpr_distance_mm, 1, 200},
      {"mpr_size_mm", "MPR plane", "Half the side of the square plane, mm", &S::mpr_size_mm, 2, 200},
      {"mpr_border_mm", "MPR plane", "Width of the transparent, depth-tested border, mm", &S::mpr_border_mm, 0, 50},
      {"mpr_yaw_degrees", "MPR plane", "Rotation of the plane about the camera's up axis, degrees", &S::mpr_yaw_degrees, -180, 180},
      {"mpr_pitch_degrees", "MPR plane", "Rotation of the plane about the camera's right axis, degrees (0 faces the camera)", &S::mpr_pitch_degrees, -90, 90},
      {"mpr_cut_mm", "MPR plane", "How deep the plane's centre cuts through the surface, mm", &S::mpr_cut_mm, 0, 100},
      {"mpr_window_hu", "MPR plane", "1D transfer function of the plane: window width, HU", &S::mpr_window_hu, 1, 5000},
      {"mpr_level_hu", "MPR plane", "1D transfer function of the plane: window centre, HU", &S::mpr_level_hu, -1000, 3000},
      {"buffer_view", "View", "What is shown: the shaded picture or one G-buffer (keys 0-9)", &S::buffer_view, 0, 9},
      {"show_gui", "View", "The settings panel (key G)", &S::show_gui},
      {"show_timings", "View", "The overlay with the frame time and the time of each pass (key T)", &S::show_timings},
  };
  return table;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// A value quoted in a warning: escaped and cut, so that a hostile settings line stays one readable line.
std::string quote_value(const std::string& v) { return "'" + detail::printable(v, 80, false) + "'"; }

bool parse_bool(const std::string& v, bool& out) {
  if (v == "1" || v == "true" || v == "on" || v == "yes") return out = true, true;
  if (v == "0" || v == "false" || v == "off" || v == "no") return out = false, true;
  return false;
}

}  // namespace

bool set_setting(Settings& s, const std::string& name, const std::string& value_text, std::string& why) {
  const std::string value = trim(value_text);
  for (const SettingInfo& info : setting_table()) {
    if (name != info.name) continue;
    if (auto* b = std::get_if<bool Settings::*>(&info.member)) {
      bool v = false;
      if (!parse_bool(value, v)) return why = quote_value(value) + " is not a truth value (use 1/0, true/false, on/off)", false;
      s.*(*b) = v;
      return true;
    }
    double v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(v))
      return why = quote_value(value) + " is not a finite number", false;
    if (v < info.lo || v > info.hi) {
      char range[96];
      std::snprintf(range, sizeof range, "%g is outside [%g, %g]", v, info.lo, info.hi);
      return why = range, false;
    }
    if (auto* i = std::get_if<int Settings::*>(&info.member)) {
      if (v != std::floor(v)) return why = quote_value(value) + " is not an integer", false;
      s.*(*i) = int(v);
    } else {
      s.*std::get<float Settings::*>(info.member) = float(v);
    }
    return true;
  }
  return why = "unknown setting " + quote_value(name), false;
}

Settings parse_settings(const std::string& text, std::vector<std::string>& warnings, Settings base) {
  constexpr std::size_t max_bytes = 1 << 20, max_line = 4096;
  if (text.size() > max_bytes) {
    warnings.push_back("the settings are larger than 1 MiB: ignored");
    return base;
  }
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = std::to_string(number) + ": ";
    if (line.size() > max_line) {
      warnings.push_back(where + "line longer than 4096 characters: ignored");
      continue;
    }
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      warnings.push_back(where + "expected 'name = value', got " + quote_value(line));
      continue;
    }
    std::string why;
    if (!set_setting(base, trim(line.substr(0, eq)), line.substr(eq + 1), why)) warnings.push_back(where + why + ": ignored");
  }
  return base;
}

std::string format_settings(const Settings& s) {
  std::string out = "# endocast-viewer settings (name = value); bad lines are ignored with a warning\n";
  const char* group = "";
  for (const SettingInfo& info : setting_table()) {
    if (std::string(group) != info.group) out += std::string("\n# ") + (group = info.group) + "\n";
    char value[64];
    if (auto* b = std::get_if<bool Settings::*>(&info.member)) std::snprintf(value, sizeof value, "%d", int(s.*(*b)));
    else if (auto* i = std::get_if<int Settings::*>(&info.member)) std::snprintf(value, sizeof value, "%d", s.*(*i));
    else std::snprintf(value, sizeof value, "%.9g", double(s.*std::get<float Settings::*>(info.member)));
    out += std::string(info.name) + " = " + value + "\n";
  }
  return out;
}

std::filesystem::path default_settings_path() {
  if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) return std::filesystem::path(x) / "endocast" / "viewer.conf";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".config" / "endocast" / "viewer.conf";
  return {};
}

Settings load_settings(const std::filesystem::path& path, std::vector<std::string>& warnings) {
  std::error_code ec;
  if (path.empty()) return {};
  const bool exists = std::filesystem::exists(path, ec);
  if (ec) {  // a symbolic link loop, a folder without permission, ...: say so, use the defaults
    warnings.push_back(path.string() + ": cannot be read (" + ec.message() + "): the defaults apply");
    return {};
  }
  if (!exists) {
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec)))
      warnings.push_back(path.string() + ": a symbolic link to nothing: the defaults apply");
    return {};
  }
  if (std::filesystem::file_size(path, ec) > (1u << 20) || ec) {
    warnings.push_back(path.string() + ": larger than 1 MiB or unreadable: ignored");
    return {};
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  std::vector<std::string> local;
  Settings s = parse_settings(text.str(), local);
  for (auto& w : local) warnings.push_back(path.string() + ":" + w);
  return s;
}

void save_settings(const std::filesystem::path& path, const Settings& s) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << format_settings(s);
    if (!out.flush()) {
      out.close();
      std::filesystem::remove(tmp, ec);
      throw Error(path.string(), "cannot write the settings file");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path.string(), "cannot replace the settings file: " + ec.message());
  }
}

}  // namespace endocast::viewer
