#pragma once
/// @file endocast.hpp
/// @brief Everything in endocast: volumes, readers and writers, the phantom, slices.
///
/// Include single headers instead to keep compile times short: `endocast/volume.hpp` for the
/// core, `endocast/io/volume_file.hpp` for reading and writing, `endocast/phantom.hpp` for the
/// synthetic CT colonography phantom. Compressed files need the endocast::zlib CMake target
/// (or ENDOCAST_WITH_ZLIB=1 and -lz).

#include "error.hpp"
#include "io/encoding.hpp"
#include "io/metaimage.hpp"
#include "io/nrrd.hpp"
#include "io/png.hpp"
#include "io/raw.hpp"
#include "io/volume_file.hpp"
#include "phantom.hpp"
#include "slice.hpp"
#include "statistics.hpp"
#include "volume.hpp"
#include "voxel_type.hpp"
