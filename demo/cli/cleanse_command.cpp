// `endocast cleanse`: the cleansed CT volume for 2D reading (cleanse/cleansed_volume.hpp), and
// the cleansing that `slice --cleansed` shows.

#include <chrono>
#include <filesystem>
#include <cstdio>
#include <limits>
#include <string>
#include <variant>

#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/io/volume_file.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "progress.hpp"
#include "render_options.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast cleanse FILE|--phantom --out CLEANSED [options]

Writes the cleansed CT volume for 2D reading: tagged fluid and stool turned to air, the wall
under them kept where it lies (the half maximum between tissue and the local fluid becomes the
air-tissue iso), the air-fluid partial-volume layer removed, nothing farther than the band from
tagged material changed. The lumen is found as `endocast centreline` finds it (or from --seed),
with the renderer's thresholds (docs/cleansing.md "Defaults"). CLEANSED is written like
`convert` writes (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz; in HU, LPS).

Options:
  --out CLEANSED   the cleansed volume (required)
  --changes MASK   also write what changed per voxel (uint8: 0 unchanged, 1 tagged material,
                   2 the air-fluid layer, 3 the wall under tagged material)
  --band MM        how far from tagged material voxels may change (default: 1.5 edge widths,
                   at least the largest spacing, at most 2.5 mm)
  --seed X,Y,Z     a world point (mm) in the lumen for the centreline (default: found; its
                   options --air, --fluid, --cell, --min-volume, --core, --max-gap and
                   --point-spacing apply, as in `endocast centreline`)
  --compress       gzip (NRRD) or zlib (MetaImage) compression
  --force          replace an existing data file beside CLEANSED that the header being
                   replaced does not name
)";

const std::set<std::string>& cleanse_only_options() {
  static const std::set<std::string> o{"out", "changes", "band"};
  return o;
}
}  // namespace

CleansedInput cleanse_input(const Arguments& args, const Input& in) {
  CleanseParams q = CleanseParams::like(classifier_params(args, in));  // the renderer's classifier
  q.threads = thread_count(args);
  if (args.has("band")) {
    q.band_mm = args.number("band", 0.0);
    if (!(q.band_mm > 0 && q.band_mm <= 20)) throw UsageError("--band must be in (0, 20] mm");
  }
  const Centreline line = input_centreline(args, in);
  if (line.segments.empty())
    throw Error(in.name, "no colon lumen found to cleanse (" + line.note + "); give a point in the lumen with --seed X,Y,Z");
  q.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  q.extra_seeds = line.points();
  const auto t0 = std::chrono::steady_clock::now();
  ProgressLine progress("cleansing");
  q.progress = [&](double f) { progress(f); };
  CleansedInput out;
  std::visit(
      [&](const auto& v) {
        auto c = cleanse_volume(v, q);
        progress.finish();
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        char line_text[512];
        std::snprintf(line_text, sizeof line_text,
                      "cleansed in %.2f s: %llu tagged voxels, %llu of the air-fluid layer and %llu of the wall under them "
                      "changed (air %.0f HU, tissue %.0f HU, iso %.0f HU, second iso %.0f HU, band %.2f mm)",
                      s, static_cast<unsigned long long>(c.tagged), static_cast<unsigned long long>(c.layer),
                      static_cast<unsigned long long>(c.wall), c.air_hu, c.tissue_hu, c.iso_hu, c.second_iso_hu, c.band_mm);
        out.summary = c.note.empty() ? std::string(line_text) : "nothing cleansed: " + c.note;
        out.volume = std::move(c.volume);
        out.changes = std::move(c.changes);
      },
      in.volume);
  return out;
}

namespace {
int run_cleanse(const Arguments& args) {
  const std::string out = args.required("out");
  const Input in = load_input(args);
  const bool compress = args.has("compress");
  refuse_overwriting_input(args, in, out, compress);
  if (args.has("changes")) {
    std::error_code ec;
    if (args.text("changes") == out || std::filesystem::equivalent(args.text("changes"), out, ec))
      throw UsageError("--changes and --out name the same file: give each its own");
    refuse_overwriting_input(args, in, args.text("changes"), compress);
  }
  CleansedInput c = cleanse_input(args, in);
  std::printf("%s\n", c.summary.c_str());
  const WriteOptions options{compress, Endian::Little, args.has("force")};
  write_volume(out, hu_volume(std::move(c.volume)), options);
  std::printf("wrote %s\n", out.c_str());
  if (args.has("changes")) {
    write_volume(args.text("changes"), AnyVolume(std::move(c.changes)), options);
    std::printf("wrote %s\n", args.text("changes").c_str());
  }
  return 0;
}
}  // namespace

const std::set<std::string>& cleanse_option_names() {
  static const std::set<std::string> o = names(names(classifier_option_names(), centreline_option_names()), {"band"});
  return o;
}

Command cleanse_command() {
  return {"cleanse", "write the cleansed CT volume (tagged material turned to air) for 2D reading",
          std::string(help) + "\n" + classifier_options_help(), true, names(cleanse_option_names(), cleanse_only_options()),
          {"compress", "force", "no-half-maximum"}, run_cleanse};
}

}  // namespace endocast::cli
