#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <variant>
#include <vector>

#include <endocast/cleanse/cleansed_frame.hpp>
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/png.hpp>
#include <endocast/render/camera_file.hpp>
#include <endocast/render/simple_shading.hpp>
#include <endocast/io/detail/file_io.hpp>
#include <endocast/mesh/view_mesh.hpp>
#if ENDOCAST_CLI_WITH_OPENMESH
#include <endocast/mesh/mesh_export.hpp>
#endif

#include "commands.hpp"
#include "messages.hpp"
#include "input.hpp"
#include "render_options.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast render FILE|--phantom --out-dir DIR [options]

Renders one frame with the cleansing ray program (or, with --baseline, a plain iso-surface) and
writes DIR/shaded.png, a picture of every buffer (DIR/<buffer>.png), the raw buffers as
float NRRD images (DIR/<buffer>.nrrd) and the camera (DIR/camera.json: eye, look, up, field of
view and lens, which --camera reads back to render the same view).

Options:
  --out-dir DIR        where to write (required)
  --baseline           the first iso-surface only, no cleansing (and no curvature unless
                       --curvature asks for it)
  --cleansed           render the cleansed volume instead (tagged material turned to air once
                       for the whole volume, as `endocast cleanse` writes it; its --band and
                       the centreline's options apply): its plain iso-surface, with the
                       original's first surface as the initial depth and the pixels where they
                       differ marked reconstructed (docs/cleansing.md "The cleansed volume in
                       3D"); the cleansing's one-time cost is printed
  --save-camera FILE   also write the camera JSON there
  --mesh OUT.ply       also export the surface seen (the buffers' positions as a grid mesh,
                       split at depth jumps, with the same vertex properties as export-mesh)
)";
}  // namespace

int render_into(const std::filesystem::path& dir, const Arguments& args, const Input& in, const RenderSetup& setup);

int run_render(const Arguments& args) {
  if (args.has("curvature") && args.has("no-curvature")) throw UsageError("--curvature and --no-curvature contradict each other");
  if (args.has("cleansed") && args.has("baseline")) throw UsageError("--cleansed and --baseline contradict each other");
  if (args.has("band") && !args.has("cleansed")) throw UsageError("--band is the cleansed volume's: give --cleansed too");
  const std::filesystem::path dir = args.required("out-dir");
  const Input in = load_input(args);
  const RenderSetup setup = render_setup(args, in);
  std::error_code ec;
  const bool existed = std::filesystem::exists(dir, ec);
  if (existed && !std::filesystem::is_directory(dir, ec))
    throw Error(dir.string(), "--out-dir names a file, not a folder");
  if (!existed && !std::filesystem::create_directories(dir, ec))
    throw Error(dir.string(), "cannot create the --out-dir folder: " + ec.message());
  // a render that fails removes what it wrote: the folder it made, or the files it put there
  const auto before = [&] {
    std::vector<std::filesystem::path> names;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) names.push_back(e.path());
    return names;
  }();
  try {
    return render_into(dir, args, in, setup);
  } catch (...) {
    if (!existed) {
      std::filesystem::remove_all(dir, ec);
    } else {
      for (const auto& e : std::filesystem::directory_iterator(dir, ec))
        if (std::find(before.begin(), before.end(), e.path()) == before.end()) std::filesystem::remove(e.path(), ec);
    }
    throw;
  }
}

