#pragma once
/// @file phantom.hpp
/// @brief The synthetic CT colonography phantom with exact ground truth (docs/phantom.md).
///
/// A colon-like tube with haustral folds, polyps, tagged fluid and tagged stool inside a body,
/// built deterministically from `PhantomParams` (the same parameters and seed give the same
/// bytes for any thread count). `Phantom` answers ground-truth queries in world millimetres:
/// the material at a point before blurring, the distance to the true mucosa, the polyp list,
/// the evaluation camera poses. `Phantom::generate()` renders the CT volume: the ideal
/// piecewise-constant image (interfaces antialiased by a linear coverage ramp one mean voxel
/// wide across the local distance, symmetric so that a planar interface keeps its position),
/// blurred by a Gaussian point spread function, plus seeded Gaussian noise, stored as
/// uint16 = HU + 1024 clamped to 0..4095.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../detail/parallel.hpp"
#include "../detail/random.hpp"
#include "../error.hpp"
#include "../volume.hpp"
#include "detail/colon_layout.hpp"

namespace endocast {

/// Materials of the unblurred phantom (Device: the rectal catheter's tube and balloon).
enum class Material : std::uint8_t { Air, Fluid, Stool, Tissue, Fat, Bone, Device };

/// Lower-case material name ("air", "fluid", ...).
constexpr const char* material_name(Material m) noexcept {
  switch (m) {
    case Material::Air: return "air";
    case Material::Fluid: return "fluid";
    case Material::Stool: return "stool";
    case Material::Tissue: return "tissue";
    case Material::Fat: return "fat";
    case Material::Bone: return "bone";
    case Material::Device: return "device";
  }
  return "?";
}

/// Everything that defines a phantom. Lengths in mm, intensities in HU.
struct PhantomParams {
  /// Tube: one colon-like tube through the volume (the single-frame presets). Colon: a whole
  /// colon from the rectum to the caecum laid out as in a body (the `colon` presets,
  /// docs/phantom.md); it ignores the radius range, `pool_dips`, `open_ends`, `posterior`'s
  /// dip and `vertebra`, and places its own catheter, valve, lungs and small-bowel gas.
  enum class Layout : std::uint8_t { Tube, Colon };
  Layout layout = Layout::Tube;
  glm::u64vec3 size{256, 256, 256};      ///< voxels (512 x 512 x 400 for benchmarks)
  glm::dvec3 spacing{0.7, 0.7, 1.0};     ///< mm
  std::uint64_t seed = 1;                ///< drives geometry and noise
  double psf_sigma_voxels = 0.7;         ///< Gaussian point spread function, in voxels (0: none)
  double noise_sigma_hu = 15.0;          ///< additive Gaussian noise (0: none)
  double air_hu = -1000.0;
  double fat_hu = -100.0;
  double tissue_hu = 40.0;
  double fluid_hu = 800.0;               ///< tagged fluid, +500..+1200 in practice
  double stool_hu = 600.0;               ///< tagged stool
  double bone_hu = 1100.0;
  glm::dvec3 gravity{0.0, 1.0, 0.0};     ///< unit, LPS; fluid pools towards it (+y posterior: supine; -y: prone)
  double fluid_depth_mm = 14.0;          ///< fluid depth at the lowest point of the lumen (0: dry)
  int polyp_count = 8;                   ///< 6..12 in the specification; at least 2 at the level
  int stool_count = 4;
  bool vertebra = true;                  ///< add a bone cylinder where it fits away from the colon
  double min_radius_mm = 10.0;           ///< lumen radius range
  double max_radius_mm = 25.0;
  // What makes a scan hard (docs/phantom.md, "Presets"); the defaults leave each out.
  double fluid_hu_spread = 0.0;          ///< half the 10-90 % range of the fluid's HU in a pool (smooth, uneven)
  glm::dvec3 posterior{0.0};             ///< towards the patient's back: the spine's side and the way the
                                         ///< colon dips; zero: along gravity (supine)
  int pool_dips = 1;                     ///< how often the centreline dips along `posterior` (1 or 2)
  bool open_ends = false;                ///< the colon runs out of the volume's z faces, its low points
                                         ///< on them (pools cut by the border)
  double coating_mm = 0.0;               ///< tagged coating on the folds above the level (0: none)
  double coating_hu = 700.0;
  int residue_count = 0;                 ///< bright residue blobs inside folds above the level
  double residue_hu = 700.0;
  double device_hu = 200.0;              ///< Colon layout: the rectal catheter's plastic
  double lung_hu = -850.0;               ///< Colon layout: the lung bases

