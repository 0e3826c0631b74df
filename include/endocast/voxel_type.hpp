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

/// The element types a file may store. The first four are read as they are; the others are
/// converted on read into the type that holds them exactly or nearly so (`memory_type`):
/// int8 to int16 (exact), int32 and uint32 to float (exact up to 2^24 in magnitude, which
/// covers any CT; larger values round to 24 bits), double to float (rounded to nearest;
/// a finite value beyond float's range is an error).
enum class StoredType : std::uint8_t { UInt8, Int16, UInt16, Float32, Int8, Int32, UInt32, Float64 };

/// The stored type of a voxel type (read without conversion).
constexpr StoredType stored_type_of(VoxelType t) noexcept { return static_cast<StoredType>(t); }

/// The type a stored type is held in after reading.
constexpr VoxelType memory_type(StoredType t) noexcept {
  switch (t) {
    case StoredType::UInt8: return VoxelType::UInt8;
    case StoredType::Int16:
    case StoredType::Int8: return VoxelType::Int16;
    case StoredType::UInt16: return VoxelType::UInt16;
    default: return VoxelType::Float32;
  }
}

/// Bytes per stored element.
constexpr std::size_t stored_bytes(StoredType t) noexcept {
  switch (t) {
    case StoredType::UInt8:
    case StoredType::Int8: return 1;
    case StoredType::Int16:
    case StoredType::UInt16: return 2;
    case StoredType::Float64: return 8;
    default: return 4;
  }
}

/// "uint8", "int16", "uint16", "float", "int8", "int32", "uint32", "double".
constexpr std::string_view stored_type_name(StoredType t) noexcept {
  switch (t) {
    case StoredType::Int8: return "int8";
    case StoredType::Int32: return "int32";
    case StoredType::UInt32: return "uint32";
    case StoredType::Float64: return "double";
    default: return voxel_type_name(memory_type(t));
  }
}

/// True when reading `t` converts its values (see `StoredType`).
constexpr bool is_converted(StoredType t) noexcept { return static_cast<int>(t) >= static_cast<int>(StoredType::Int8); }

}  // namespace endocast
