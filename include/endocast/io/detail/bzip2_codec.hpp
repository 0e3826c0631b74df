#pragma once
// bzip2 streams for NRRD's bzip2 encoding (read only). Without libbz2 (ENDOCAST_WITH_BZIP2 == 0)
// every call throws an Error that says how to enable it.

#include <cstdint>
#include <limits>
#include <string>

#include "../../error.hpp"
#include "../../detail/config.hpp"

#if ENDOCAST_WITH_BZIP2
#include <bzlib.h>
#endif

namespace endocast::detail {
inline namespace ENDOCAST_IO_ABI {

inline constexpr bool bzip2_available = ENDOCAST_WITH_BZIP2 != 0;

[[noreturn]] inline void no_bzip2(const std::string& file) {
  throw Error(file, "bzip2 data needs libbz2: link the endocast::bzip2 CMake target "
                    "(or define ENDOCAST_WITH_BZIP2=1 and link -lbz2)");
}

/// Decompresses one or more concatenated bzip2 streams into exactly `out_size` bytes; throws
/// `Error` naming `file` for corrupt, short or over-long data.
#if ENDOCAST_WITH_BZIP2
inline void bunzip2_exact(const unsigned char* src, std::uint64_t src_size, unsigned char* dst, std::uint64_t out_size,
                          const std::string& file) {
  std::uint64_t in_pos = 0, out_pos = 0;
  constexpr std::uint64_t chunk = std::numeric_limits<unsigned int>::max() / 2;
  while (true) {
    bz_stream s{};
    if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) throw Error(file, "bzip2: cannot start decompression");
    int rc = BZ_OK;
    while (rc == BZ_OK) {
      const std::uint64_t in_n = std::min(chunk, src_size - in_pos), out_n = std::min(chunk, out_size - out_pos);
      // bzlib's pointers are not const-qualified; it never writes through next_in
      s.next_in = const_cast<char*>(reinterpret_cast<const char*>(src + in_pos));  // NOLINT
      s.avail_in = static_cast<unsigned int>(in_n);
      s.next_out = reinterpret_cast<char*>(dst + out_pos);
      s.avail_out = static_cast<unsigned int>(out_n);
      char probe = 0;
      if (out_n == 0) s.next_out = &probe, s.avail_out = 1;  // detect data beyond the voxels
      rc = BZ2_bzDecompress(&s);
      in_pos += in_n - s.avail_in;
      if (out_n == 0) {
        if (s.avail_out == 0) {
          BZ2_bzDecompressEnd(&s);
          throw Error(file, "bzip2 data holds more than the " + std::to_string(out_size) + " bytes the sizes need");
        }
      } else {
        out_pos += out_n - s.avail_out;
      }
      if (rc == BZ_OK && in_n - s.avail_in == 0 && out_n - s.avail_out == 0 && in_pos >= src_size) break;
    }
    BZ2_bzDecompressEnd(&s);
    if (rc != BZ_STREAM_END && rc != BZ_OK) throw Error(file, "bzip2 data is corrupt (error " + std::to_string(rc) + ")");
    if (rc == BZ_OK)
      throw Error(file, "bzip2 data is truncated: " + std::to_string(out_pos) + " of " + std::to_string(out_size) + " bytes");
    if (in_pos >= src_size) break;  // the last stream ended
    if (out_pos == out_size)
      throw Error(file, "bzip2 data holds another stream after the " + std::to_string(out_size) + " bytes the sizes need");
  }
  if (out_pos != out_size)
    throw Error(file, "bzip2 data is truncated: " + std::to_string(out_pos) + " of " + std::to_string(out_size) + " bytes");
}
#else
inline void bunzip2_exact(const unsigned char*, std::uint64_t, unsigned char*, std::uint64_t, const std::string& file) {
  no_bzip2(file);
}
#endif

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast::detail