  /// Throws `Error` for values outside their documented ranges.
  void validate() const;
};

/// A polyp of the ground truth.
struct Polyp {
  /// Flat: a sessile lesion at most 2.5 mm high (a semi-axis along the normal of 0.18 diameters).
  enum class Kind : std::uint8_t { Sessile, Pedunculated, Flat };
  enum class Location : std::uint8_t { Air, Fluid, Level };
  /// Where on the wall: plain wall, on a fold's crest, or just behind a fold (on its caecal
  /// side, hidden from a camera flying from the rectum).
  enum class Site : std::uint8_t { Wall, Fold, BehindFold };
  Kind kind = Kind::Sessile;
  Location location = Location::Air;
  Site site = Site::Wall;
  glm::dvec3 base{0.0};     ///< point on the wall under the polyp's centre (mm)
  glm::dvec3 normal{0.0};   ///< unit, from the wall into the lumen
  glm::dvec3 centre{0.0};   ///< centre of the ellipsoid (sessile) or of the head (pedunculated)
  glm::dvec3 axes{0.0};     ///< semi-axes: two across the wall, one along `normal` (mm)
  double diameter = 0.0;    ///< largest diameter across the wall (mm)
  double stalk_length = 0;  ///< pedunculated only: wall to head (mm)
  double stalk_radius = 0;  ///< pedunculated only
  double t = 0.0;           ///< centreline parameter at its base
};

/// Lower-case names as the ground truth writes them.
constexpr const char* polyp_kind_name(Polyp::Kind k) noexcept {
  return k == Polyp::Kind::Sessile ? "sessile" : k == Polyp::Kind::Pedunculated ? "pedunculated" : "flat";
}
constexpr const char* polyp_location_name(Polyp::Location l) noexcept {
  return l == Polyp::Location::Air ? "air" : l == Polyp::Location::Fluid ? "fluid" : "level";
}
constexpr const char* polyp_site_name(Polyp::Site s) noexcept {
  return s == Polyp::Site::Wall ? "wall" : s == Polyp::Site::Fold ? "fold" : "behind_fold";
}

/// A pool of tagged fluid: the lumen between two arc lengths of the centreline, below one
/// horizontal level.
struct FluidPool {
  double arc_begin = 0, arc_end = 0;  ///< mm along the centreline
  double level = 0;                   ///< height of the air-fluid plane (see `Phantom::height`), mm
  double depth = 0;                   ///< level above the pool's lowest wall point, mm
};

/// The ground truth that only the whole colon has (docs/phantom.md, "The whole colon"). Points
/// in world mm, arc lengths in mm from the anal verge along the true centreline.
struct ColonAnatomy {
  struct Segment {
    std::string name;  ///< rectum, sigmoid, descending, splenic_flexure, transverse, hepatic_flexure, ascending, caecum
    double arc_begin = 0, arc_end = 0;
  };
  /// Two loops whose lumens come within `gap` mm of each other (the wall between them thinner than a voxel or two).
  struct Contact {
    double arc_a = 0, arc_b = 0;  ///< where on each loop
    glm::dvec3 point{0.0};        ///< midway between the two lumens
    double gap = 0;               ///< lumen to lumen, mm
  };
  /// Where the lumen closes to a slit (`slit` mm across) between `closed_begin` and `closed_end`,
  /// narrowing from `arc_begin` and widening again up to `arc_end`.
  struct Collapse {
    double arc_begin = 0, closed_begin = 0, closed_end = 0, arc_end = 0;
    double slit = 0;
  };
  struct Catheter {
    glm::dvec3 shaft_begin{0.0}, shaft_end{0.0};  ///< the tube's axis, from outside the body to the balloon
    double shaft_radius = 0, lumen_radius = 0;    ///< outer, and the air inside
    glm::dvec3 balloon_centre{0.0};
    double balloon_radius = 0, balloon_wall = 0;  ///< air-filled
  };
  /// The ileocaecal valve: two tissue lips (as sessile ellipsoids) on the caecum's medial wall.
  struct Valve {
    glm::dvec3 centre{0.0}, normal{0.0};
    double arc = 0;
    std::vector<Polyp> lips;
  };
  /// Gas in the small bowel (an ellipsoid of air in the body, not connected to the colon).
  struct GasPocket {
    glm::dvec3 centre{0.0}, axes{0.0};  ///< axes along x, y, z
  };
  std::vector<Segment> segments;
  std::vector<Contact> contacts;
  Collapse collapse;
  Catheter catheter;
  Valve valve;
  std::vector<GasPocket> gas_pockets;
  std::vector<GasPocket> lungs;  ///< the two lung bases, cut by the volume's top
  [[nodiscard]] const Segment& segment_at(double arc) const {
    for (const Segment& s : segments)
      if (arc <= s.arc_end) return s;
    return segments.back();
  }
};

/// The named phantoms of docs/phantom.md: "paper" (the defaults), "clinical" (edges, fluid
/// spread, noise and pool depths as measured on real CT colonography), "low-tag" (fluid 350-600
/// HU), "thin-pools" (2-5 mm pools, two cut by the volume's border), "coated" (a tagged coating
/// on the folds and residue inside them), "anisotropic" (0.78 x 0.78 x 1.25 mm), "prone"
/// (clinical with gravity reversed: the same anatomy and polyps), and the whole colon, "colon"
/// (supine, clinical calibration, 512 x 512 x 480) and "colon-prone" (the same patient prone).
/// Throws `Error` naming the known presets for another name.
inline PhantomParams phantom_preset(const std::string& name) {
  PhantomParams p;
  if (name == "paper") return p;
  // the clinical figures (docs/phantom.md): 10-90 % edge of about 2.7 voxels, fluid spread,
  // air noise about 34 HU, pools a few millimetres deep
  p.spacing = {0.75, 0.75, 1.0};
  p.psf_sigma_voxels = 1.0;
  p.noise_sigma_hu = 34.0;
  p.fluid_hu = 800.0;
  p.fluid_hu_spread = 300.0;
  p.fluid_depth_mm = 7.0;
  // what each preset changes of the clinical phantom
  using Change = void (*)(PhantomParams&);
  static const Change whole_colon = [](PhantomParams& q) {
    q.layout = PhantomParams::Layout::Colon;
    q.size = {512, 512, 480};
    q.polyp_count = 14, q.stool_count = 6;
    q.posterior = {0.0, 1.0, 0.0};  // polyps and stool placed as for the supine patient
  };
  static const std::pair<const char*, Change> variants[] = {
      {"clinical", [](PhantomParams&) {}},
      {"low-tag", [](PhantomParams& q) { q.fluid_hu = 475.0, q.fluid_hu_spread = 110.0; }},
      {"thin-pools", [](PhantomParams& q) { q.fluid_depth_mm = 3.5, q.pool_dips = 2, q.open_ends = true; }},
      {"coated", [](PhantomParams& q) { q.coating_mm = 0.75, q.residue_count = 4; }},
      {"anisotropic", [](PhantomParams& q) {
         q.spacing = {0.78, 0.78, 1.25};
         q.size = {256, 256, 208};
       }},
      {"prone", [](PhantomParams& q) {
         q.gravity = {0.0, -1.0, 0.0};  // anterior: the patient lies on the belly
         q.posterior = {0.0, 1.0, 0.0};
       }},
      {"colon", whole_colon},
      {"colon-prone", [](PhantomParams& q) {
         whole_colon(q);
         q.gravity = {0.0, -1.0, 0.0};
       }},
  };
  std::string known = "paper";
  for (const auto& [variant, change] : variants) {
    if (name == variant) {
      change(p);
      return p;
    }
    known += std::string(", ") + variant;
  }
  throw Error("phantom", "unknown preset '" + name + "' (known: " + known + ")");
}

/// The single-frame preset names (256^3 or so), in the order the reports list them.
inline const std::vector<std::string>& phantom_preset_names() {
  static const std::vector<std::string> names{"paper", "clinical", "low-tag", "thin-pools", "coated", "anisotropic", "prone"};
  return names;
}

/// The whole-colon preset names (512 x 512 x 480).
inline const std::vector<std::string>& whole_colon_preset_names() {
  static const std::vector<std::string> names{"colon", "colon-prone"};
  return names;
}

/// A blob of tagged stool lying on the wall.
struct Stool {
  glm::dvec3 centre{0.0};
  double radius = 0.0;
  bool in_fluid = false;
};

/// A haustral fold: a ring-shaped ridge across the lumen at centreline parameter t.
struct Fold {
  double t = 0.0;
  double height = 0.0;     ///< mm
  double thickness = 0.0;  ///< full width at half height, mm
};

/// An evaluation camera pose.
struct CameraPose {
  std::string name;            ///< e.g. "air_0", "fluid_pool", "grazing", "polyp_level_3"
  glm::dvec3 position{0.0};    ///< world mm, inside the lumen
  glm::dvec3 direction{0.0};   ///< unit view direction
  glm::dvec3 up{0.0};          ///< unit, orthogonal to direction
};

namespace detail {

inline double smooth_max(double a, double b, double k) noexcept {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::max(a, b) + h * h * k * 0.25;
}

/// Approximate signed distance of an ellipsoid with semi-axes r in its own frame (exact on
/// spheres; used with a foot-point projection wherever an exact distance matters).
inline double ellipsoid_sdf(const glm::dvec3& q, const glm::dvec3& r) noexcept {
  const double k0 = glm::length(q / r);
  const double k1 = glm::length(q / (r * r));
  if (k1 == 0.0) return -std::min(r.x, std::min(r.y, r.z));
  return k0 * (k0 - 1.0) / k1;
}

inline double capsule_sdf(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                          double radius) noexcept {
  const glm::dvec3 pa = p - a, ba = b - a;
  const double h = std::clamp(glm::dot(pa, ba) / glm::dot(ba, ba), 0.0, 1.0);
  return glm::length(pa - ba * h) - radius;
}

/// A sum of sinusoids a*sin(2*pi*f*t + phase).
struct Sinusoid {
  double amplitude = 0, frequency = 0, phase = 0;
};

}  // namespace detail

namespace detail {

// The phantom in its model frame: world = index * spacing, origin 0, identity direction (a
// right-handed frame in which the default anatomy has its back at -y). `Phantom` states it in
// LPS by mirroring y; every query here takes and returns model coordinates.
class PhantomModel {
public:
  explicit PhantomModel(PhantomParams params);

