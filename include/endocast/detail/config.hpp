#pragma once
// Build configuration shared by all endocast headers.
//
// ENDOCAST_WITH_ZLIB (set by the endocast::zlib CMake target) switches on gzip/zlib support in
// the readers and writers, ENDOCAST_WITH_BZIP2 (endocast::bzip2) NRRD's bzip2 encoding on read. The functions whose behaviour depends on it live in an inline
// namespace named after the setting, so translation units built with and without zlib never
// violate the one-definition rule when linked together.

#ifndef ENDOCAST_WITH_ZLIB
#define ENDOCAST_WITH_ZLIB 0
#endif

#ifndef ENDOCAST_WITH_BZIP2
#define ENDOCAST_WITH_BZIP2 0
#endif

#if ENDOCAST_WITH_ZLIB && ENDOCAST_WITH_BZIP2
#define ENDOCAST_IO_ABI io_zlib_bzip2
#elif ENDOCAST_WITH_ZLIB
#define ENDOCAST_IO_ABI io_zlib
#elif ENDOCAST_WITH_BZIP2
#define ENDOCAST_IO_ABI io_bzip2
#else
#define ENDOCAST_IO_ABI io_plain
#endif