int render_into(const std::filesystem::path& dir, const Arguments& args, const Input& in, const RenderSetup& setup) {
  return std::visit(
      [&](const auto& volume) {
        using T = typename std::decay_t<decltype(volume)>::value_type;
        const CleansingRenderer<T> renderer(volume, thread_count(args));
        // the baseline is the plain first surface: its Hessian only when curvature is asked for
        const bool curvature = args.has("baseline") ? args.has("curvature") : !args.has("no-curvature");
        RenderPlan plan = plan_from_histogram(volume, setup.params.classifier, curvature);
        std::printf("gravity (%g, %g, %g) in LPS\n", setup.params.gravity.x, setup.params.gravity.y, setup.params.gravity.z);
        if (!plan.fluid && !args.has("baseline"))
          print_message("warning: %s: no tagged fluid found: nothing is cleansed, the picture is the plain first "
                       "surface (what --baseline renders)\n", in.name.c_str());
        if (!args.has("baseline")) std::printf("parameters: %s\n", describe_params(renderer.resolve(setup.params)).c_str());
        std::optional<Volume<T>> cleansed;
        if (args.has("cleansed")) {
          const auto tc = std::chrono::steady_clock::now();
          CleansedInput c = cleanse_input(args, in);
          cleansed = std::move(std::get<Volume<T>>(c.volume));  // cleanse_volume keeps the voxel type
          std::printf("%s (with the centreline: %.2f s, once per volume)\n", c.summary.c_str(),
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - tc).count());
        }
        const auto t0 = std::chrono::steady_clock::now();
        RenderBuffers b;
        if (cleansed) {
          b = render_cleansed_frame(renderer, CleansingRenderer<T>(*cleansed, thread_count(args)), setup.camera, setup.width,
                                    setup.height, renderer.resolve(setup.params), plan, thread_count(args));
        } else {
          b = renderer.render(setup.camera, setup.width, setup.height, setup.params, plan, args.has("baseline"),
                              thread_count(args));
        }
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        write_buffers(dir, b, setup.camera);
        const std::string camera = camera_json(setup.camera) + "\n";
        detail::write_text_file(dir / "camera.json", camera);
        if (args.has("save-camera")) detail::write_text_file(args.text("save-camera"), camera);
        if (args.has("mesh")) {
#if ENDOCAST_CLI_WITH_OPENMESH
          const MeshStatistics st = write_mesh(args.text("mesh"), view_mesh(b), {true});
          std::printf("wrote %s: %zu vertices, %zu faces, %zu boundary edges\n", args.text("mesh").c_str(), st.vertices,
                      st.faces, st.boundary_edges);
#else
          throw Error("render", "--mesh needs OpenMesh (install libopenmesh-dev and rebuild)");
#endif
        }
        std::size_t surface = 0, reconstructed = 0, left = 0, in_tissue = 0;
        for (std::size_t i = 0; i < b.depth.size(); ++i) {
          const bool out = b.transition[i] == std::uint8_t(Transition::LeftVolume);
          const bool tissue = b.transition[i] == std::uint8_t(Transition::EyeInTissue);
          surface += std::isfinite(b.depth[i]) && !out && !tissue, reconstructed += b.reconstructed[i] > 0, left += out;
          in_tissue += tissue;
        }
        const RenderParams used = renderer.resolve(setup.params);
        if (in_tissue > 0)
          print_message("warning: %s: the eye lies in tissue (the field there is at or above the wall's threshold, %g HU): "
                       "%zu of the pixels show no lumen; put the eye in the colon (--on-centreline F, or a phantom --pose)\n",
                       in.name.c_str(), used.iso_hu, in_tissue);
        else if (surface == 0)
          print_message("warning: %s: no ray met a surface (first threshold %g HU%s): is it above every voxel, or does the "
                       "eye look out of the body?\n", in.name.c_str(), used.iso_hu,
                       args.has("baseline") ? "" : (", second " + std::to_string(int(std::lround(used.second_iso_hu))) + " HU").c_str());
        std::printf("rendered %u x %u (%s, %s) in %.1f ms: %zu surface pixels, %zu reconstructed, %zu left the volume in fluid; "
                    "plan: fluid %s, curvature %s\n",
                    b.width, b.height, args.has("baseline") ? "baseline" : cleansed ? "the cleansed volume" : "cleansing",
                    setup.camera.model == Camera::Model::Fisheye ? "fisheye" : "pinhole", ms, surface, reconstructed, left,
                    plan.fluid ? "yes" : "no", plan.curvature ? "yes" : "no");
        std::printf("wrote %s/shaded.png and the buffers\n", dir.string().c_str());
        return 0;
      },
      in.volume);
}

Command render_command() {
  return {"render", "render a frame with tagged-material cleansing (or --baseline) to PNG and buffers", std::string(help) + "\n" + render_options_help() + "\n" + classifier_options_help(), true, names(render_option_names(), {"out-dir", "mesh", "save-camera", "band"}), {"baseline", "cleansed", "pinhole", "curvature", "no-curvature", "no-half-maximum", "no-junction-normals"}, run_render};
}

}  // namespace endocast::cli
