// The types and parameters of the cleansing ray program's decisions (kernels/ray_program.inl),
// shared by the CPU renderer and the emitted GLSL. Lengths in world mm, intensities in HU.
//   EndocastRayParams  the knobs (level_sigma: the field's blur across a level, mm; 0: neither
//                      the junction normals nor the fluid beside a wall below a level;
//                      junction_normals: 1 on, 0 off) the decisions read (render/ray_program.hpp
//                      fills them from RenderParams; in GLSL the uniform `endocast_q`)
//   EndocastHit        a surface found along a ray: t (mm), and whether it was met from air
//   EndocastPixel      what the decisions give a pixel (render/gbuffers.hpp's buffers), and
//                      where its curvature is to be taken (the backend samples the Hessian)
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included by render/ray_program.hpp only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/ray_types.inl is internal: include endocast/render/ray_program.hpp"
#endif
ENDOCAST_SHARED_SOURCE(ray_types,
struct EndocastRayParams {
  real iso;
  real second_iso;
  real step;
  real mean_spacing;
  real tissue;
  real edge_width;
  real wall_cap;
  real film_lo;
  real film_hi;
  real level_tolerance;
  real mip_lo;
  real mip_hi;
  real gradient_lo;
  real gradient_hi;
  real align_lo;
  real align_hi;
  real w_gradient;
  real w_gravity;
  real decide_lo;
  real decide_hi;
  int k;
  real pv_step;
  real tf_centre;
  real tf_half_width;
  real tf_gradient_lo;
  real tf_gradient_hi;
  real tf_opacity;
  real full_opacity;
  real level_sigma;
  real junction_normals;  // 1: the level edge's gradient taken off at a fluid line (ray_junction), 0: not
  vec3 gravity_up;
};
struct EndocastHit {
  bool found;
  real t;
  bool from_air;
};
struct EndocastPixel {
  int transition;
  real depth;
  real initial_depth;
  real fluid_depth;
  real p;
  real high_intensity;
  real reconstructed;
  vec3 normal;
  vec3 position;
  bool curvature;
  real curvature_t;
  bool curvature_from_high;
};
ENDOCAST_CONST int endocast_start_air = 0;
ENDOCAST_CONST int endocast_start_tissue = 1;
ENDOCAST_CONST int endocast_start_fluid = 2;
ENDOCAST_CONST int endocast_max_walk_steps = 1048576;
)
