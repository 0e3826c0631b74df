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

Writes a slice as an 8-bit PNG with square pixels: in a patient plane (--plane), in the
radiological convention with the orientation letters at the edges (axial and coronal: the
patient's right on the left; sagittal: anterior on the left; superior up), whatever order the
file stores its slices in; or along an index axis (--axis, the default), +y (or +z for --axis y)
up, as the voxels are stored.

Options:
  --out PNG        the picture to write (required)
  --plane P        axial, coronal or sagittal (LPS world axes), through --at (default: the
                   volume's centre), covering the whole volume
  --pixel MM       --plane: pixel size (default: the smallest spacing)
  --no-letters     --plane: leave out the orientation letters
  --axis A         or: the index axis x, y or z (default z)
  --index N        slice index along the axis (default: the middle)
  --at X,Y,Z       or: the slice through this world point in mm
  --window W       window width in HU (default 1800)
  --level L        window centre in HU (default 100)
  --cleansed       show the cleansed volume (tagged material turned to air, as `endocast
                   cleanse` writes it; its options --band, the classifier's and the
                   centreline's apply)
)";

void show_cleansed(const Arguments& args, Input& in) {
  CleansedInput c = cleanse_input(args, in);
  std::printf("%s\n", c.summary.c_str());
  in.volume = std::move(c.volume);
}
}  // namespace

int run_slice(const Arguments& args) {
  const std::string out = args.required("out");
  const double window = args.number("window", 1800.0), level = args.number("level", 100.0);
  if (!(window > 0)) throw UsageError("--window must be positive");
  if (args.has("index") && args.has("at")) throw UsageError("give --index or --at, not both");
  if (args.has("plane")) {
    if (args.has("axis") || args.has("index")) throw UsageError("--plane is a patient plane: not with --axis or --index");
    const std::string name = args.text("plane");
    if (name != "axial" && name != "coronal" && name != "sagittal") throw UsageError("--plane must be axial, coronal or sagittal");
    const Plane plane = name == "axial" ? Plane::Axial : name == "coronal" ? Plane::Coronal : Plane::Sagittal;
    const double pixel = args.number("pixel", 0.0);
    if (args.has("pixel") && !(pixel >= 0.01 && pixel <= 100)) throw UsageError("--pixel must be 0.01..100 mm");
    Input in = load_input(args);
    if (args.has("cleansed")) show_cleansed(args, in);
    const Geometry& g = geometry(in.volume);
    const glm::dvec3 at = args.has("at") ? args.vec3("at", {0, 0, 0}) : g.index_to_world((glm::dvec3(g.size) - 1.0) * 0.5);
    PlaneImage img;
    try {
      img = std::visit([&](const auto& v) { return plane_image(v, plane, at, window, level, pixel, !args.has("no-letters")); },
                       in.volume);
    } catch (const Error& e) {
      throw UsageError("--" + std::string(args.has("at") ? "at" : "plane") + ": " + e.reason());
    }
    write_png(out, img.image.width, img.image.height, 1, img.image.pixels.data());
    std::printf("wrote %s: %s slice of %s through (%.1f, %.1f, %.1f) mm LPS, %u x %u pixels of %g mm, %c on the left, %c on "
                "the right, %c up; window %g HU, level %g HU\n",
                out.c_str(), name.c_str(), in.name.c_str(), at.x, at.y, at.z, img.image.width, img.image.height, img.pixel_mm,
                img.left, img.right, img.top, window, level);
    return 0;
  }
  const std::string axis_name = args.text("axis", "z");
  if (axis_name != "x" && axis_name != "y" && axis_name != "z") throw UsageError("--axis must be x, y or z");
  if (args.has("pixel") || args.has("no-letters")) throw UsageError("--pixel and --no-letters go with --plane");
  const Axis axis = axis_name == "x" ? Axis::X : axis_name == "y" ? Axis::Y : Axis::Z;

  Input in = load_input(args);
  if (args.has("cleansed")) show_cleansed(args, in);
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
  return {"slice", "write a slice (a patient plane, or along an index axis) as a PNG, with a window/level in HU", help, true,
          names(cleanse_option_names(), {"out", "plane", "pixel", "axis", "index", "at", "window", "level"}),
          {"no-letters", "cleansed", "no-half-maximum"}, run_slice};
}

}  // namespace endocast::cli
