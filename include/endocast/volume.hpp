#pragma once
/// @file volume.hpp
/// @brief Owning `Volume<T>` and non-owning `VolumeView<T>` of 3D scalar images with their
/// geometry (sizes, anisotropic spacing in mm, origin, direction cosines).
///
/// Frames. *Index space* is continuous: index (0,0,0) is the centre of the first voxel and x
/// varies fastest in memory. *World space* is the file's patient frame in millimetres:
///   world = origin + direction * (spacing ⊙ index),
/// where column a of `direction` is the unit world direction of index axis a (ITK's and NRRD's
/// convention). World is LPS millimetres (patient_frame.hpp): the readers convert what a file
/// states into it, and `Geometry::space` says whether the file stated a patient orientation.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

#include <glm/ext/vector_uint3_sized.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec3.hpp>

#include "detail/checked.hpp"
#include "detail/text.hpp"

/// Declares, inside a class that keeps a view of the volume it is made from, the constructors
/// that would make it from a temporary `Volume` (with any further arguments) as deleted: the
/// volume would be gone while the object still reads it, so this is refused at compile time
/// (keep the volume in a variable, or pass a view of one that lives).
#define ENDOCAST_REFUSE_TEMPORARY_VOLUMES(Class)                   \
  template <class U, class... Rest>                                \
  explicit Class(::endocast::Volume<U>&&, Rest&&...) = delete;     \
  template <class U, class... Rest>                                \
  explicit Class(const ::endocast::Volume<U>&&, Rest&&...) = delete;
#include "error.hpp"
#include "patient_frame.hpp"
#include "voxel_type.hpp"

namespace endocast {

/// Largest accepted extent of one axis, in voxels. Larger sizes are treated as corrupt headers.
inline constexpr std::uint64_t max_axis_voxels = std::uint64_t{1} << 20;
/// Largest accepted volume in bytes (64 GiB); larger sizes are treated as corrupt headers.
inline constexpr std::uint64_t max_volume_bytes = std::uint64_t{1} << 36;
/// Accepted voxel spacing, mm: anything outside is a corrupt header, not a scanner.
inline constexpr double min_spacing_mm = 1e-6, max_spacing_mm = 1e6;
/// Largest |origin| accepted on any axis, in mm (a kilometre: a scanner's frame is metres across,
/// and 1e308 would overflow the first world coordinate computed from it).
inline constexpr double max_origin_mm = 1e6;

/// Maps stored voxel values to Hounsfield units: HU = slope * stored + intercept
/// (DICOM's rescale). The phantom stores uint16 = HU + 1024, so its intercept is -1024.
struct Rescale {
  double slope = 1.0;      ///< HU per stored unit
  double intercept = 0.0;  ///< HU at stored value 0
  [[nodiscard]] constexpr double to_hu(double stored) const noexcept {
    return slope * stored + intercept;
  }
  [[nodiscard]] constexpr double from_hu(double hu) const noexcept {
    return (hu - intercept) / slope;
  }
  friend constexpr bool operator==(const Rescale& a, const Rescale& b) noexcept {
    return a.slope == b.slope && a.intercept == b.intercept;
  }
};

/// Throws `Error` naming `file` unless the rescale maps every value `type` can hold to a finite
/// HU: slope finite and non-zero, intercept finite, slope * stored + intercept finite at the
/// type's extremes (a header's rescale of 1e308 would make a uint16 volume's HU infinite).
inline void validate_rescale(const Rescale& r, VoxelType type, const std::string& file) {
  if (!std::isfinite(r.slope) || r.slope == 0 || !std::isfinite(r.intercept))
    throw Error(file, "rescale slope or intercept is invalid (slope must be finite and non-zero, intercept finite)");
  double lo = 0, hi = 255;
  switch (type) {
    case VoxelType::UInt8: break;
    case VoxelType::Int16: lo = -32768, hi = 32767; break;
    case VoxelType::UInt16: hi = 65535; break;
    case VoxelType::Float32: lo = -3.4028234663852886e38, hi = 3.4028234663852886e38; break;
  }
  if (!std::isfinite(r.to_hu(lo)) || !std::isfinite(r.to_hu(hi)))
    throw Error(file, "rescale slope " + detail::format_g(r.slope) + " and intercept " + detail::format_g(r.intercept) +
                          " map the voxel type's range to infinite HU");
}

/// Sizes, spacing, origin and direction of a volume; see the file comment for the frames.
struct Geometry {
  glm::u64vec3 size{0, 0, 0};       ///< voxels along x, y, z
  glm::dvec3 spacing{1.0, 1.0, 1.0};  ///< mm between voxel centres along each index axis
  glm::dvec3 origin{0.0, 0.0, 0.0};   ///< world mm of the centre of voxel (0,0,0)
  glm::dmat3 direction{1.0};          ///< column a: unit world direction of index axis a
  std::string space;                  ///< "left-posterior-superior" (the world frame, LPS) when the file
                                      ///< stated a patient orientation; otherwise empty or the file's
                                      ///< non-anatomical frame ("3D-left-handed", ...)
  std::optional<PatientPosition> patient_position;  ///< as the file states it (DICOM, NRRD key); may be empty