  [[nodiscard]] const PhantomParams& params() const noexcept { return params_; }
  [[nodiscard]] Geometry model_geometry() const {
    Geometry g;
    g.size = params_.size;
    g.spacing = params_.spacing;
    return g;
  }
  static constexpr Rescale rescale() noexcept { return {1.0, -1024.0}; }

  using Progress = std::function<void(double)>;
  [[nodiscard]] Volume<std::uint16_t> generate(unsigned threads = 0, const Progress& progress = {}) const;
  [[nodiscard]] Volume<float> ideal_image(unsigned threads = 0, const Progress& progress = {}) const;

  /// Material at a world point before blurring.
  [[nodiscard]] Material material(const glm::dvec3& p) const noexcept;
  /// Implicit function of the mucosa: negative in the lumen, zero on the true wall surface,
  /// about the distance in mm near it (exactly so on straight, fold-free parts).
  [[nodiscard]] double lumen_function(const glm::dvec3& p) const noexcept;
  /// The point of the true mucosa closest to p (foot-point iteration on `lumen_function`;
  /// |lumen_function(result)| < 1e-6 mm, and p - result is normal to the surface there).
  [[nodiscard]] glm::dvec3 closest_mucosa_point(const glm::dvec3& p) const noexcept;
  /// Distance in mm from p to the true mucosa, negative inside the lumen. Accurate to
  /// 1e-4 mm within 10 mm of the wall; farther away it is the distance to the nearest foot
  /// point the iteration finds.
  [[nodiscard]] double signed_distance_to_mucosa(const glm::dvec3& p) const noexcept;
  [[nodiscard]] double distance_to_mucosa(const glm::dvec3& p) const noexcept {
    return std::abs(signed_distance_to_mucosa(p));
  }
  /// Height of p against gravity, in mm (the fluid lies where height < fluid_level()).
  [[nodiscard]] double height(const glm::dvec3& p) const noexcept { return -glm::dot(p, gravity_); }
  /// Height of the air-fluid interface plane, in mm (the whole colon: the deepest pool's).
  [[nodiscard]] double fluid_level() const noexcept { return level_; }
  /// Height of the air-fluid plane of the pool at centreline parameter t (-1e30: none there).
  [[nodiscard]] double level_at_t(double t) const noexcept;
  [[nodiscard]] const std::vector<FluidPool>& pools() const noexcept { return pools_; }
  /// The whole colon's own ground truth, model frame (empty for the tube layout).
  [[nodiscard]] const ColonAnatomy& anatomy() const noexcept { return anatomy_; }
  [[nodiscard]] bool whole_colon() const noexcept { return params_.layout == PhantomParams::Layout::Colon; }
  /// Arc length from the centreline's start at parameter t, mm.
  [[nodiscard]] double arc_at(double t) const noexcept { return arc_at_t(t); }
  /// Centreline parameter at arc length s, mm.
  [[nodiscard]] double t_at(double s) const noexcept { return t_at_arc(s); }
  [[nodiscard]] const glm::dvec3& gravity() const noexcept { return gravity_; }
  /// Tagged fluid intensity at a point of a pool, HU (fluid_hu plus the smooth spread).
  [[nodiscard]] double fluid_hu_at(const glm::dvec3& p) const noexcept;
  /// True where the lumen's tagged coating lies (within coating_mm of a fold's mucosa, above the level).
  [[nodiscard]] bool in_coating(const glm::dvec3& p, double lumen, double t) const noexcept;
  /// Residue blobs inside the folds (centre, radius mm).
  [[nodiscard]] const std::vector<Stool>& residues() const noexcept { return residues_; }

