// The camera as a JSON file (render/camera_file.hpp) and the JSON reader under it
// (detail/json_reader.hpp): round trips that give the same rays, and every malformed file named.
#include <endocast/detail/json_reader.hpp>
#include <endocast/render/camera_file.hpp>
#include <endocast/io/detail/file_io.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../test_util.hpp"

using namespace endocast;

namespace {

std::filesystem::path write_json(const std::string& name, const std::string& text) {
  const auto path = test::temp_dir() / name;
  detail::write_text_file(path, text);
  return path;
}

void expect_camera_error(const std::string& text, const std::string& needle) {
  const auto path = write_json("bad.json", text);
  try {
    (void)read_camera_json(path);
    ADD_FAILURE() << "no error for " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path.string()) << e.what();
    EXPECT_NE(e.reason().find(needle), std::string::npos) << "expected '" << needle << "', got: " << e.what();
  }
}

}  // namespace

TEST(JsonReader, ReadsWhatJsonHolds) {
  const detail::JsonValue v = detail::parse_json(
      R"( {"a": [1, -2.5e3, 0, true, false, null], "s": "q\"\\\/\n\u00e9\ud83d\ude00", "o": {}} )", "t");
  ASSERT_EQ(v.kind, detail::JsonValue::Kind::Object);
  const detail::JsonValue* a = v.find("a");
  ASSERT_TRUE(a && a->array.size() == 6);
  EXPECT_EQ(a->array[1].number, -2500.0);
  EXPECT_TRUE(a->array[3].boolean);
  EXPECT_EQ(a->array[5].kind, detail::JsonValue::Kind::Null);
  EXPECT_EQ(v.find("s")->string, "q\"\\/\n\xc3\xa9\xf0\x9f\x98\x80");
  EXPECT_EQ(v.find("o")->kind, detail::JsonValue::Kind::Object);
  EXPECT_EQ(v.find("missing"), nullptr);
}

TEST(JsonReader, MalformedTextIsNamedWithItsByte) {
  const std::pair<const char*, const char*> cases[] = {
      {"", "unexpected end"},
      {"{\"a\": 1,}", "expected a quoted key"},
      {"[1 2]", "expected ',' or ']'"},
      {"{\"a\": 1, \"a\": 2}", "appears twice"},
      {"01", "text after the JSON value"},
      {"1.", "malformed number"},
      {"-", "malformed number"},
      {"1e999", "beyond double's range"},
      {"\"a\nb\"", "control character"},
      {"\"\\ud800\"", "lone surrogate"},
      {"\"abc", "closing quote"},
      {"nul", "unexpected character"},
      {"[1] x", "text after"},
  };
  for (const auto& [text, needle] : cases) {
    try {
      (void)detail::parse_json(text, "f.json");
      ADD_FAILURE() << "no error for '" << text << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), "f.json");
      EXPECT_NE(e.reason().find(needle), std::string::npos) << text << ": " << e.what();
      EXPECT_NE(e.reason().find("at byte"), std::string::npos) << e.what();
    }
  }
  // nesting is bounded: 10,000 brackets are an error, not a stack overflow
  EXPECT_THROW((void)detail::parse_json(std::string(10000, '['), "deep"), Error);
  EXPECT_NO_THROW((void)detail::parse_json(std::string(60, '[') + std::string(60, ']'), "deep"));
}

TEST(CameraFile, WritesAndReadsBackTheSameRays) {
  for (const Camera::Model model : {Camera::Model::Fisheye, Camera::Model::Pinhole}) {
    Camera c;
    c.eye = {102.25, -105.5, 129.125};
    c.direction = {0.3, -0.14, 0.99};  // not unit: the file holds the unit direction
    c.up = {0, -0.2, 1};               // not orthogonal: the file holds the up the picture uses
    c.model = model;
    c.fov_degrees = model == Camera::Model::Pinhole ? 75 : 140;
    const auto path = write_json("camera.json", camera_json(c));
    const Camera back = read_camera_json(path);
    EXPECT_EQ(back.model, c.model);
    EXPECT_EQ(back.fov_degrees, c.fov_degrees);
    EXPECT_EQ(back.eye, c.eye);
    for (std::uint32_t y = 0; y < 64; y += 7)
      for (std::uint32_t x = 0; x < 64; x += 7) {
        const auto r0 = c.ray(x, y, 64, 64), r1 = back.ray(x, y, 64, 64);
        ASSERT_EQ(r0.has_value(), r1.has_value());
        if (r0) {
          EXPECT_LT(glm::length(*r0 - *r1), 1e-12) << x << ", " << y;
        }
      }
  }
}

TEST(CameraFile, DefaultsAndBadFilesAreNamed) {
  const Camera minimal = read_camera_json(write_json("min.json", R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1]})"));
  EXPECT_EQ(minimal.model, Camera::Model::Fisheye);
  EXPECT_EQ(minimal.fov_degrees, 120.0);
  expect_camera_error(R"({"look": [0, 0, 1]})", "needs \"eye_mm\"");
  expect_camera_error(R"({"eye_mm": [1, 2], "look": [0, 0, 1]})", "array of 3 numbers");
  expect_camera_error(R"({"eye_mm": [1, 2, "x"], "look": [0, 0, 1]})", "array of 3 numbers");
  expect_camera_error(R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1], "lens": "wide"})", "\"lens\" must be");
  expect_camera_error(R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1], "frame": "RAS"})", "must be \"LPS\"");
  expect_camera_error(R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1], "up": [0, 0, 2]})", "parallel");
  expect_camera_error(R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1], "fov_degrees": 400})", "field of view");
  expect_camera_error(R"([1, 2, 3])", "one JSON object");
  expect_camera_error(R"({"eye_mm": [1, 2, 3], "look": [0, 0, 1])", "expected ',' or '}'");
  try {
    (void)read_camera_json(test::temp_dir() / "absent.json");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_NE(e.reason().find("no such camera file"), std::string::npos) << e.what();
  }
}
