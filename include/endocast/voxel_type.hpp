#pragma once
/// @file voxel_type.hpp
/// @brief The voxel types endocast stores: uint8, int16, uint16 and float32.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace endocast {

/// The stored voxel type of a volume. 12-bit CT arrives as int16 (HU) or uint16 (HU + offset).
enum class VoxelType : std::uint8_t { UInt8, Int16, UInt16, Float32 };

/// True for the four voxel types a `Volume` may hold.
template <class T>
inline constexpr bool is_voxel_type_v =
    std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::int16_t> ||
    std::is_same_v<T, std::uint16_t> || std::is_same_v<T, float>;

/// The `VoxelType` tag of a C++ voxel type.
template <class T>
constexpr VoxelType voxel_type_of() noexcept {
  static_assert(is_voxel_type_v<T>, "endocast volumes hold uint8_t, int16_t, uint16_t or float");
  if constexpr (std::is_same_v<T, std::uint8_t>) return VoxelType::UInt8;
  else if constexpr (std::is_same_v<T, std::int16_t>) return VoxelType::Int16;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return VoxelType::UInt16;
  else return VoxelType::Float32;
}

/// Bytes per voxel of a type.
constexpr std::size_t voxel_bytes(VoxelType t) noexcept {
  switch (t) {
    case VoxelType::UInt8: return 1;
    case VoxelType::Int16:
    case VoxelType::UInt16: return 2;
    case VoxelType::Float32: return 4;
  }
  return 0;
}

/// Short lower-case name: "uint8", "int16", "uint16", "float".
constexpr std::string_view voxel_type_name(VoxelType t) noexcept {
  switch (t) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::Int16: return "int16";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Float32: return "float";
  }
  return "?";
}

}  // namespace endocast
