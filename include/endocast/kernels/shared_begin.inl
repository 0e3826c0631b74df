// One source for each kernel, compiled as C++ and emitted as GLSL: the words of the shared
// source, defined before a struct includes its kernels (kernels/shared_kernels.hpp,
// render/ray_program.hpp) and undefined after them (kernels/shared_end.inl). Internal.
//
// A kernel is written once, in the common subset of C++ and GLSL, inside
// ENDOCAST_SHARED_SOURCE(name, code). In C++ the code is compiled as member functions of the
// kernel struct `endocast::detail::shared::SharedKernels<real, Source>` (kernels/shared_kernels.hpp),
// and the same text, stringified by the preprocessor before any macro in it is expanded,
// becomes the static string `name_glsl` that the GLSL emitter writes out. The macros below are
// the only words that differ between the languages; the GLSL emitter defines their GLSL
// meaning in the shader's preamble:
//
//   word                 C++ (in the kernel struct)    GLSL
//   ENDOCAST_FN          (nothing)                     (nothing)
//   ENDOCAST_CONST       static constexpr              const
//   ENDOCAST_OUT(T)      T&                            out T
//   ENDOCAST_INOUT(T)    T&                            inout T
//   real                 the scalar type (float/double) float
//   vec3, mat3, ...      glm::vec<3, real>, ...         vec3, mat3, ...
//
//   ENDOCAST_WHEN(f)     if constexpr (Features::f)    the block, emitted only for a plan with f
//
// Rules for shared code: literals as real(0.5); no arrays (use vec4); structs built member by
// member (no constructors); functions declared before use; no preprocessor lines inside.

#define ENDOCAST_INSIDE_SHARED_KERNELS 1
#define ENDOCAST_FN
#define ENDOCAST_CONST static constexpr
#define ENDOCAST_OUT(T) T&
#define ENDOCAST_INOUT(T) T&

#define ENDOCAST_SHARED_SOURCE(name, ...) \
  __VA_ARGS__                             \
  static constexpr const char* name##_glsl = #__VA_ARGS__;
