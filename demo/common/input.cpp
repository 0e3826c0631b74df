#include "input.hpp"
#include "messages.hpp"

#include "progress.hpp"

#include <cstdio>

#include <filesystem>
#include <cmath>
#include <optional>

#include <glm/trigonometric.hpp>

#if ENDOCAST_WITH_DICOM
#include <endocast/io/dicom.hpp>
#endif
#include <endocast/analysis/centreline.hpp>
#include <endocast/analysis/intensity_check.hpp>
#include <endocast/analysis/non_finite.hpp>
#include <endocast/analysis/tagging.hpp>
#include <endocast/io/raw.hpp>
#include <endocast/io/read_progress.hpp>
#include <endocast/detail/text.hpp>
#include <endocast/io/volume_file.hpp>

namespace endocast::cli {

const std::set<std::string>& phantom_options() {
  static const std::set<std::string> o{"preset", "phantom-size", "spacing", "phantom-seed", "noise", "psf", "fluid-hu",
                                       "fluid-depth", "polyps", "stool", "threads"};
  return o;
}
const std::set<std::string>& input_options() {
  static const std::set<std::string> o = [] {
    std::set<std::string> names = phantom_options();
    names.insert({"raw-size", "raw-type", "raw-endian", "raw-spacing", "raw-header-bytes", "series", "rescale-slope",
                  "rescale-intercept"});
    return names;
  }();
  return o;
}
const std::set<std::string>& input_flags() {
  static const std::set<std::string> f{"phantom", "no-vertebra", "allow-external-data"};
  return f;
}

const char* phantom_options_help() {
  return R"(Phantom:
  --preset NAME             paper (default), clinical, low-tag, thin-pools, coated, anisotropic,
                            prone, or the whole colon (512 x 512 x 480): colon, colon-prone
                            (docs/phantom.md); the options below change it
  --phantom-size N|XxYxZ    phantom voxels (default 256)
  --spacing a|a,b,c         phantom spacing in mm (default 0.7,0.7,1.0)
  --phantom-seed S          the phantom's random seed (default 1)
  --noise HU                noise sigma (default 15)
  --psf SIGMA               point spread function sigma in voxels (default 0.7)
  --fluid-hu HU             tagged fluid intensity (default 800)
  --fluid-depth MM          fluid depth at the lowest point, 0 for none (default 14)
  --polyps N                number of polyps (default 8)
  --stool N                 number of tagged stool blobs (default 4)
  --no-vertebra             leave out the bone
  --threads N               threads (default: all cores)
)";
}

std::string input_help() {
  return std::string(R"(Input (a file, or the built-in phantom):
  FILE                      .nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, a DICOM folder, or .raw
                            with --raw-size and --raw-type
  --series UID              DICOM folder: the series to read (default: the CT series with the
                            most slices; `endocast info FOLDER` lists them)
  --raw-size XxYxZ          raw only: voxels per axis
  --raw-type T              raw only: uint8, int16, uint16 or float
  --raw-endian E            raw only: little (default) or big
  --raw-spacing a,b,c       raw only: spacing in mm (default 1)
  --raw-header-bytes N      raw only: bytes to skip before the voxels
  --rescale-intercept HU    HU at stored value 0, replacing the file's (e.g. -1024 for a scan
                            stored as HU + 1024 without a rescale)
  --rescale-slope S         HU per stored unit, replacing the file's
  --allow-external-data     a detached header may name data files outside its folder
                            (absolute, .., or a link out of it; refused by default)
  --phantom                 the synthetic CT colonography phantom instead of a file

)") + phantom_options_help();
}

PhantomParams phantom_params(const Arguments& args) {
  PhantomParams p;
  try {
    p = phantom_preset(args.text("preset", "paper"));
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  p.size = args.size("phantom-size", p.size);
  p.spacing = args.vec3("spacing", p.spacing);
  p.seed = static_cast<std::uint64_t>(args.integer("phantom-seed", static_cast<std::int64_t>(p.seed), 0, INT64_MAX));
  p.noise_sigma_hu = args.number("noise", p.noise_sigma_hu);
  p.psf_sigma_voxels = args.number("psf", p.psf_sigma_voxels);
  p.fluid_hu = args.number("fluid-hu", p.fluid_hu);
  p.fluid_depth_mm = args.number("fluid-depth", p.fluid_depth_mm);
  p.polyp_count = static_cast<int>(args.integer("polyps", p.polyp_count, 0, 32));
  p.stool_count = static_cast<int>(args.integer("stool", p.stool_count, 0, 32));
  p.vertebra = !args.has("no-vertebra");
  validate_options(p);
  return p;
}

const std::set<std::string>& gravity_option_names() {
  static const std::set<std::string> o{"gravity", "patient-position"};
  return o;
}
const char* gravity_options_help() {
  return R"(Gravity (world frame LPS: +x left, +y posterior, +z superior; docs/volumes-and-files.md):
  --patient-position P supine, prone, left-decubitus, right-decubitus, or DICOM's HFS, FFS,
                       HFP, FFP, HFDL, HFDR, FFDL, FFDR (default: what the file states, else
                       what its fluid levels show, else supine with a warning)
  --gravity X,Y,Z      gravity itself, LPS (overrides --patient-position)
)";
}

