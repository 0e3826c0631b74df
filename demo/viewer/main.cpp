// endocast-viewer: the real-time cleansing renderer in a window (GLFW, OpenGL 4.5 core, Dear
// ImGui), or headless through EGL into a PNG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <set>

#include <endocast/io/detail/file_io.hpp>
#include <endocast/error.hpp>
#include <endocast/render/gl/headless_context.hpp>
#include <endocast/io/png.hpp>

#include "procedural_textures.hpp"
#include "messages.hpp"

#include <endocast/io/detail/file_io.hpp>
#include <endocast/render/camera_file.hpp>
#include "viewer_options.hpp"
#include "viewer_window.hpp"

using namespace endocast;
using namespace endocast::viewer;

namespace {

cli::Input load(const Options& o) {
  std::vector<std::string> words{"endocast-viewer", "input"};
  words.insert(words.end(), o.input_args.begin(), o.input_args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  std::set<std::string> options = cli::input_options();
  for (const auto& n : cli::gravity_option_names()) options.insert(n);
  const cli::Arguments args(int(argv.size()), argv.data(), 2, options, cli::input_flags());
  if (args.positional().size() > 1) throw cli::UsageError("give one volume file");
  cli::Input in = cli::load_input(args);
  in.gravity = cli::input_gravity(args, in);
  return in;
}

}  // namespace

namespace endocast::viewer {

Settings startup_settings(const Options& o, std::vector<std::string>& warnings) {
  Settings s;
  if (!o.no_settings) s = load_settings(o.settings_file.empty() ? default_settings_path() : o.settings_file, warnings);
  for (const std::string& kv : o.overrides) {
    const auto eq = kv.find('=');
    std::string why;
    if (eq == std::string::npos) throw cli::UsageError("--set expects NAME=VALUE, got '" + detail::printable(kv, 80) + "'");
    // the value is quoted once, in the reason, and cut there
    if (!set_setting(s, kv.substr(0, eq), kv.substr(eq + 1), why)) throw cli::UsageError("--set " + detail::printable(kv.substr(0, eq), 80) + ": " + why);
  }
  return s;
}

void write_outputs(Scene& scene, const Options& o) {
  FrameRenderer& f = *scene.frames;
  std::vector<std::uint8_t> colour = f.read_colour();
  if (o.polyps) draw_polyp_marks(colour, o.width, o.height, scene.polyp_marks(scene.current_camera(), o.width, o.height));
  write_png(o.screenshot, o.width, o.height, 3, colour.data());
  if (!o.buffers_dir.empty()) {
    std::filesystem::create_directories(o.buffers_dir);
    const RenderBuffers b = f.read_gbuffers();
    std::vector<std::uint8_t> surface(b.depth.size()), fluid(b.depth.size()), reconstructed(b.depth.size()),
        polyp(b.depth.size());
    // where the polyp lookup (sampled with linear filtering) can be non-zero: any of the four
    // cells around the pixel's (k1, k2)
    constexpr int lookup_size = 64;
    const float k = scene.settings.polyp_curvature_per_mm, range = 4 * k;
    const std::vector<std::uint8_t> lookup = polyp_lookup(lookup_size, range, k, scene.settings.polyp_roundness);
    auto cell = [&](float kk) { return (std::clamp(kk / (2 * range) + 0.5f, 0.0f, 1.0f)) * lookup_size - 0.5f; };
    for (std::size_t i = 0; i < b.depth.size(); ++i) {
      surface[i] = std::isfinite(b.depth[i]) && b.depth[i] > 0 ? 255 : 0;
      fluid[i] = b.fluid_depth[i] > 0.05f ? 255 : 0;
      reconstructed[i] = b.reconstructed[i] > 0 ? 255 : 0;
      const int x0 = int(std::floor(cell(b.k1[i]))), y0 = int(std::floor(cell(b.k2[i])));
      for (int y = y0; y <= y0 + 1; ++y)
        for (int x = x0; x <= x0 + 1; ++x) {
          const int cx = std::clamp(x, 0, lookup_size - 1), cy = std::clamp(y, 0, lookup_size - 1);
          if (surface[i] && lookup[std::size_t(cy * lookup_size + cx)] > 0) polyp[i] = 255;
        }
    }
    write_png(o.buffers_dir / "polyp.png", b.width, b.height, 1, polyp.data());
    write_png(o.buffers_dir / "surface.png", b.width, b.height, 1, surface.data());
    write_png(o.buffers_dir / "fluid.png", b.width, b.height, 1, fluid.data());
    write_png(o.buffers_dir / "reconstructed.png", b.width, b.height, 1, reconstructed.data());
    write_png(o.buffers_dir / "mpr.png", o.width, o.height, 1, f.read_mpr_coverage().data());
  }
  std::printf("wrote %s (%u x %u)\n", o.screenshot.string().c_str(), o.width, o.height);
  if (!o.save_camera.empty()) {
    detail::write_text_file(o.save_camera, camera_json(scene.current_camera()) + "\n");
    std::printf("wrote %s\n", o.save_camera.string().c_str());
  }
}

}  // namespace endocast::viewer

int main(int argc, char** argv) {
  endocast::remove_temporaries_on_signals();  // an interrupted screenshot or settings save leaves no temporary
  try {
    const Options o = parse_options(argc, argv);
    if (o.help) {
      std::cout << usage() << "\n" << cli::input_help();
      return 0;
    }
    std::vector<std::string> warnings;
    const Settings settings = startup_settings(o, warnings);
    for (const auto& w : warnings) cli::print_message("endocast-viewer: warning: %s\n", cli::printable_message(w).c_str());
    if (!o.headless) return run_window(o, settings, warnings, [&o] { return load(o); });
    gl::HeadlessContext context;
    Scene scene(load(o), settings, o.start);
    if (o.fly) scene.start_flight();
    if (o.coverage) {
      std::string why;
      if (!scene.track_seen(why)) throw Error(scene.name(), "cannot track what is seen: " + why);
    }
    std::string cleansed;
    if (!scene.prepare_cleansed_plane(cleansed))
      cli::print_message("endocast-viewer: warning: %s\n", cleansed.c_str());
    else if (!cleansed.empty())
      std::printf("%s\n", cleansed.c_str());
    for (int frame = 0; frame < o.frames; ++frame) {
      if (o.fly && frame > 0) scene.fly(1.0 / 30);
      scene.frames->render(scene.current_camera(), scene.settings, o.width, o.height, true);
      scene.mark_seen(scene.current_camera(), frame + 1 == o.frames);
    }
    for (int visit = 0; visit < o.visit_unseen; ++visit) {
      WallPatch p;
      if (!scene.visit_next_unseen(&p, true)) {
        std::printf("coverage: no unseen patch of at least 100 mm^2 left\n");
        break;
      }
      std::printf("coverage: visiting an unseen patch of %.0f mm^2 at %.0f mm along the centreline%s\n", p.area_mm2, p.arc_mm,
                  p.under_fluid ? ", under fluid" : "");
      int frames = 0;
      while (scene.advance_visit(1.0 / 30)) {  // the flight there, marking what it shows on the way
        scene.frames->render(scene.current_camera(), scene.settings, o.width, o.height, true);
        scene.mark_seen(scene.current_camera(), false);
        ++frames;
      }
      scene.frames->render(scene.current_camera(), scene.settings, o.width, o.height, true);
      scene.mark_seen(scene.current_camera());
      std::printf("coverage: there in %d frames\n", frames);
    }
    if (o.polyps) {
      std::string why;
      if (!o.findings.empty()) scene.set_findings_path(o.findings);
      if (!scene.find_polyps(why)) throw Error(scene.name(), "cannot find polyp candidates: " + why);
      print_polyp_candidates(scene);
      for (const auto& [n, accepted] : o.verdicts) {
        scene.record_verdict(std::size_t(n - 1), accepted);
        std::printf("polyps: candidate %d %s; wrote %s\n", n, accepted ? "accepted" : "rejected", scene.findings_path().string().c_str());
      }
      if (o.visit_polyp > 0) {
        if (!scene.visit_polyp(std::size_t(o.visit_polyp - 1), true))
          throw Error(scene.name(), "there is no polyp candidate " + std::to_string(o.visit_polyp) + " (" +
                                        std::to_string(scene.polyp_candidates().size()) + " found)");
        int frames = 0;
        while (scene.advance_visit(1.0 / 30)) ++frames;
        scene.frames->render(scene.current_camera(), scene.settings, o.width, o.height, true);
        std::printf("polyps: at candidate %d in %d frames\n", o.visit_polyp, frames);
      }
    }
    if (const SeenWall* seen = scene.seen_wall()) {
      scene.frames->render(scene.current_camera(), scene.settings, o.width, o.height, false);  // the tint as marked now
      std::printf("coverage: seen %.2f %% of %.0f mm^2 of wall; %zu unseen patches of at least 100 mm^2\n",
                  100 * seen->seen_share(), seen->wall_area_mm2(), seen->unseen_patches());
    }
    if (const std::string eye = scene.eye_problem(); !eye.empty())
      cli::print_message("endocast-viewer: warning: %s\n", eye.c_str());
    const PassTimes& t = scene.frames->times();
    std::printf("%s on %s: rays %.1f ms, ambient occlusion %.1f ms, shading %.1f ms\n", scene.name().c_str(),
                gl::HeadlessContext::renderer().c_str(), t.ray, t.ambient_occlusion, t.shading);
    write_outputs(scene, o);
    return 0;
  } catch (const cli::UsageError& e) {
    cli::print_message("endocast-viewer: %s\n(see endocast-viewer --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    cli::print_message("endocast-viewer: %s\n", e.what());  // escaped and cut, whatever threw
    return 1;
  }
}
