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

Rewrites a volume in another format, chosen by OUT's extension (.nrrd, .nhdr, .mha, .mhd,
.nii, .nii.gz), in the LPS frame with the patient position (NIfTI: its RAS sform and qform,
and no patient position, which NIfTI cannot hold). The voxels are written in HU with the
standard fields only (int16 when every HU is an integer in its range, else float), so that
unu, VTK, ITK and 3D Slicer show HU.

Options:
  --keep-stored    keep the stored values and write the rescale in endocast's own fields
                   (endocast_rescale_slope/intercept), which other tools ignore
  --compress       gzip (NRRD) or zlib (MetaImage) compression; NIfTI is compressed by its
                   name (.nii.gz)
  --big-endian     store multi-byte voxels big endian
  --force          replace an existing data file beside OUT that the header being replaced
                   does not name
)";
}  // namespace

int run_convert(const Arguments& args) {
  const auto split = args.split_last("output file");
  const std::string& out = split.first;
  Input in = load_input(split.second);
  refuse_overwriting_input(args, in, out, args.has("compress"));
  // in HU with the standard fields only (int16 when exact, else float): other tools read HU
  const std::string name = in.name;
  const AnyVolume volume = args.has("keep-stored") ? std::move(in.volume) : hu_volume(std::move(in.volume));
  write_volume(out, volume,
               WriteOptions{args.has("compress"), args.has("big-endian") ? Endian::Big : Endian::Little, args.has("force")});
  std::printf("wrote %s from %s (%s%s)\n", out.c_str(), name.c_str(), std::string(voxel_type_name(voxel_type(volume))).c_str(),
              rescale(volume) == Rescale{} ? " HU" : ", stored values with the rescale in endocast's own fields");
  return 0;
}

Command convert_command() {
  return {"convert", "rewrite a volume as NRRD, MetaImage or NIfTI, compressed or not", help, true, {}, {"compress", "big-endian", "force", "keep-stored"}, run_convert};
}

}  // namespace endocast::cli