  /// True when the world coordinates are patient LPS (the file stated an orientation).
  [[nodiscard]] bool has_patient_frame() const noexcept { return space == lps_space; }

  /// Number of voxels; throws `Error` if it overflows.
  [[nodiscard]] std::uint64_t voxel_count() const {
    return detail::checked_mul(detail::checked_mul(size.x, size.y, "", "voxel count"), size.z,
                               "", "voxel count");
  }
  /// Continuous index -> world mm.
  [[nodiscard]] glm::dvec3 index_to_world(const glm::dvec3& index) const noexcept {
    return origin + direction * (spacing * index);
  }
  /// World mm -> continuous index (exact inverse of `index_to_world` up to rounding).
  [[nodiscard]] glm::dvec3 world_to_index(const glm::dvec3& world) const noexcept {
    return (glm::inverse(direction) * (world - origin)) / spacing;
  }
  /// World extent of the axis-aligned index box from voxel centre 0 to centre size-1, in mm.
  [[nodiscard]] glm::dvec3 extent_mm() const noexcept {
    return spacing * (glm::dvec3(size) - glm::dvec3(1.0));
  }
  /// True when the continuous index lies within [0, size-1] on every axis.
  [[nodiscard]] bool contains_index(const glm::dvec3& i) const noexcept {
    return i.x >= 0 && i.y >= 0 && i.z >= 0 && i.x <= double(size.x) - 1 &&
           i.y <= double(size.y) - 1 && i.z <= double(size.z) - 1;
  }

  /// Throws `Error` naming `file` unless sizes are in [1, max_axis_voxels], the byte count of
  /// `type` fits `max_volume_bytes`, spacing lies in [min_spacing_mm, max_spacing_mm] (a
  /// spacing of 1e-320 would stall a ray march), origin is finite and within +-`max_origin_mm`, and the
  /// direction matrix is finite with unit columns and |det| > 1e-6.
  void validate(const std::string& file, VoxelType type) const {
    for (int a = 0; a < 3; ++a) {
      if (size[a] == 0) throw Error(file, "size of axis " + std::to_string(a) + " is zero");
      if (size[a] > max_axis_voxels)
        throw Error(file, "size " + std::to_string(size[a]) + " of axis " + std::to_string(a) +
                              " is absurd (limit " + std::to_string(max_axis_voxels) + ")");
      if (!std::isfinite(spacing[a]) || spacing[a] <= 0.0)
        throw Error(file, "spacing of axis " + std::to_string(a) + " is " +
                              detail::format_g(spacing[a]) + ", not a finite positive number");
      if (!(spacing[a] >= min_spacing_mm && spacing[a] <= max_spacing_mm))
        throw Error(file, "spacing of axis " + std::to_string(a) + " is " + detail::format_g(spacing[a]) +
                              " mm, outside the physical range 1e-6 to 1e6 mm");
      if (!std::isfinite(origin[a])) throw Error(file, "origin is not finite");
      if (std::abs(origin[a]) > max_origin_mm)
        throw Error(file, "origin " + detail::format_g(origin[a]) + " mm along axis " + std::to_string(a) +
                              " is outside the physical range -" + detail::format_g(max_origin_mm) + " to " +
                              detail::format_g(max_origin_mm) + " mm");
      for (int b = 0; b < 3; ++b)
        if (!std::isfinite(direction[a][b])) throw Error(file, "direction is not finite");
      if (std::abs(glm::length(direction[a]) - 1.0) > 1e-6)
        throw Error(file, "direction of axis " + std::to_string(a) + " is not a unit vector");
    }
    if (std::abs(glm::determinant(direction)) < 1e-6)
      throw Error(file, "direction matrix is singular");
    const std::uint64_t bytes =
        detail::checked_mul(voxel_count(), voxel_bytes(type), file, "volume byte count");
    if (bytes > max_volume_bytes)
      throw Error(file, "volume of " + std::to_string(bytes) + " bytes is absurd (limit " +
                            std::to_string(max_volume_bytes) + ")");
  }
};

/// Non-owning view of contiguous voxels (x fastest) with geometry and rescale.
/// `T` may be const-qualified. Cheap to copy; the caller keeps the voxels alive.
template <class T>
class VolumeView {
  using Voxel = std::remove_const_t<T>;
  static_assert(is_voxel_type_v<Voxel>, "endocast volumes hold uint8_t, int16_t, uint16_t or float");

public:
  using value_type = Voxel;