glm::dvec3 input_gravity(const Arguments& args, const Input& in) {
  const Geometry& g = geometry(in.volume);
  if (!in.phantom && !g.has_patient_frame())
    print_message("warning: %s states no patient orientation; its coordinates are taken as LPS\n", in.name.c_str());
  std::optional<glm::dvec3> explicit_gravity;
  if (args.has("gravity")) explicit_gravity = args.vec3("gravity", {0, 1, 0});
  std::optional<PatientPosition> position;
  if (args.has("patient-position")) {
    position = parse_patient_position(args.required("patient-position"));
    if (!position)
      throw UsageError("--patient-position must be supine, prone, left-decubitus, right-decubitus or a DICOM code "
                       "(HFS, FFS, HFP, FFP, HFDL, HFDR, FFDL, FFDR), got '" + args.required("patient-position") + "'");
  }
  try {
    if (explicit_gravity || position) return gravity_for(explicit_gravity, position);
  } catch (const Error& e) {
    throw UsageError(std::string("--gravity: ") + e.reason());
  }
  if (in.phantom) return in.phantom->gravity();
  // what the fluid levels show (docs/real-scans.md "Gravity"): used where the file states no
  // position, checked against the position where it does
  const FluidGravity fluid = std::visit(
      [&](const auto& v) { return fluid_gravity(measure_tagging(v, std::nullopt, thread_count(args))); }, in.volume);
  auto lps = [](const glm::dvec3& v) {
    char b[96];
    std::snprintf(b, sizeof b, "(%.3g, %.3g, %.3g) LPS", v.x, v.y, v.z);
    return std::string(b);
  };
  if (g.patient_position) {
    const glm::dvec3 stated = gravity_lps(*g.patient_position);
    if (fluid.gravity && glm::dot(stated, *fluid.gravity) < std::cos(glm::radians(45.0)))
      print_message(
                   "warning: %s states the patient lay %s (gravity %s), but its fluid levels show gravity %s (%s): "
                   "a mislabelled scan? The stated position is used; give --patient-position or --gravity to override\n",
                   in.name.c_str(), patient_position_name(*g.patient_position), lps(stated).c_str(), lps(*fluid.gravity).c_str(),
                   fluid.reason.c_str());
    return stated;
  }
  if (fluid.gravity) {
    print_message("note: %s states no patient position; gravity %s is taken from its fluid levels (%s); give "
                 "--patient-position or --gravity to override\n", in.name.c_str(), lps(*fluid.gravity).c_str(), fluid.reason.c_str());
    return *fluid.gravity;
  }
  print_message("warning: %s states no patient position and its fluid levels do not show gravity (%s); gravity is "
               "taken as supine (0,1,0 LPS): give --patient-position or --gravity if the patient lay otherwise\n",
               in.name.c_str(), fluid.reason.c_str());
  return gravity_lps(PatientPosition::Supine);
}

CentrelineParams centreline_params(const Arguments& args) {
  CentrelineParams p;
  p.air_hu = args.number("air", p.air_hu);
  p.fluid_hu = args.number("fluid", p.fluid_hu);
  p.cell_mm = args.number("cell", p.cell_mm);
  p.min_volume_ml = args.number("min-volume", p.min_volume_ml);
  p.point_spacing_mm = args.number("point-spacing", p.point_spacing_mm);
  p.core_mm = args.number("core", p.core_mm);
  p.max_gap_mm = args.number("max-gap", p.max_gap_mm);
  if (args.has("seed")) p.seed = args.vec3("seed", {0, 0, 0});
  p.threads = thread_count(args);
  return p;
}

const std::set<std::string>& centreline_option_names() {
  static const std::set<std::string> o{"seed", "air", "fluid", "cell", "min-volume", "point-spacing", "core", "max-gap"};
  return o;
}

Centreline input_centreline(const Arguments& args, const Input& in) {
  CentrelineParams p = centreline_params(args);
  ProgressLine line("centreline");
  p.progress = [&line](double f) { line(f); };
  try {
    return std::visit([&](const auto& v) { return find_centreline(v, p); }, in.volume);
  } catch (const Error& e) {
    if (e.file() == "centreline") throw UsageError(e.what());
    throw;
  }
}

unsigned thread_count(const Arguments& args) {
  return static_cast<unsigned>(args.integer("threads", 0, 0, 1024));
}

static VoxelType parse_type(const std::string& t) {
  if (t == "uint8") return VoxelType::UInt8;
  if (t == "int16") return VoxelType::Int16;
  if (t == "uint16") return VoxelType::UInt16;
  if (t == "float") return VoxelType::Float32;
  throw UsageError("--raw-type must be uint8, int16, uint16 or float, got '" + t + "'");
}

