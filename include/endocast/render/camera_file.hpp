#pragma once
/// @file camera_file.hpp
/// @brief A camera as a small JSON file, to reproduce a view: `camera_json` writes
/// {"frame": "LPS", "eye_mm": [x, y, z], "look": [x, y, z], "up": [x, y, z], "fov_degrees": F,
/// "lens": "fisheye"|"pinhole"} (world mm; look and up unit vectors, up made orthogonal to look
/// as the picture uses it); `read_camera_json` reads it back.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../detail/json_reader.hpp"
#include "../detail/json_writer.hpp"
#include "camera.hpp"

namespace endocast {

/// The camera as JSON (see the file comment): what the picture used, so that reading it back
/// renders the same picture.
inline std::string camera_json(const Camera& c) {
  const Camera::Basis b = c.basis();
  detail::JsonWriter j;
  j.object_begin();
  j.field("frame", "LPS");
  j.field("eye_mm", c.eye);
  j.field("look", b.f);
  j.field("up", b.u);
  j.field("fov_degrees", c.fov_degrees);
  j.field("lens", c.model == Camera::Model::Pinhole ? "pinhole" : "fisheye");
  j.object_end();
  return j.str();
}

/// Reads a camera written by `camera_json` (or by hand): "eye_mm" and "look" required; "up"
/// (default: none, `Camera`'s), "fov_degrees" (default 120) and "lens" (default "fisheye")
/// optional; "frame", when present, must be "LPS". Other keys are ignored. Throws `Error` naming
/// the file for a missing or unreadable file (over 64 KiB: not a camera), malformed JSON, a
/// missing or mistyped field, or a camera `Camera::validate` refuses.
inline Camera read_camera_json(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(name, "no such camera file (or not a regular file)");
  if (std::filesystem::file_size(path, ec) > (1u << 16) || ec) throw Error(name, "larger than 64 KiB: not a camera file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw Error(name, "cannot be read");
  const detail::JsonValue doc = detail::parse_json(text.str(), name);
  if (doc.kind != detail::JsonValue::Kind::Object) throw Error(name, "a camera file holds one JSON object");
  auto vec = [&](const char* key, bool required, glm::dvec3 fallback) {
    const detail::JsonValue* v = doc.find(key);
    if (!v) {
      if (required) throw Error(name, std::string("the camera needs \"") + key + "\": [x, y, z]");
      return fallback;
    }
    if (v->kind != detail::JsonValue::Kind::Array || v->array.size() != 3)
      throw Error(name, std::string("\"") + key + "\" must be an array of 3 numbers");
    glm::dvec3 out;
    for (int i = 0; i < 3; ++i) {
      if (v->array[std::size_t(i)].kind != detail::JsonValue::Kind::Number)
        throw Error(name, std::string("\"") + key + "\" must be an array of 3 numbers");
      out[i] = v->array[std::size_t(i)].number;
    }
    return out;
  };
  if (const detail::JsonValue* frame = doc.find("frame"))
    if (frame->kind != detail::JsonValue::Kind::String || frame->string != "LPS")
      throw Error(name, "\"frame\" must be \"LPS\" (endocast's world frame)");
  Camera c;
  c.eye = vec("eye_mm", true, {});
  c.direction = vec("look", true, {});
  c.up = vec("up", false, c.up);
  if (const detail::JsonValue* fov = doc.find("fov_degrees")) {
    if (fov->kind != detail::JsonValue::Kind::Number) throw Error(name, "\"fov_degrees\" must be a number");
    c.fov_degrees = fov->number;
  }
  if (const detail::JsonValue* lens = doc.find("lens")) {
    if (lens->kind != detail::JsonValue::Kind::String || (lens->string != "fisheye" && lens->string != "pinhole"))
      throw Error(name, "\"lens\" must be \"fisheye\" or \"pinhole\"");
    c.model = lens->string == "pinhole" ? Camera::Model::Pinhole : Camera::Model::Fisheye;
  }
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error(name, e.reason());
  }
  return c;
}

}  // namespace endocast
