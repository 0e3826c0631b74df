#include <cmath>
#include <cstdio>
#include <iostream>
#include <variant>

#include <endocast/io/png.hpp>
#include <endocast/render/slice.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast slice FILE|--phantom --out PNG [options]

Writes an axis-aligned slice as an 8-bit PNG with square pixels, +y (or +z for --axis y) up.

Options:
  --out PNG        the picture to write (required)
  --axis A         x, y or z (default z)
  --index N        slice index along the axis (default: the middle)
  --at X,Y,Z       or: the slice through this world point in mm
  --window W       window width in HU (default 1800)
  --level L        window centre in HU (default 100)
)";
}  // namespace

int run_slice(const Arguments& args) {
  const std::string out = args.required("out");
  const std::string axis_name = args.text("axis", "z");
  if (axis_name != "x" && axis_name != "y" && axis_name != "z") throw UsageError("--axis must be x, y or z");
  const Axis axis = axis_name == "x" ? Axis::X : axis_name == "y" ? Axis::Y : Axis::Z;
  const double window = args.number("window", 1800.0), level = args.number("level", 100.0);
  if (!(window > 0)) throw UsageError("--window must be positive");
  if (args.has("index") && args.has("at")) throw UsageError("give --index or --at, not both");

  const Input in = load_input(args);
  const Geometry& g = geometry(in.volume);
  const int a = static_cast<int>(axis);
  std::uint64_t index = g.size[a] / 2;
  if (args.has("index")) {
    index = static_cast<std::uint64_t>(args.integer("index", 0, 0, static_cast<std::int64_t>(g.size[a]) - 1));
  } else if (args.has("at")) {
    const double i = g.world_to_index(args.vec3("at", {0, 0, 0}))[a];
    if (!(i > -0.5 && i < double(g.size[a]) - 0.5))
      throw UsageError("--at lies outside the volume along axis " + axis_name);
    index = static_cast<std::uint64_t>(std::lround(i));
  }
  const Image8 img = std::visit([&](const auto& v) { return slice_image(v, axis, index, window, level); }, in.volume);
  write_png(out, img.width, img.height, 1, img.pixels.data());
  std::printf("wrote %s: %s slice %llu of %s, %u x %u pixels, window %g HU, level %g HU\n", out.c_str(),
              axis_name.c_str(), static_cast<unsigned long long>(index), in.name.c_str(), img.width, img.height,
              window, level);
  return 0;
}

Command slice_command() {
  return {"slice", "write an axis-aligned slice as a PNG, with a window/level in HU", help, true, {"out", "axis", "index", "at", "window", "level"}, {}, run_slice};
}

}  // namespace endocast::cli