Input load_input(const Arguments& args) {
  Input in;
  if (args.has("phantom")) {
    if (!args.positional().empty()) throw UsageError("give either a FILE or --phantom, not both");
    in.name = "phantom";
    in.phantom = std::make_unique<Phantom>(phantom_params(args));
    ProgressLine progress("generating the phantom");
    in.volume = in.phantom->generate(thread_count(args), [&](double f) { progress(f); });
    in.intensity = std::visit([](const auto& v) { return check_ct_intensities(v); }, in.volume);
    return in;
  }
  if (args.positional().size() != 1) throw UsageError("give one volume FILE, or --phantom");
  in.name = args.positional()[0];
  if (args.has("raw-size") || args.has("raw-type")) {
    RawLayout layout;
    layout.geometry.size = args.size("raw-size", {0, 0, 0});
    if (layout.geometry.size.x == 0) throw UsageError("a raw file needs --raw-size XxYxZ");
    layout.type = parse_type(args.required("raw-type"));
    const std::string endian = args.text("raw-endian", "little");
    if (endian != "little" && endian != "big") throw UsageError("--raw-endian must be little or big");
    layout.endian = endian == "big" ? Endian::Big : Endian::Little;
    layout.geometry.spacing = args.vec3("raw-spacing", {1, 1, 1});
    layout.header_bytes = static_cast<std::uint64_t>(args.integer("raw-header-bytes", 0, 0, INT64_MAX));
    in.volume = read_raw(in.name, layout);
  } else if (std::error_code ec; std::filesystem::is_directory(in.name, ec)) {
#if ENDOCAST_WITH_DICOM
    DicomReadOptions options;
    options.series_uid = args.text("series", "");
    ProgressLine progress("reading " + in.name);
    std::optional<ReadProgress> hook;  // a caller's own (the viewer's) stays in charge
    if (!detail::read_progress_state) hook.emplace([&](double f) { progress(f); });
    in.volume = read_dicom_series(in.name, options);
#else
    throw Error(in.name, "is a folder: reading DICOM series needs GDCM (install libgdcm-dev and rebuild)");
#endif
  } else {
    if (args.has("series")) throw UsageError("--series picks a series of a DICOM folder; " + in.name + " is a file");
    ReadOptions options;
    options.allow_external_data = args.has("allow-external-data");
    ProgressLine progress("reading " + in.name);
    std::optional<ReadProgress> hook;  // a caller's own (the viewer's) stays in charge
    if (!detail::read_progress_state) hook.emplace([&](double f) { progress(f); });
    in.volume = read_volume(in.name, options);
  }
  const NonFiniteRepair repaired = std::visit([](auto& v) { return repair_non_finite(v); }, in.volume);
  if (repaired.total() > 0) print_message("warning: %s: %s\n", in.name.c_str(), repaired.describe().c_str());
  if (args.has("rescale-slope") || args.has("rescale-intercept")) {
    Rescale r = rescale(in.volume);
    r.slope = args.number("rescale-slope", r.slope);
    r.intercept = args.number("rescale-intercept", r.intercept);
    std::visit([&](auto& v) {
      validate_rescale(r, v.type(), in.name);
      v.rescale() = r;
    }, in.volume);
  }
  in.intensity = std::visit([](const auto& v) { return check_ct_intensities(v); }, in.volume);
  for (const std::string& w : in.intensity.warnings) print_message("warning: %s: %s\n", in.name.c_str(), w.c_str());
  return in;
}

void refuse_overwriting_input(const Arguments& args, const Input& in, const std::string& out, bool compress) {
  // never write over a file this command reads (the input header or a data file it names):
  // the writer would replace it before the reading is over
  namespace fs = std::filesystem;
  std::vector<fs::path> inputs;
  if (!in.phantom) {
    const fs::path src(in.name);
    inputs.push_back(src);
    ReadOptions ro;
    ro.allow_external_data = args.has("allow-external-data");
    const std::string ext = detail::lower(src.extension().string());
    if (ext == ".nhdr" || ext == ".nrrd")
      for (const auto& d : read_nrrd_header(src, ro).data) inputs.push_back(d.file);
    if (ext == ".mhd" || ext == ".mha")
      for (const auto& d : read_metaimage_header(src, ro).data) inputs.push_back(d.file);
  }
  const fs::path target(out);
  std::vector<fs::path> outputs{target};
  const std::string oext = detail::lower(target.extension().string());
  if (oext == ".nhdr") outputs.push_back(target.parent_path() / (target.stem().string() + (compress ? ".raw.gz" : ".raw")));
  if (oext == ".mhd") outputs.push_back(target.parent_path() / (target.stem().string() + (compress ? ".zraw" : ".raw")));
  for (const fs::path& o : outputs)
    for (const fs::path& i : inputs) {
      std::error_code ec;
      if (fs::equivalent(o, i, ec) && !ec)
        throw Error(out, "writing it would overwrite " + o.string() + ", which this command reads (" + i.string() +
                             "); write elsewhere");
    }
}

}  // namespace endocast::cli