  VolumeView() = default;
  /// Views `data`, which must hold `geometry.voxel_count()` voxels.
  VolumeView(T* data, Geometry geometry, Rescale rescale = {})
      : data_(data), geometry_(std::move(geometry)), rescale_(rescale) {}
  /// A mutable view converts to a const one.
  template <class U, class = std::enable_if_t<std::is_same_v<const U, T>>>
  VolumeView(const VolumeView<U>& v)  // NOLINT(google-explicit-constructor)
      : data_(v.data()), geometry_(v.geometry()), rescale_(v.rescale()) {}

  [[nodiscard]] T* data() const noexcept { return data_; }
  [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] const Rescale& rescale() const noexcept { return rescale_; }
  [[nodiscard]] const glm::u64vec3& size() const noexcept { return geometry_.size; }
  [[nodiscard]] std::uint64_t voxel_count() const noexcept {
    return geometry_.size.x * geometry_.size.y * geometry_.size.z;
  }
  [[nodiscard]] static constexpr VoxelType type() noexcept { return voxel_type_of<Voxel>(); }

  /// Linear offset of voxel (x, y, z); no bounds check.
  [[nodiscard]] std::uint64_t offset(std::uint64_t x, std::uint64_t y, std::uint64_t z) const noexcept {
    return x + geometry_.size.x * (y + geometry_.size.y * z);
  }
  /// Voxel (x, y, z); no bounds check.
  [[nodiscard]] T& operator()(std::uint64_t x, std::uint64_t y, std::uint64_t z) const noexcept {
    return data_[offset(x, y, z)];
  }
  /// Voxel (x, y, z); throws `Error` when outside the volume.
  [[nodiscard]] T& at(std::uint64_t x, std::uint64_t y, std::uint64_t z) const {
    if (x >= geometry_.size.x || y >= geometry_.size.y || z >= geometry_.size.z)
      throw Error("", "voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                          std::to_string(z) + ") is outside the volume");
    return (*this)(x, y, z);
  }

private:
  T* data_ = nullptr;
  Geometry geometry_;
  Rescale rescale_;
};

/// Owning volume. Move-only; voxels are allocated once, uninitialised unless a fill is given.
template <class T>
class Volume {
  static_assert(is_voxel_type_v<T>, "endocast volumes hold uint8_t, int16_t, uint16_t or float");

public:
  using value_type = T;

  Volume() = default;
  /// Allocates `geometry.voxel_count()` voxels (uninitialised) after `geometry.validate()`.
  explicit Volume(Geometry geometry, Rescale rescale = {})
      : geometry_(std::move(geometry)), rescale_(rescale) {
    geometry_.validate("", voxel_type_of<T>());
    data_.reset(new T[static_cast<std::size_t>(geometry_.voxel_count())]);
  }
  /// Allocates and fills with `value`.
  Volume(Geometry geometry, T value, Rescale rescale = {}) : Volume(std::move(geometry), rescale) {
    std::fill(data_.get(), data_.get() + voxel_count(), value);
  }

  Volume(Volume&&) noexcept = default;
  Volume& operator=(Volume&&) noexcept = default;
  Volume(const Volume&) = delete;
  Volume& operator=(const Volume&) = delete;

  /// A deep copy (explicit, since volumes are large).
  [[nodiscard]] Volume clone() const {
    Volume v(geometry_, rescale_);
    std::memcpy(v.data(), data(), static_cast<std::size_t>(voxel_count() * sizeof(T)));
    return v;
  }

  [[nodiscard]] T* data() noexcept { return data_.get(); }
  [[nodiscard]] const T* data() const noexcept { return data_.get(); }
  [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] Geometry& geometry() noexcept { return geometry_; }
  [[nodiscard]] const Rescale& rescale() const noexcept { return rescale_; }
  [[nodiscard]] Rescale& rescale() noexcept { return rescale_; }
  [[nodiscard]] const glm::u64vec3& size() const noexcept { return geometry_.size; }
  [[nodiscard]] std::uint64_t voxel_count() const noexcept {
    return data_ ? geometry_.size.x * geometry_.size.y * geometry_.size.z : 0;
  }
  [[nodiscard]] static constexpr VoxelType type() noexcept { return voxel_type_of<T>(); }