  /// Centreline point, tangent (unit) and lumen radius at parameter t in [0, 1].
  [[nodiscard]] glm::dvec3 centreline(double t) const noexcept;
  [[nodiscard]] glm::dvec3 tangent(double t) const noexcept { return glm::normalize(curve_d1(t)); }
  [[nodiscard]] double radius(double t) const noexcept;
  /// The centreline sampled every ~2 mm, world mm.
  [[nodiscard]] std::vector<glm::dvec3> centreline_polyline() const;
  /// Arc length of the centreline, mm.
  [[nodiscard]] double centreline_length() const noexcept { return arc_.back(); }

  [[nodiscard]] const std::vector<Polyp>& polyps() const noexcept { return polyps_; }
  [[nodiscard]] const std::vector<Stool>& stools() const noexcept { return stools_; }
  [[nodiscard]] const std::vector<Fold>& folds() const noexcept { return folds_; }
  [[nodiscard]] const std::vector<CameraPose>& poses() const noexcept { return poses_; }
  [[nodiscard]] double wall_thickness() const noexcept { return wall_; }
  [[nodiscard]] bool has_vertebra() const noexcept { return vertebra_radius_ > 0; }
  [[nodiscard]] const glm::dvec3& vertebra_centre() const noexcept { return vertebra_centre_; }
  [[nodiscard]] double vertebra_radius() const noexcept { return vertebra_radius_; }
  [[nodiscard]] const glm::dvec3& extent() const noexcept { return extent_; }

