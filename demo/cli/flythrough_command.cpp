#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/png.hpp>
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/render/simple_shading.hpp>

#include "commands.hpp"
#include "messages.hpp"
#include "input.hpp"
#include "render_options.hpp"

extern char** environ;

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast flythrough FILE|--phantom --out-dir DIR [options]

Flies a camera along the colon's centreline (centreline.hpp: from the rectum to the caecum) and
renders a frame with tagged-material cleansing every --step mm: antegrade (rectum to caecum),
retrograde (caecum to rectum) or both, looking along the path, up against gravity. Writes
DIR/antegrade/frame_00000.png, ... and DIR/retrograde/..., and DIR/antegrade.mp4 and
DIR/retrograde.mp4 through the ffmpeg program when it is on PATH (25 frames a second).

Options:
  --out-dir DIR        where the frames go (created; the frames of an earlier flight there are
                       replaced)
  --direction D        antegrade, retrograde or both (default both)
  --step MM            between frames along the centreline (default 5)
  --size-px WxH        frame size (default 256x256)
  --pinhole            pinhole instead of the fisheye (equidistant) lens
  --fov DEG            field of view (default 120)
  --no-mp4             frames only, even where ffmpeg is installed
)";

// runs ffmpeg without a shell (no quoting of the paths); false where it is not on PATH
bool encode_mp4(const std::filesystem::path& frames, const std::filesystem::path& mp4) {
  const std::string pattern = (frames / "frame_%05d.png").string(), out = mp4.string();
  std::vector<std::string> words{"ffmpeg", "-loglevel", "error", "-y", "-framerate", "25", "-i", pattern,
                                 "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", out};
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, "ffmpeg", nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(mp4.string(), "ffmpeg failed to encode the frames of " + frames.string());
  return true;
}

}  // namespace

int run_flythrough(const Arguments& args) {
  const std::filesystem::path dir = args.required("out-dir");
  const std::string direction = args.text("direction", "both");
  if (direction != "antegrade" && direction != "retrograde" && direction != "both")
    throw UsageError("--direction must be antegrade, retrograde or both");
  const double step = args.number("step", 5.0);
  if (!(step >= 0.25 && step <= 100)) throw UsageError("--step must be 0.25..100 mm");
  const auto size_px = size_px_option(args, 256, 256);
  const std::uint32_t width = size_px.first, height = size_px.second;
  Camera lens;
  lens.model = args.has("pinhole") ? Camera::Model::Pinhole : Camera::Model::Fisheye;
  lens.fov_degrees = args.number("fov", 120.0);

  const Input in = load_input(args);
  RenderParams params;
  params.gravity = input_gravity(args, in);
  apply_classifier_options(args, params);
  validate_options(params);
  const Centreline line = input_centreline(args, in);
  if (line.segments.empty()) throw Error(in.name, "no colon lumen found to fly through: " + line.note);
  const CentrelineSegment& path = line.segments.front();
  const std::string ends = line.start_name.empty() ? "" : ", from the " + line.start_name + " to the " + line.end_name;
  std::printf("centreline %.1f mm%s, %zu gap%s across closed lumen\n", path.length_mm, ends.c_str(), line.gaps.size(),
              line.gaps.size() == 1 ? "" : "s");

  std::vector<std::string> flights;
  if (direction != "retrograde") flights.push_back("antegrade");
  if (direction != "antegrade") flights.push_back("retrograde");
  std::error_code ec;
  const bool existed = std::filesystem::exists(dir, ec);
  if (existed && !std::filesystem::is_directory(dir, ec)) throw Error(dir.string(), "--out-dir names a file, not a folder");
  const auto frames = std::size_t(std::floor(path.length_mm / step)) + 1;
  try {
    std::visit(
        [&](const auto& volume) {
          using T = typename std::decay_t<decltype(volume)>::value_type;
          const CleansingRenderer<T> renderer(volume, thread_count(args));
          const RenderPlan plan = plan_from_histogram(volume, params.classifier, true);
          for (const std::string& flight : flights) {
            const std::filesystem::path out = dir / flight;
            std::filesystem::create_directories(out);
            for (const auto& e : std::filesystem::directory_iterator(out))  // an earlier flight's frames
              if (e.path().filename().string().rfind("frame_", 0) == 0 && e.path().extension() == ".png")
                std::filesystem::remove(e.path());
            const bool back = flight == "retrograde";
            const auto t0 = std::chrono::steady_clock::now();
            for (std::size_t k = 0; k < frames; ++k) {
              const double s = std::min(path.length_mm, double(k) * step);
              auto [eye, along] = path.at(back ? 1.0 - s / path.length_mm : s / path.length_mm);
              if (back) along = -along;
              Camera c = lens;
              c.eye = eye, c.direction = along;
              c.up = up_against_gravity(params.gravity, along);
              const RenderBuffers b = renderer.render(c, width, height, params, plan, false, thread_count(args));
              const Image8 img = shade(b, c);
              char name[32];
              std::snprintf(name, sizeof name, "frame_%05zu.png", k);
              write_png(out / name, img.width, img.height, img.channels, img.pixels.data());
              if (k % 20 == 0 || k + 1 == frames)
                print_message("flythrough: %s %zu of %zu frames\n", flight.c_str(), k + 1, frames);
            }
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::printf("%s: %zu frames of %u x %u every %.3g mm in %.1f s (%.0f ms a frame), %s\n", flight.c_str(), frames,
                        width, height, step, seconds, 1000.0 * seconds / double(frames), out.string().c_str());
            if (!args.has("no-mp4")) {
              const std::filesystem::path mp4 = dir / (flight + ".mp4");
              if (encode_mp4(out, mp4))
                std::printf("wrote %s\n", mp4.string().c_str());
              else
                std::printf("ffmpeg is not installed: frames only (apt-get install ffmpeg for %s)\n", mp4.string().c_str());
            }
          }
        },
        in.volume);
  } catch (...) {
    // a flight that fails removes what it wrote
    if (!existed) std::filesystem::remove_all(dir, ec);
    else
      for (const auto& f : flights) std::filesystem::remove_all(dir / f, ec), std::filesystem::remove(dir / (f + ".mp4"), ec);
    throw;
  }
  return 0;
}

Command flythrough_command() {
  return {"flythrough", "fly along the centreline both ways, rendering cleansed frames (PNG, and MP4 with ffmpeg)",
          std::string(help) + "\n" + gravity_options_help() + "\n" + classifier_options_help(), true,
          names(names(names(centreline_option_names(), classifier_option_names()), gravity_option_names()),
                {"out-dir", "direction", "step", "size-px", "fov"}),
          {"pinhole", "no-mp4", "no-half-maximum"}, run_flythrough};
}

}  // namespace endocast::cli
