#pragma once
// gzip / zlib streams for the NRRD and MetaImage readers and writers. Without zlib
// (ENDOCAST_WITH_ZLIB == 0) every call throws an Error that says how to enable it.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "../../error.hpp"
#include "../../detail/config.hpp"
#include "../read_progress.hpp"

#if ENDOCAST_WITH_ZLIB
#include <zlib.h>
#endif

namespace endocast::detail {
inline namespace ENDOCAST_IO_ABI {

/// deflate cannot compress better than about 1032:1, so a compressed stream of n bytes never
/// justifies more than this many output bytes per input byte.
inline constexpr std::uint64_t max_deflate_ratio = 1032;

inline constexpr bool zlib_available = ENDOCAST_WITH_ZLIB != 0;

[[noreturn]] inline void no_zlib(const std::string& file) {
  throw Error(file, "compressed data needs zlib: link the endocast::zlib CMake target "
                    "(or define ENDOCAST_WITH_ZLIB=1 and link -lz)");
}

/// Inflates a gzip or zlib stream (detected from its header; concatenated gzip members are
/// accepted) into exactly `out_size` bytes at `dst`.
inline void inflate_exact(const unsigned char* src, std::uint64_t src_size, unsigned char* dst,
                          std::uint64_t out_size, const std::string& file) {
#if ENDOCAST_WITH_ZLIB
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw Error(file, "zlib cannot start inflating");
  constexpr std::uint64_t chunk = std::numeric_limits<uInt>::max() / 2;
  constexpr std::uint64_t report_every = 1u << 23;  // output bytes between progress reports
  std::uint64_t in_left = src_size, out_left = out_size;
  zs.next_in = const_cast<Bytef*>(src);
  zs.next_out = dst;
  int rc = Z_OK;
  while (out_left > 0) {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = static_cast<uInt>(std::min(in_left, chunk));
      in_left -= zs.avail_in;
    }
    zs.avail_out = static_cast<uInt>(std::min(out_left, report_every));
    const uInt before = zs.avail_out;
    rc = inflate(&zs, Z_NO_FLUSH);
    out_left -= before - zs.avail_out;
    advance_read_progress(before - zs.avail_out);
    if (rc == Z_STREAM_END) {
      if (out_left == 0) break;
      if (zs.avail_in == 0 && in_left == 0) break;
      if (inflateReset(&zs) != Z_OK) break;  // next gzip member
      continue;
    }
    if (rc == Z_BUF_ERROR && zs.avail_in == 0 && in_left == 0) break;
    if (rc != Z_OK) {
      const std::string msg = zs.msg ? zs.msg : "corrupt stream";
      inflateEnd(&zs);
      throw Error(file, "compressed data is corrupt (" + msg + ")");
    }
  }
  if (out_left == 0) {
    // the voxels are filled: the stream must end here, with nothing after it (more data would
    // mean the sizes or a skip are wrong and the voxels read are not the file's)
    if (rc != Z_STREAM_END) {
      unsigned char probe[64];
      if (zs.avail_in == 0 && in_left > 0) {
        zs.avail_in = static_cast<uInt>(std::min(in_left, chunk));
        in_left -= zs.avail_in;
      }
      zs.next_out = probe;
      zs.avail_out = sizeof probe;
      rc = inflate(&zs, Z_NO_FLUSH);
      if (zs.avail_out < sizeof probe) {
        inflateEnd(&zs);
        throw Error(file, "compressed data inflates to more than the " + std::to_string(out_size) +
                              " bytes the sizes need: the sizes, the type or a byte skip is wrong");
      }
    }
    const std::uint64_t rest = zs.avail_in + in_left;
    if (rc == Z_STREAM_END && rest > 0) {
      const bool member = zs.avail_in >= 2 && zs.next_in[0] == 0x1f && zs.next_in[1] == 0x8b;
      inflateEnd(&zs);
      throw Error(file, member ? "compressed data holds another gzip member after the " + std::to_string(out_size) +
                                     " bytes the sizes need"
                               : std::to_string(rest) + " bytes of trailing garbage follow the compressed stream");
    }
  }
  inflateEnd(&zs);
  if (out_left > 0)
    throw Error(file, "compressed data is truncated: it inflates to " +
                          std::to_string(out_size - out_left) + " bytes, the sizes need " +
                          std::to_string(out_size));
#else
  (void)src, (void)src_size, (void)dst, (void)out_size;
  no_zlib(file);
#endif
}

/// Deflates `size` bytes; `gzip_wrapper` selects a gzip (NRRD) or zlib (MetaImage) stream.
inline std::vector<unsigned char> deflate_buffer(const void* data, std::uint64_t size,
                                                 bool gzip_wrapper, const std::string& file,
                                                 int level = 6) {
#if ENDOCAST_WITH_ZLIB
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, gzip_wrapper ? 15 + 16 : 15, 8,
                   Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error(file, "zlib cannot start deflating");
  std::vector<unsigned char> out;
  constexpr std::uint64_t chunk = 1u << 24;
  std::uint64_t in_left = size;
  zs.next_in = static_cast<Bytef*>(const_cast<void*>(data));
  int rc = Z_OK;
  do {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = static_cast<uInt>(std::min(in_left, chunk));
      in_left -= zs.avail_in;
    }
    const std::size_t old = out.size();
    out.resize(old + chunk);
    zs.next_out = out.data() + old;
    zs.avail_out = static_cast<uInt>(chunk);
    rc = deflate(&zs, in_left == 0 ? Z_FINISH : Z_NO_FLUSH);
    out.resize(old + (chunk - zs.avail_out));
    if (rc == Z_STREAM_ERROR) {
      deflateEnd(&zs);
      throw Error(file, "zlib failed while deflating");
    }
  } while (rc != Z_STREAM_END);
  deflateEnd(&zs);
  return out;
#else
  (void)data, (void)size, (void)gzip_wrapper, (void)level;
  no_zlib(file);
#endif
}

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast::detail