  /// Closest centreline parameter to p, refined by Newton from `t0`.
  [[nodiscard]] double closest_t(const glm::dvec3& p, double t0) const noexcept;
  /// Closest centreline parameter to p by a coarse search and Newton.
  [[nodiscard]] double closest_t(const glm::dvec3& p) const noexcept;

private:
  struct Eval {  // lumen function pieces at a point
    double lumen;   // F: < 0 in the lumen
    double outer;   // < 0 inside the outer wall surface (tube without folds, plus wall)
    double t;       // the centreline parameter of the piece that gives `lumen`
  };
  // Where loops of the centreline pass near a point: one Newton start per local minimum of the
  // distance to the curve (the tube has one); the lumen is the union of the pieces' tubes.
  struct Pieces {
    std::array<double, 8> t{};
    int n = 0;
    bool within_reach = true;  // false: no curve sample within reach, t is the nearest point's
  };
  [[nodiscard]] Pieces pieces_near(const glm::dvec3& p, double reach) const noexcept;
  [[nodiscard]] Pieces pieces_near(const glm::dvec3& p) const noexcept { return pieces_near(p, block_reach_); }
  // Newton refines every piece's t in place; the lumen function of the union at p.
  [[nodiscard]] Eval evaluate(const glm::dvec3& p, Pieces& pieces, const std::vector<int>* polyps) const noexcept;
  [[nodiscard]] double tube_function(const glm::dvec3& p, double t) const noexcept;
  // lumen and outer-wall functions of one piece at its closest parameter t
  void piece_functions(const glm::dvec3& p, double t, double& lumen, double& outer) const noexcept;
  [[nodiscard]] double collapse_ramp(double t) const noexcept;
  [[nodiscard]] glm::dvec3 curve(double t) const noexcept;
  [[nodiscard]] glm::dvec3 curve_d1(double t) const noexcept;
  [[nodiscard]] glm::dvec3 curve_d2(double t) const noexcept;
  [[nodiscard]] double radius_d1(double t) const noexcept;
  [[nodiscard]] double fold_bump(double t) const noexcept;
  [[nodiscard]] double polyp_function(const Polyp& polyp, const glm::dvec3& p) const noexcept;
  [[nodiscard]] double t_at_arc(double s) const noexcept;
  [[nodiscard]] double arc_at_t(double t) const noexcept;
  [[nodiscard]] glm::dvec3 radial_frame_e1(double t) const noexcept { return radial_frame_e1(t, gravity_); }
  [[nodiscard]] glm::dvec3 radial_frame_e1(double t, const glm::dvec3& down) const noexcept;
  [[nodiscard]] Polyp::Location classify_polyp(const Polyp& polyp, const glm::dvec3& gravity,
                                               const std::vector<FluidPool>& pools, double level) const;
  [[nodiscard]] double pool_level(const std::vector<FluidPool>& pools, double level, double t) const noexcept;
  // central differences of `evaluate`'s lumen function (with `polyps` as it takes them), step h mm
  [[nodiscard]] glm::dvec3 lumen_gradient(const glm::dvec3& p, Pieces pieces, const std::vector<int>* polyps = nullptr,
                                          double h = 1e-4) const noexcept;
  [[nodiscard]] bool shape_polyp(Polyp& p, const glm::dvec3& u, double stalk, detail::Random& rng) const;
  void build_geometry();
  void build_arc_table();
  void place_fluid_waves();
  void build_colon_geometry(detail::Random& rng);
  void solve_contacts();
  [[nodiscard]] std::vector<FluidPool> find_pools(const glm::dvec3& gravity) const;
  void place_folds(detail::Random& rng);
  void place_colon_polyps(detail::Random& rng);
  void place_colon_extras();
  [[nodiscard]] double colon_clearance(const glm::dvec3& p) const noexcept;
  [[nodiscard]] double device_value(const glm::dvec3& p, double value) const noexcept;
  [[nodiscard]] double beyond_value(const glm::dvec3& p) const noexcept;
  void place_polyps(detail::Random& rng);
  void place_stools(detail::Random& rng);
  void place_residues();
  [[nodiscard]] bool inside_volume(const glm::dvec3& p, double margin_mm) const noexcept;
  void make_poses();

