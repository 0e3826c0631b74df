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
#define ENDOCAST_SETTING(type, name, value, group, tooltip, lo, hi) {#name, group, tooltip, &S::name, lo, hi},
#include "viewer_settings.def"
#undef ENDOCAST_SETTING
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
