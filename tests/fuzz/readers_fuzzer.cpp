// libFuzzer target: any bytes as a .nrrd, a .mha and a .nii file.
// The reader must answer with a volume or an endocast::Error, never crash, hang or over-allocate.
#include <endocast/analysis/non_finite.hpp>
#include <endocast/analysis/statistics.hpp>
#include <endocast/io/volume_file.hpp>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <variant>
#include <filesystem>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("endocast_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  for (const char* name : {"f.nrrd", "f.mha", "f.nii"}) {
    const auto path = dir / name;
    if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
      std::fwrite(data, 1, size, f);
      std::fclose(f);
    }
    try {
      auto v = endocast::read_volume(path);
      (void)endocast::geometry(v);
      // what the tools do next: non-finite voxels repaired, then statistics with none left
      std::visit([](auto& volume) {
        (void)endocast::repair_non_finite(volume);
        if (endocast::compute_statistics(volume).non_finite != 0) std::abort();
      }, v);
    } catch (const endocast::Error&) {
    }
  }
  return 0;
}
