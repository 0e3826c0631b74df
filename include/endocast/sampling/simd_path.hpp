#pragma once
/// @file simd_path.hpp
/// @brief Which vector instructions the batched kernels run with, chosen once at run time.
///
/// The batched kernels (cubic_bspline_batch.hpp) are compiled for AVX-512, for AVX2 with FMA
/// and as plain scalar code in every translation unit that uses them, whatever the compiler's
/// -m flags; the widest that the CPU running the program has is picked at the first call. The
/// environment variable ENDOCAST_SIMD (`scalar`, `avx2` or `avx512`) caps that choice, for
/// comparing the paths on one machine. Off x86 (or with a compiler other than GCC or clang, or
/// with GCC not optimising: -O0) only the scalar path exists.

#include <cstdlib>
#include <cstring>

// g++ 12 stops with an internal compiler error on the lane kernels when it does not optimise
// (-O0, a Debug build); unoptimised, they would be no faster than the scalar path anyway.
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__clang__) || (defined(__GNUC__) && defined(__OPTIMIZE__)))
#define ENDOCAST_SIMD_X86 1
#include <immintrin.h>
#else
#define ENDOCAST_SIMD_X86 0
#endif

namespace endocast {

/// The instruction set of a batched call: `Best` is the widest the CPU has (capped by
/// ENDOCAST_SIMD); a named path the CPU lacks falls back to the widest narrower one.
enum class SimdPath { Best, Scalar, Avx2, Avx512 };

/// Whether this CPU (and this build) can run `path`.
inline bool simd_path_available(SimdPath path) noexcept {
  if (path == SimdPath::Best || path == SimdPath::Scalar) return true;
#if ENDOCAST_SIMD_X86
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (path == SimdPath::Avx2) return avx2;
  return avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

/// The path a call asking for `path` runs (never `Best`).
inline SimdPath resolved_simd_path(SimdPath path = SimdPath::Best) noexcept {
  static const SimdPath cap = [] {
    const char* env = std::getenv("ENDOCAST_SIMD");
    if (env && std::strcmp(env, "scalar") == 0) return SimdPath::Scalar;
    if (env && std::strcmp(env, "avx2") == 0) return SimdPath::Avx2;
    return SimdPath::Avx512;
  }();
  SimdPath p = path == SimdPath::Best ? cap : path;
  if (p == SimdPath::Avx512 && !simd_path_available(SimdPath::Avx512)) p = SimdPath::Avx2;
  if (p == SimdPath::Avx2 && !simd_path_available(SimdPath::Avx2)) p = SimdPath::Scalar;
  return p;
}

/// The path's name: "scalar", "avx2" or "avx512" ("best" for `Best`).
inline const char* simd_path_name(SimdPath path) noexcept {
  switch (path) {
    case SimdPath::Scalar: return "scalar";
    case SimdPath::Avx2: return "avx2";
    case SimdPath::Avx512: return "avx512";
    default: return "best";
  }
}

}  // namespace endocast

// A region of functions compiled for one instruction set, whatever the command line says. Every
// function in it has that target, so the vector ABI warning (-Wpsabi) cannot apply; GCC 12's own
// gather intrinsics start from an "undefined" register that -Wuninitialized reports.
#if ENDOCAST_SIMD_X86 && defined(__clang__)
#define ENDOCAST_DETAIL_TARGET_AVX2_BEGIN                                                \
  _Pragma("clang attribute push(__attribute__((target(\"avx2,fma\"))), apply_to = function)") \
      _Pragma("clang attribute push(__attribute__((nodebug)), apply_to = hasType(functionType))") \
      _Pragma("clang diagnostic push") _Pragma("clang diagnostic ignored \"-Wpsabi\"")
#define ENDOCAST_DETAIL_TARGET_AVX512_BEGIN                                                                      \
  _Pragma("clang attribute push(__attribute__((target(\"avx2,fma,avx512f,avx512dq,avx512bw,avx512vl\"))), apply_to = function)") \
      _Pragma("clang attribute push(__attribute__((nodebug)), apply_to = hasType(functionType))") \
      _Pragma("clang diagnostic push") _Pragma("clang diagnostic ignored \"-Wpsabi\"")
#define ENDOCAST_DETAIL_TARGET_END \
  _Pragma("clang diagnostic pop") _Pragma("clang attribute pop") _Pragma("clang attribute pop")
#elif ENDOCAST_SIMD_X86
#define ENDOCAST_DETAIL_TARGET_AVX2_BEGIN                                                              \
  _Pragma("GCC push_options") _Pragma("GCC target(\"avx2,fma\")") _Pragma("GCC diagnostic push") \
      _Pragma("GCC diagnostic ignored \"-Wpsabi\"") _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#define ENDOCAST_DETAIL_TARGET_AVX512_BEGIN                                                         \
  _Pragma("GCC push_options") _Pragma("GCC target(\"avx2,fma,avx512f,avx512dq,avx512bw,avx512vl\")") \
      _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wpsabi\"")                   \
          _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#define ENDOCAST_DETAIL_TARGET_END _Pragma("GCC diagnostic pop") _Pragma("GCC pop_options")
#endif
