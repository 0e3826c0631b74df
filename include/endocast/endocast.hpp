#pragma once
/// @file endocast.hpp
/// @brief Everything in endocast: volumes, readers and writers, the phantom, slices, the
/// filtering, curvature, hit-search and classifier kernels and their GLSL emitter, and the
/// CPU cleansing renderer and the GLSL of the GPU ray program. The GL runner
/// (endocast/render/gl/*.hpp) needs OpenGL and is not included here.
///
/// Include single headers instead to keep compile times short: `endocast/volume.hpp` for the
/// core, `endocast/io/volume_file.hpp` for reading and writing, `endocast/phantom/phantom.hpp` for the
/// synthetic CT colonography phantom. Compressed files need the endocast::zlib CMake target
/// (or ENDOCAST_WITH_ZLIB=1 and -lz).

// foundation: errors, voxel types, volumes and the patient frame
#include "error.hpp"
#include "patient_frame.hpp"
#include "volume.hpp"
#include "voxel_type.hpp"
// io: files in and out
#include "io/encoding.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/nrrd.hpp"
#include "io/png.hpp"
#include "io/raw.hpp"
#include "io/read_options.hpp"
#include "io/read_progress.hpp"
#include "io/volume_file.hpp"
// kernels: the shared C++/GLSL sources and their emitter
#include "kernels/glsl_emitter.hpp"
// sampling: filters, derivatives and curvature
#include "sampling/bspline_prefilter.hpp"
#include "sampling/cubic_bspline.hpp"
#include "sampling/cubic_bspline_batch.hpp"
#include "sampling/curvature.hpp"
#include "sampling/derivatives.hpp"
#include "sampling/gpu_bspline.hpp"
#include "sampling/simd_path.hpp"
#include "sampling/trilinear.hpp"
// ray: crossings along rays and the transition classifier
#include "ray/bisect_crossings.hpp"
#include "ray/hit_search.hpp"
#include "ray/transition_classifier.hpp"
// analysis: what a volume holds
#include "analysis/centreline.hpp"
#include "analysis/distance_transform.hpp"
#include "analysis/intensity_check.hpp"
#include "analysis/non_finite.hpp"
#include "analysis/statistics.hpp"
#include "analysis/tagging.hpp"
// render: the ray program, its contract and its pictures
#include "render/bricks.hpp"
#include "render/camera.hpp"
#include "render/camera_file.hpp"
#include "render/cleansing_renderer.hpp"
#include "render/gbuffers.hpp"
#include "render/gpu_ray_program.hpp"
#include "render/params.hpp"
#include "render/ray_program.hpp"
#include "render/render_volume.hpp"
#include "render/simple_shading.hpp"
#include "render/slice.hpp"
// mesh: the wall as a surface
#include "mesh/polyp_candidates.hpp"
#include "mesh/surface_extraction.hpp"
#include "mesh/view_mesh.hpp"
#include "mesh/wall_coverage.hpp"

#include "cleanse/cleansed_frame.hpp"
#include "cleanse/cleansed_volume.hpp"
// phantom: the synthetic CT colonography volume with ground truth
#include "phantom/cleansed_volume_error.hpp"
#include "phantom/phantom.hpp"
