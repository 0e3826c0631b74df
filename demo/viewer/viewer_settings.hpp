#pragma once
// The viewer's settings: every knob of the camera, the ray program and the shading passes,
// declared once in viewer_settings.def, from which the fields below and the table that the
// settings file, the command line (--set) and the GUI (with its tooltips) read are both made.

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
#define ENDOCAST_SETTING(type, name, value, group, tooltip, lo, hi) type name = value;
#include "viewer_settings.def"
#undef ENDOCAST_SETTING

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