  PhantomParams params_;
  glm::dvec3 extent_{0.0};
  glm::dvec3 gravity_{0.0, -1.0, 0.0};
  // polyps and stool are placed as for this gravity (the supine twin's, for the prone presets),
  // so that the anatomy does not move with the patient
  glm::dvec3 placement_gravity_{0.0, -1.0, 0.0};
  double placement_level_ = 0.0;
  std::vector<FluidPool> placement_pools_;
  detail::ColonLayout colon_;
  std::array<double, 4> collapse_t_{2.0, 2.0, 2.0, 2.0};  // ramp start, closed, closed end, ramp end
  double slit_ = 1.0;
  std::vector<FluidPool> pools_;
  ColonAnatomy anatomy_;
  std::array<std::vector<detail::Sinusoid>, 3> waves_;  // per axis
  glm::dvec3 line_start_{0.0}, line_end_{0.0};           // linear part of the centreline
  double radius_mean_ = 15, radius_amp_ = 3, radius_freq_ = 1, radius_phase_ = 0;
  double wall_ = 3.0, fat_ = 6.0;
  double level_ = 0.0;
  double block_reach_ = 0.0;  // farther than this from the centreline nothing but body/bone
  std::vector<double> arc_;   // arc length at t = i / (arc_.size() - 1)
  std::vector<glm::dvec3> coarse_;  // curve samples for the coarse closest-point search
  std::vector<Fold> folds_;
  std::vector<double> fold_sigma_t_;
  std::vector<Polyp> polyps_;
  std::vector<Stool> stools_;
  std::vector<Stool> residues_;
  struct Wave { glm::dvec3 k; double phase; };
  std::vector<Wave> fluid_waves_;       // the fluid's smooth spread
  double t_in_lo_ = 0.0, t_in_hi_ = 1.0;  // centreline parameters inside the volume
  std::vector<CameraPose> poses_;
  glm::dvec3 body_centre_{0.0}, body_axes_{0.0};
  glm::dvec3 vertebra_centre_{0.0};
  double vertebra_radius_ = 0.0;
};

}  // namespace detail

/// The phantom: geometry built from the parameters, queries, and the CT volume.
///
/// Frame: world is LPS millimetres (x towards the patient's left, y posterior, z superior), as
/// DICOM, ITK and Slicer use. The volume's index y axis runs anterior (`geometry()` has
/// direction diag(1, -1, 1) and its origin at the posterior face), so `PhantomParams` gravity
/// +y (posterior) is a supine patient and -y a prone one. Every point, direction and pose here
/// is in that world frame.
class Phantom {
public:
  explicit Phantom(PhantomParams params);

