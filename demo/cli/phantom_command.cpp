#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <endocast/io/png.hpp>
#include <endocast/io/volume_file.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/slice.hpp>
#include <endocast/analysis/statistics.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "progress.hpp"

namespace endocast::cli {

namespace {

const char* help = R"(Usage: endocast phantom [options]

Makes the synthetic CT colonography phantom (docs/phantom.md), prints its summary, and writes
the volume with its ground truth (JSON beside it) and a slice picture through fluid, folds and
a polyp.

Options:
  --out FILE       write the volume (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz) and FILE's
                   stem + .json
  --compress       gzip/zlib-compress the volume
  --force          replace an existing data file beside a detached --out that the header
                   being replaced does not name
  --slice PNG      write a sagittal slice through the first polyp under fluid
)";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int run_phantom(const Arguments& args) {
  if (!args.positional().empty()) throw UsageError("unexpected argument '" + args.positional()[0] + "'");

  const auto t0 = std::chrono::steady_clock::now();
  const Phantom phantom(phantom_params(args));
  const Volume<std::uint16_t> volume = [&] {
    ProgressLine progress("generating the phantom");
    return phantom.generate(thread_count(args), [&](double f) { progress(f); });
  }();
  const double generate_s = seconds_since(t0);
  const PhantomParams& p = phantom.params();
  const auto stats = compute_statistics(volume);

  std::printf("phantom  %llu x %llu x %llu voxels, spacing %.3g x %.3g x %.3g mm, seed %llu\n",
              static_cast<unsigned long long>(p.size.x), static_cast<unsigned long long>(p.size.y),
              static_cast<unsigned long long>(p.size.z), p.spacing.x, p.spacing.y, p.spacing.z,
              static_cast<unsigned long long>(p.seed));
  std::printf("colon    centreline %.1f mm, wall %.2f mm, %zu folds, gravity (%.2f, %.2f, %.2f)\n",
              phantom.centreline_length(), phantom.wall_thickness(), phantom.folds().size(),
              phantom.gravity().x, phantom.gravity().y, phantom.gravity().z);
  if (p.fluid_depth_mm > 0 && phantom.whole_colon()) {
    std::printf("fluid    %.0f HU in %zu pools:", p.fluid_hu, phantom.pools().size());
    for (const FluidPool& pool : phantom.pools())
      std::printf(" %s %.0f-%.0f mm (%.1f mm deep);", phantom.anatomy().segment_at(0.5 * (pool.arc_begin + pool.arc_end)).name.c_str(),
                  pool.arc_begin, pool.arc_end, pool.depth);
    std::printf("\n");
  } else if (p.fluid_depth_mm > 0) {
    std::printf("fluid    %.0f HU, level at height %.2f mm (depth %.1f mm at the lowest point)\n",
                p.fluid_hu, phantom.fluid_level(), p.fluid_depth_mm);
  } else {
    std::printf("fluid    none\n");
  }
  if (phantom.whole_colon()) {
    const ColonAnatomy& a = phantom.anatomy();
    std::printf("segments");
    for (const auto& s : a.segments) std::printf(" %s %.0f-%.0f mm;", s.name.c_str(), s.arc_begin, s.arc_end);
    std::printf("\ncontacts");
    for (const auto& c : a.contacts) std::printf(" %.0f and %.0f mm, %.1f mm apart;", c.arc_a, c.arc_b, c.gap);
    std::printf("\ncollapse %.0f-%.0f mm (closed to %.1f mm over %.0f-%.0f mm); catheter, valve at %.0f mm, %zu small-bowel gas pockets\n",
                a.collapse.arc_begin, a.collapse.arc_end, a.collapse.slit, a.collapse.closed_begin, a.collapse.closed_end,
                a.valve.arc, a.gas_pockets.size());
  }
  std::printf("polyps   %zu:", phantom.polyps().size());
  for (const auto& polyp : phantom.polyps()) {
    std::printf(" %s %.1f mm (%s", polyp_kind_name(polyp.kind), polyp.diameter, polyp_location_name(polyp.location));
    if (phantom.whole_colon())
      std::printf(", %s, %s at %.0f mm", polyp_site_name(polyp.site),
                  phantom.anatomy().segment_at(phantom.arc_at(polyp.t)).name.c_str(), phantom.arc_at(polyp.t));
    std::printf(");");
  }
  std::printf("\nstool    %zu blobs; vertebra %s\n", phantom.stools().size(), phantom.has_vertebra() ? "yes" : "no");
  std::printf("poses    %zu:", phantom.poses().size());
  for (const auto& pose : phantom.poses()) std::printf(" %s", pose.name.c_str());
  std::printf("\nvoxels   HU min %.0f, median %.0f, max %.0f; hash %016llx\n", stats.min - 1024,
              stats.p50 - 1024, stats.max - 1024, static_cast<unsigned long long>(hash_voxels(volume)));
  std::printf("time     %.2f s to generate\n", generate_s);

  if (args.has("out")) {
    const std::filesystem::path out = args.text("out");
    std::filesystem::path json = out;
    if (detail::has_suffix(out, ".nii.gz")) json.replace_extension();  // scan.nii.gz -> scan.json
    json.replace_extension(".json");
    std::error_code ec;
    const bool volume_existed = std::filesystem::exists(out, ec);
    // int16 HU with the standard fields only: unu, VTK and Slicer show HU as they read it
    write_volume(out, hu_volume(AnyVolume(volume.clone())), WriteOptions{args.has("compress"), Endian::Little, args.has("force")});
    try {
      phantom.write_ground_truth_json(json);
    } catch (...) {
      // the command fails as a whole: a volume it created goes again (a replaced one cannot come back)
      if (!volume_existed) {
        std::filesystem::remove(out, ec);
        for (const char* data : {".raw", ".raw.gz", ".zraw"}) {
          std::filesystem::path d = out;
          d.replace_extension(data);
          if (out.extension() == ".nhdr" || out.extension() == ".mhd") std::filesystem::remove(d, ec);
        }
      }
      throw;
    }
    std::printf("wrote    %s and %s\n", out.string().c_str(), json.string().c_str());
  }
  if (args.has("slice")) {
    // through the first polyp under fluid (it sits near the bottom, so the cut also runs
    // along the lumen and its folds), else the first polyp at all
    std::uint64_t x = p.size.x / 2;
    const Polyp* shown = nullptr;
    for (const auto& polyp : phantom.polyps())
      if (!shown || (polyp.location == Polyp::Location::Fluid && shown->location != Polyp::Location::Fluid))
        shown = &polyp;
    if (shown) x = static_cast<std::uint64_t>(std::lround(volume.geometry().world_to_index(shown->centre).x));
    const Image8 img = slice_image(volume, Axis::X, x, 1800.0, 100.0);
    write_png(args.text("slice"), img.width, img.height, 1, img.pixels.data());
    std::printf("wrote    %s (sagittal slice x = %llu, window 1800 HU, level 100 HU)\n",
                args.text("slice").c_str(), static_cast<unsigned long long>(x));
  }
  return 0;
}

Command phantom_command() {
  // the phantom's own options: no file options it would ignore
  return {"phantom", "make the synthetic CT colonography phantom, write it and its ground truth",
          std::string(help) + "\n" + phantom_options_help(), false, names(phantom_options(), {"out", "slice"}),
          {"no-vertebra", "compress", "force"}, run_phantom};
}

}  // namespace endocast::cli
