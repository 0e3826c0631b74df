#pragma once
/// @file endocast.hpp
/// @brief Everything in endocast: volumes, readers and writers, the phantom, slices, the
/// filtering, curvature, hit-search and classifier kernels and their GLSL emitter, and the
/// CPU cleansing renderer and the GLSL of the GPU ray program. The GL runner
/// (endocast/gl/*.hpp) needs OpenGL and is not included here.
///
/// Include single headers instead to keep compile times short: `endocast/volume.hpp` for the
/// core, `endocast/io/volume_file.hpp` for reading and writing, `endocast/phantom.hpp` for the
/// synthetic CT colonography phantom. Compressed files need the endocast::zlib CMake target
/// (or ENDOCAST_WITH_ZLIB=1 and -lz).

#include "bspline_prefilter.hpp"
#include "camera.hpp"
#include "centreline.hpp"
#include "cleansing_renderer.hpp"
#include "cubic_bspline.hpp"
#include "cubic_bspline_batch.hpp"
#include "curvature.hpp"
#include "derivatives.hpp"
#include "error.hpp"
#include "glsl_emitter.hpp"
#include "gpu_bspline.hpp"
#include "gpu_ray_program.hpp"
#include "hit_search.hpp"
#include "intensity_check.hpp"
#include "io/encoding.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/nrrd.hpp"
#include "io/png.hpp"
#include "io/raw.hpp"
#include "io/read_options.hpp"
#include "io/read_progress.hpp"
#include "io/volume_file.hpp"
#include "patient_frame.hpp"
#include "simd_path.hpp"
#include "phantom.hpp"
#include "simple_shading.hpp"
#include "slice.hpp"
#include "statistics.hpp"
#include "surface_extraction.hpp"
#include "tagging.hpp"
#include "transition_classifier.hpp"
#include "trilinear.hpp"
#include "volume.hpp"
#include "view_mesh.hpp"
#include "voxel_type.hpp"
