#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <endocast/io/volume_file.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast convert FILE|--phantom OUT [options]

Rewrites a volume in another format, chosen by OUT's extension (.nrrd, .nhdr, .mha, .mhd),
voxel for voxel.

Options:
  --compress       gzip (NRRD) or zlib (MetaImage) compression
  --big-endian     store multi-byte voxels big endian
)";
}  // namespace

int convert_command(int argc, char** argv) {
  if (wants_help(argc, argv)) {
    std::cout << help << "\n" << input_help();
    return 0;
  }
  auto flags = input_flags();
  flags.insert({"compress", "big-endian"});
  Arguments args(argc, argv, 2, input_options(), flags);
  std::vector<std::string> positional = args.positional();
  if (positional.empty()) throw UsageError("give the output file");
  const std::string out = positional.back();
  positional.pop_back();
  const Input in = load_input(args.with_positional(positional));
  write_volume(out, in.volume, WriteOptions{args.has("compress"), args.has("big-endian") ? Endian::Big : Endian::Little});
  std::printf("wrote %s from %s\n", out.c_str(), in.name.c_str());
  return 0;
}

}  // namespace endocast::cli