  /// The parameters as given (world frame).
  [[nodiscard]] const PhantomParams& params() const noexcept { return params_; }
  /// Geometry of the generated volume: LPS, spacing from the parameters, direction
  /// diag(1, -1, 1), origin (0, extent y, 0), so world = (i sx, (ny - 1 - j) sy, k sz). The
  /// patient position is the one whose gravity (`gravity_lps`) the phantom's is, so a file
  /// written from it carries its gravity; none for a gravity between the four positions.
  [[nodiscard]] Geometry geometry() const {
    Geometry g = model_.model_geometry();
    g.direction[1] = glm::dvec3(0.0, -1.0, 0.0);
    g.origin = glm::dvec3(0.0, model_.extent().y, 0.0);
    g.space = "left-posterior-superior";
    for (const PatientPosition p : {PatientPosition::Supine, PatientPosition::Prone, PatientPosition::LeftDecubitus,
                                    PatientPosition::RightDecubitus})
      if (glm::length(gravity() - gravity_lps(p)) < 1e-9) g.patient_position = p;
    return g;
  }
  /// The stored-value to HU mapping of generated volumes (HU = stored - 1024).
  static constexpr Rescale rescale() noexcept { return {1.0, -1024.0}; }

  /// Called with the fraction done (0 to 1, never decreasing), from any of the worker threads but
  /// never from two at once; must not throw.
  using Progress = std::function<void(double)>;
  /// Renders the CT volume on `threads` threads (0: all cores); the bytes do not depend on it.
  /// `progress`, when given, hears the fraction done as the work goes.
  [[nodiscard]] Volume<std::uint16_t> generate(unsigned threads = 0, const Progress& progress = {}) const {
    return with_geometry(model_.generate(threads, progress));
  }
  /// The ideal image before blur and noise, in HU, as float.
  [[nodiscard]] Volume<float> ideal_image(unsigned threads = 0) const { return with_geometry(model_.ideal_image(threads)); }

  /// Material at a world point before blurring.
  [[nodiscard]] Material material(const glm::dvec3& p) const noexcept { return model_.material(mirror(p)); }
  /// Implicit function of the mucosa: negative in the lumen, zero on the true wall surface,
  /// about the distance in mm near it (exactly so on straight, fold-free parts).
  [[nodiscard]] double lumen_function(const glm::dvec3& p) const noexcept { return model_.lumen_function(mirror(p)); }
  /// The unit normal of `lumen_function` at p (world frame), pointing out of the lumen into the
  /// wall: its gradient by central differences of 1e-4 mm (relative error about 1e-8 where the
  /// surface is smooth), normalised; the zero vector where the gradient vanishes.
  [[nodiscard]] glm::dvec3 mucosa_normal(const glm::dvec3& p) const noexcept {
    constexpr double h = 1e-4;
    glm::dvec3 g(0.0);
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 d = glm::dvec3(a == 0, a == 1, a == 2) * h;
      g[a] = lumen_function(p + d) - lumen_function(p - d);
    }
    const double length = glm::length(g);
    return length > 0 ? g / length : glm::dvec3(0.0);
  }
  /// The point of the true mucosa closest to p (foot-point iteration on `lumen_function`;
  /// |lumen_function(result)| < 1e-6 mm, and p - result is normal to the surface there).
  [[nodiscard]] glm::dvec3 closest_mucosa_point(const glm::dvec3& p) const noexcept {
    return mirror(model_.closest_mucosa_point(mirror(p)));
  }
  /// Distance in mm from p to the true mucosa, negative inside the lumen. Accurate to
  /// 1e-4 mm within 10 mm of the wall; farther away it is the distance to the nearest foot
  /// point the iteration finds.
  [[nodiscard]] double signed_distance_to_mucosa(const glm::dvec3& p) const noexcept {
    return model_.signed_distance_to_mucosa(mirror(p));
  }
  [[nodiscard]] double distance_to_mucosa(const glm::dvec3& p) const noexcept {
    return std::abs(signed_distance_to_mucosa(p));
  }
  /// Height of p against gravity, in mm (the fluid lies where height < fluid_level()).
  [[nodiscard]] double height(const glm::dvec3& p) const noexcept { return -glm::dot(p, gravity()); }
  /// Height of the air-fluid interface plane, in mm (the model's, moved by the mirror; the whole
  /// colon: the deepest pool's, see `pools()`).
  [[nodiscard]] double fluid_level() const noexcept { return model_.fluid_level() - model_.extent().y * gravity().y; }
  /// Height of the air-fluid plane of the pool at centreline parameter t, mm (-1e30 where no pool
  /// lies; the tube layout has one level everywhere).
  [[nodiscard]] double fluid_level_at(double t) const noexcept {
    return model_.level_at_t(t) - model_.extent().y * gravity().y;
  }
  /// The pools of tagged fluid, their levels in this frame (one for the tube layout when it has fluid).
  [[nodiscard]] const std::vector<FluidPool>& pools() const noexcept { return pools_; }
  /// True for the whole-colon layout, whose own ground truth `anatomy()` holds.
  [[nodiscard]] bool whole_colon() const noexcept { return model_.whole_colon(); }
  /// Segments, touching loops, the collapsed segment, the catheter, the valve, small-bowel gas
  /// and the lung bases of the whole colon, world frame (empty for the tube layout).
  [[nodiscard]] const ColonAnatomy& anatomy() const noexcept { return anatomy_; }
  /// Arc length along the true centreline at parameter t, mm; and its inverse.
  [[nodiscard]] double arc_at(double t) const noexcept { return model_.arc_at(t); }
  [[nodiscard]] double t_at(double arc) const noexcept { return model_.t_at(arc); }
  /// Unit gravity, world (LPS).
  [[nodiscard]] glm::dvec3 gravity() const noexcept { return mirror_direction(model_.gravity()); }
  /// Tagged fluid intensity at a point of a pool, HU (fluid_hu plus the smooth spread).
  [[nodiscard]] double fluid_hu_at(const glm::dvec3& p) const noexcept { return model_.fluid_hu_at(mirror(p)); }
  /// True where the lumen's tagged coating lies (within coating_mm of a fold's mucosa, above the level).
  [[nodiscard]] bool in_coating(const glm::dvec3& p, double lumen, double t) const noexcept {
    return model_.in_coating(mirror(p), lumen, t);
  }
  /// Residue blobs inside the folds (centre, radius mm).
  [[nodiscard]] const std::vector<Stool>& residues() const noexcept { return residues_; }

