#include "input.hpp"

#include <endocast/io/raw.hpp>
#include <endocast/io/volume_file.hpp>

namespace endocast::cli {

const std::set<std::string>& input_options() {
  static const std::set<std::string> o{"preset", "size", "spacing", "seed", "noise", "psf", "fluid-hu",
                                       "fluid-depth", "polyps", "stool", "threads", "raw-size",
                                       "raw-type", "raw-endian", "raw-spacing", "raw-header-bytes"};
  return o;
}
const std::set<std::string>& input_flags() {
  static const std::set<std::string> f{"phantom", "no-vertebra", "allow-external-data"};
  return f;
}

const char* input_help() {
  return R"(Input (a file, or the built-in phantom):
  FILE                      .nrrd, .nhdr, .mha, .mhd, or .raw with --raw-size and --raw-type
  --raw-size XxYxZ          raw only: voxels per axis
  --raw-type T              raw only: uint8, int16, uint16 or float
  --raw-endian E            raw only: little (default) or big
  --raw-spacing a,b,c       raw only: spacing in mm (default 1)
  --raw-header-bytes N      raw only: bytes to skip before the voxels
  --allow-external-data     a detached header may name data files outside its folder
                            (absolute, .., or a link out of it; refused by default)
  --phantom                 the synthetic CT colonography phantom instead of a file
  --preset NAME             phantom preset: paper (default), clinical, low-tag, thin-pools,
                            coated, anisotropic, prone (docs/phantom.md); the options below
                            change it
  --size N|XxYxZ            phantom voxels (default 256)
  --spacing a|a,b,c         phantom spacing in mm (default 0.7,0.7,1.0)
  --seed S                  phantom seed (default 1)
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

PhantomParams phantom_params(const Arguments& args) {
  PhantomParams p;
  try {
    p = phantom_preset(args.text("preset", "paper"));
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  p.size = args.size("size", p.size);
  p.spacing = args.vec3("spacing", p.spacing);
  p.seed = static_cast<std::uint64_t>(args.integer("seed", static_cast<std::int64_t>(p.seed), 0, INT64_MAX));
  p.noise_sigma_hu = args.number("noise", p.noise_sigma_hu);
  p.psf_sigma_voxels = args.number("psf", p.psf_sigma_voxels);
  p.fluid_hu = args.number("fluid-hu", p.fluid_hu);
  p.fluid_depth_mm = args.number("fluid-depth", p.fluid_depth_mm);
  p.polyp_count = static_cast<int>(args.integer("polyps", p.polyp_count, 0, 32));
  p.stool_count = static_cast<int>(args.integer("stool", p.stool_count, 0, 32));
  p.vertebra = !args.has("no-vertebra");
  try {
    p.validate();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  return p;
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
    in.volume = in.phantom->generate(thread_count(args));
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
  } else {
    ReadOptions options;
    options.allow_external_data = args.has("allow-external-data");
    in.volume = read_volume(in.name, options);
  }
  return in;
}

}  // namespace endocast::cli
