// Uses the core and the zlib part: makes a small phantom, writes it compressed, reads it back.
#ifdef ENDOCAST_CONSUMER_SINGLE_HEADER
#include <endocast/endocast.hpp>  // single_include/: everything in one file
#else
#include <endocast/io/volume_file.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/analysis/statistics.hpp>
#endif

#include <cstdio>
#include <filesystem>

int main() {
  endocast::PhantomParams p;
  p.size = {96, 96, 128};
  p.spacing = {1.5, 1.5, 1.5};
  const endocast::Volume<std::uint16_t> v = endocast::Phantom(p).generate();
  const auto path = std::filesystem::temp_directory_path() / "endocast_consumer.nrrd";
  endocast::write_volume(path, v, {true, endocast::Endian::Little});
  const auto back = endocast::read_volume(path);
  std::filesystem::remove(path);
  const bool same = endocast::hash_voxels(std::get<endocast::Volume<std::uint16_t>>(back)) == endocast::hash_voxels(v);
  std::printf("%s\n", same ? "consumer ok" : "consumer: the volume changed");
  return same ? 0 : 1;
}