  /// Centreline point, tangent (unit) and lumen radius at parameter t in [0, 1].
  [[nodiscard]] glm::dvec3 centreline(double t) const noexcept { return mirror(model_.centreline(t)); }
  [[nodiscard]] glm::dvec3 tangent(double t) const noexcept { return mirror_direction(model_.tangent(t)); }
  [[nodiscard]] double radius(double t) const noexcept { return model_.radius(t); }
  /// The centreline sampled every ~2 mm, world mm.
  [[nodiscard]] std::vector<glm::dvec3> centreline_polyline() const {
    std::vector<glm::dvec3> line = model_.centreline_polyline();
    for (auto& p : line) p = mirror(p);
    return line;
  }
  /// Arc length of the centreline, mm.
  [[nodiscard]] double centreline_length() const noexcept { return model_.centreline_length(); }

  [[nodiscard]] const std::vector<Polyp>& polyps() const noexcept { return polyps_; }
  [[nodiscard]] const std::vector<Stool>& stools() const noexcept { return stools_; }
  [[nodiscard]] const std::vector<Fold>& folds() const noexcept { return model_.folds(); }
  [[nodiscard]] const std::vector<CameraPose>& poses() const noexcept { return poses_; }
  [[nodiscard]] double wall_thickness() const noexcept { return model_.wall_thickness(); }
  [[nodiscard]] bool has_vertebra() const noexcept { return model_.has_vertebra(); }

  /// The ground truth as JSON (parameters, seed, centreline, gravity, level, polyps, stool,
  /// folds, poses), world frame.
  [[nodiscard]] std::string ground_truth_json() const;
  /// Writes `ground_truth_json()` to a file (temporary name, then renamed).
  void write_ground_truth_json(const std::filesystem::path& path) const;

  /// Closest centreline parameter to p, refined by Newton from `t0`.
  [[nodiscard]] double closest_t(const glm::dvec3& p, double t0) const noexcept { return model_.closest_t(mirror(p), t0); }
  /// Closest centreline parameter to p by a coarse search and Newton.
  [[nodiscard]] double closest_t(const glm::dvec3& p) const noexcept { return model_.closest_t(mirror(p)); }

private:
  static PhantomParams to_model(PhantomParams p) {
    p.gravity.y = -p.gravity.y;
    p.posterior.y = -p.posterior.y;
    return p;
  }
  // world <-> model: y mirrored about the volume's mid-plane (its own inverse)
  [[nodiscard]] glm::dvec3 mirror(const glm::dvec3& p) const noexcept { return {p.x, model_.extent().y - p.y, p.z}; }
  [[nodiscard]] static glm::dvec3 mirror_direction(const glm::dvec3& d) noexcept { return {d.x, -d.y, d.z}; }
  template <class T>
  [[nodiscard]] Volume<T> with_geometry(Volume<T> v) const {
    v.geometry() = geometry();
    return v;
  }

  PhantomParams params_;
  detail::PhantomModel model_;
  std::vector<Polyp> polyps_;
  std::vector<Stool> stools_, residues_;
  std::vector<CameraPose> poses_;
  std::vector<FluidPool> pools_;
  ColonAnatomy anatomy_;
};

}  // namespace endocast

#include "detail/phantom_impl.hpp"
