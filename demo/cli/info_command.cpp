#include <cstdio>
#include <iostream>
#include <variant>

#include <endocast/statistics.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast info FILE|--phantom [options]

Prints the geometry, voxel type and intensity statistics of a volume.
)";
}  // namespace

int info_command(int argc, char** argv) {
  if (wants_help(argc, argv)) {
    std::cout << help << "\n" << input_help();
    return 0;
  }
  const Arguments args(argc, argv, 2, input_options(), input_flags());
  const Input in = load_input(args);
  const Geometry& g = geometry(in.volume);
  const Rescale& r = rescale(in.volume);
  const Statistics s = std::visit([](const auto& v) { return compute_statistics(v); }, in.volume);
  std::printf("file       %s\n", in.name.c_str());
  std::printf("type       %s\n", std::string(voxel_type_name(voxel_type(in.volume))).c_str());
  std::printf("size       %llu x %llu x %llu voxels (%llu bytes)\n",
              static_cast<unsigned long long>(g.size.x), static_cast<unsigned long long>(g.size.y),
              static_cast<unsigned long long>(g.size.z),
              static_cast<unsigned long long>(g.voxel_count() * voxel_bytes(voxel_type(in.volume))));
  std::printf("spacing    %g x %g x %g mm\n", g.spacing.x, g.spacing.y, g.spacing.z);
  std::printf("extent     %g x %g x %g mm\n", g.extent_mm().x, g.extent_mm().y, g.extent_mm().z);
  std::printf("origin     (%g, %g, %g) mm\n", g.origin.x, g.origin.y, g.origin.z);
  std::printf("direction  (%g, %g, %g) (%g, %g, %g) (%g, %g, %g)\n", g.direction[0].x, g.direction[0].y,
              g.direction[0].z, g.direction[1].x, g.direction[1].y, g.direction[1].z, g.direction[2].x,
              g.direction[2].y, g.direction[2].z);
  std::printf("space      %s\n", g.space.empty() ? "(not stated)" : g.space.c_str());
  std::printf("rescale    HU = %g * stored + %g\n", r.slope, r.intercept);
  std::printf("stored     min %g, p1 %g, median %g, p99 %g, max %g, mean %.4g, stddev %.4g\n", s.min, s.p1,
              s.p50, s.p99, s.max, s.mean, s.stddev);
  std::printf("hash       %016llx (FNV-1a of the voxel bytes in memory)\n",
              static_cast<unsigned long long>(std::visit([](const auto& v) { return hash_voxels(v); }, in.volume)));
  if (s.non_finite) std::printf("non-finite %llu voxels (NaN or infinite)\n", static_cast<unsigned long long>(s.non_finite));
  return 0;
}

}  // namespace endocast::cli