  [[nodiscard]] VolumeView<T> view() noexcept { return {data(), geometry_, rescale_}; }
  [[nodiscard]] VolumeView<const T> view() const noexcept { return {data(), geometry_, rescale_}; }
  operator VolumeView<const T>() const noexcept { return view(); }  // NOLINT

  [[nodiscard]] T& operator()(std::uint64_t x, std::uint64_t y, std::uint64_t z) noexcept {
    return data_[x + geometry_.size.x * (y + geometry_.size.y * z)];
  }
  [[nodiscard]] const T& operator()(std::uint64_t x, std::uint64_t y, std::uint64_t z) const noexcept {
    return data_[x + geometry_.size.x * (y + geometry_.size.y * z)];
  }

private:
  std::unique_ptr<T[]> data_;
  Geometry geometry_;
  Rescale rescale_;
};

/// A read-only view of a volume or view; lets algorithms take either as `const V&`.
template <class T>
VolumeView<const T> const_view(const Volume<T>& v) noexcept {
  return v.view();
}
template <class T>
VolumeView<const std::remove_const_t<T>> const_view(const VolumeView<T>& v) noexcept {
  return v;
}

/// A volume of any of the four voxel types, as the readers return it.
using AnyVolume =
    std::variant<Volume<std::uint8_t>, Volume<std::int16_t>, Volume<std::uint16_t>, Volume<float>>;

/// Voxel type held by an `AnyVolume`.
inline VoxelType voxel_type(const AnyVolume& v) noexcept {
  return std::visit([](const auto& vol) { return vol.type(); }, v);
}
/// Geometry of an `AnyVolume`.
inline const Geometry& geometry(const AnyVolume& v) noexcept {
  return std::visit([](const auto& vol) -> const Geometry& { return vol.geometry(); }, v);
}
/// Rescale of an `AnyVolume`.
inline const Rescale& rescale(const AnyVolume& v) noexcept {
  return std::visit([](const auto& vol) -> const Rescale& { return vol.rescale(); }, v);
}

/// The volume in HU with the identity rescale, as other tools read a CT without a private
/// field: int16 HU when every voxel's HU is an integer within int16 (exact), else float HU
/// (float's rounding, below 2^-24 relative). A volume whose rescale is already the identity is
/// returned as it is. NaN voxels make the volume float.
inline AnyVolume hu_volume(AnyVolume&& any) {
  const Rescale r = rescale(any);
  if (r == Rescale{}) return std::move(any);
  return std::visit(
      [&](const auto& v) -> AnyVolume {
        bool integer = true;
        for (std::uint64_t i = 0; i < v.voxel_count() && integer; ++i) {
          const double hu = r.to_hu(double(v.data()[i]));
          integer = hu == std::floor(hu) && hu >= -32768.0 && hu <= 32767.0;
        }
        if (integer) {
          Volume<std::int16_t> out(v.geometry());
          for (std::uint64_t i = 0; i < v.voxel_count(); ++i) out.data()[i] = static_cast<std::int16_t>(r.to_hu(double(v.data()[i])));
          return out;
        }
        Volume<float> out(v.geometry());
        for (std::uint64_t i = 0; i < v.voxel_count(); ++i) out.data()[i] = static_cast<float>(r.to_hu(double(v.data()[i])));
        return out;
      },
      any);
}

/// The volume as voxel type T, same geometry and rescale: moved when it already is T, else
/// every stored value converted exactly. Throws `Error` naming `name` and the first voxel whose
/// value T cannot hold exactly (a fraction or an out-of-range value into an integer type; NaN
/// into an integer type). Anything into float, and uint8 into int16 or uint16, always fits.
template <class T>
Volume<T> volume_as(AnyVolume&& any, const std::string& name = "") {
  static_assert(is_voxel_type_v<T>, "endocast volumes hold uint8_t, int16_t, uint16_t or float");
  if (auto* same = std::get_if<Volume<T>>(&any)) return std::move(*same);
  return std::visit(
      [&](const auto& v) -> Volume<T> {
        Volume<T> out(v.geometry(), v.rescale());
        for (std::uint64_t i = 0; i < v.voxel_count(); ++i) {
          const double x = double(v.data()[i]);
          if constexpr (!std::is_floating_point_v<T>) {
            if (!(x >= double(std::numeric_limits<T>::lowest()) && x <= double(std::numeric_limits<T>::max())) ||
                x != std::floor(x))
              throw Error(name, "voxel " + std::to_string(i) + " holds " + detail::format_g(x) + ", which " +
                                    std::string(voxel_type_name(voxel_type_of<T>())) + " cannot hold");
          }
          out.data()[i] = static_cast<T>(x);
        }
        return out;
      },
      any);
}

}  // namespace endocast
