// endocast report cleansing: the cleansing ray program against the plain iso-surface and the
// paper's classifier on every evaluation pose of every phantom preset, both lenses, measured
// against the phantom's ground truth.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/cleanse/cleansed_frame.hpp>
#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/parallel.hpp>
#include <endocast/io/png.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/simple_shading.hpp>

#include "procedural_textures.hpp"
#include "report.hpp"

namespace endocast::cli {

namespace {

struct Summary {
  double median = 0, p95 = 0, max = 0;
  std::size_t count = 0;
};

Summary summarise(std::vector<double> v) {
  Summary s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
  s.max = v.back();
  return s;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

// What one configuration (preset, lens, method) measured over the poses.
struct Stats {
  std::vector<double> air, fluid, level;  // surface errors, mm
  std::vector<double> junction_normal;    // degrees, closest mucosa point within 2 mm of the fluid line
  std::size_t level_pixels = 0, false_surfaces = 0, residual_level = 0, wall_in_fluid = 0;
  std::size_t reconstructed = 0, false_cleansing = 0, left_volume = 0, wall_in_fluid_ct = 0, wall_in_fluid_truth = 0;
  std::map<std::size_t, std::size_t> polyp_pixels, polyp_marked;
  std::size_t head_pixels = 0, head_marked = 0, wall_pixels = 0, wall_marked = 0;
  // issue 24: rays through the fluid level that meet tissue inside the volume, and those of them
  // that show no surface, leave the volume or show one more than 2 mm beyond that wall
  std::size_t wall_reachable = 0, wall_missed = 0, wall_invisible = 0;  // invisible: missed, and the CT does not show it
  std::size_t wall_missed_grazing = 0;  // missed, the ray running within 1 mm of the wall to a surface farther along it
  std::vector<double> rough;  // degrees, normal error of the reconstructed wall more than 2 mm below the level
  std::vector<double> air_normal;  // degrees, normal error of the wall in air more than 5 mm above the level
  // the same three normal errors against the wall the scan can show (WallAsScanned)
  std::vector<double> junction_scanned, rough_scanned, air_scanned;
  // per junction pixel: its surface's height over the level (mm) and its normal error against
  // the wall as the scan shows it (degrees)
  std::vector<std::pair<double, double>> junction_by_height;
  // the same for the surface error (mm) of every pixel whose mucosa lies within 2 mm of the fluid
  // line, and that error signed (positive: the surface lies in the lumen, in front of the wall)
  std::vector<std::pair<double, double>> level_error_by_height, level_signed_by_height;
  // the signed error of those of them on walls facing up (Result::facing_up)
  std::vector<std::pair<double, double>> level_signed_facing_up_by_height;
  void merge(const Stats& o) {
    level_signed_facing_up_by_height.insert(level_signed_facing_up_by_height.end(), o.level_signed_facing_up_by_height.begin(),
                                            o.level_signed_facing_up_by_height.end());
    junction_by_height.insert(junction_by_height.end(), o.junction_by_height.begin(), o.junction_by_height.end());
    level_error_by_height.insert(level_error_by_height.end(), o.level_error_by_height.begin(), o.level_error_by_height.end());
    level_signed_by_height.insert(level_signed_by_height.end(), o.level_signed_by_height.begin(), o.level_signed_by_height.end());
    for (auto [to, from] : {std::pair{&junction_scanned, &o.junction_scanned}, std::pair{&rough_scanned, &o.rough_scanned},
                            std::pair{&air_scanned, &o.air_scanned}})
      to->insert(to->end(), from->begin(), from->end());
    air_normal.insert(air_normal.end(), o.air_normal.begin(), o.air_normal.end());
    wall_reachable += o.wall_reachable, wall_missed += o.wall_missed, wall_invisible += o.wall_invisible;
    wall_missed_grazing += o.wall_missed_grazing;
    rough.insert(rough.end(), o.rough.begin(), o.rough.end());
    air.insert(air.end(), o.air.begin(), o.air.end());
    fluid.insert(fluid.end(), o.fluid.begin(), o.fluid.end());
    level.insert(level.end(), o.level.begin(), o.level.end());
    junction_normal.insert(junction_normal.end(), o.junction_normal.begin(), o.junction_normal.end());
    level_pixels += o.level_pixels, false_surfaces += o.false_surfaces, residual_level += o.residual_level;
    wall_in_fluid_ct += o.wall_in_fluid_ct, wall_in_fluid_truth += o.wall_in_fluid_truth;
    wall_in_fluid += o.wall_in_fluid, reconstructed += o.reconstructed, false_cleansing += o.false_cleansing;
    left_volume += o.left_volume;
    for (const auto& [k, v] : o.polyp_pixels) polyp_pixels[k] += v;
    for (const auto& [k, v] : o.polyp_marked) polyp_marked[k] += v;
    head_pixels += o.head_pixels, head_marked += o.head_marked, wall_pixels += o.wall_pixels, wall_marked += o.wall_marked;
  }
};

double share(std::size_t a, std::size_t b) { return b ? double(a) / double(b) : 0.0; }

// The viewer's polyp enhancement at its default settings: the k1-k2 lookup, sampled bilinearly
// as the GPU samples it; a pixel is marked at weight 0.5 or more.
class PolypMark {
public:
  PolypMark() {
    k_ = viewer::PolypLookupDefaults::curvature_per_mm;
    lookup_ = viewer::polyp_lookup(n_, 4 * k_, k_, viewer::PolypLookupDefaults::roundness);
  }
  [[nodiscard]] bool operator()(float k1, float k2) const {
    const float range = 4 * k_;
    const float x = std::clamp(k1 / (2 * range) + 0.5f, 0.0f, 1.0f) * float(n_) - 0.5f;
    const float y = std::clamp(k2 / (2 * range) + 0.5f, 0.0f, 1.0f) * float(n_) - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - float(x0), fy = y - float(y0);
    auto at = [&](int i, int j) {
      return float(lookup_[std::size_t(std::clamp(j, 0, n_ - 1) * n_ + std::clamp(i, 0, n_ - 1))]) / 255.0f;
    };
    const float w = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
    return w >= 0.5f;
  }

private:
  int n_ = 64;
  float k_ = 0.1f;
  std::vector<std::uint8_t> lookup_;
};

bool tagged_in_lumen(const Phantom& ph, const glm::dvec3& x) {
  const Material m = ph.material(x);
  return m == Material::Fluid || (m == Material::Stool && ph.lumen_function(x) < 0);
}

// The wall as the scan can show it: the same phantom with its tagged material (fluid, stool,
// coating) as air and no noise, blurred by the same point spread function. Its gradient is the
// normal that a perfect cleansing of this CT would give: the sharp mucosa's normal less what the
// blur takes away (a fold's crest, a polyp's neck), the reference that tells the method's error
// from the scan's resolution.
class WallAsScanned {
public:
  WallAsScanned(const WallAsScanned&) = delete;  // field_ samples ct_, this object's own
  WallAsScanned& operator=(const WallAsScanned&) = delete;
  WallAsScanned(const Phantom& ph, const std::string& preset, unsigned threads)
      : ct_(wall_only(preset).generate(threads)), field_(ct_, threads) {
    if (!same_geometry(ph)) throw Error("report cleansing", "the phantom without tagging has another geometry than " + preset);
  }
  // unit normal into the lumen at a world point; the zero vector where the field is flat
  [[nodiscard]] glm::dvec3 normal(const glm::dvec3& x) const {
    constexpr double h = 0.25;  // mm: the field is smooth (noise-free, blurred by 0.7 voxels or more)
    glm::dvec3 g(0.0);
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 d = glm::dvec3(a == 0, a == 1, a == 2) * h;
      g[a] = double(field_.hu(x + d)) - double(field_.hu(x - d));
    }
    const double l = glm::length(g);
    return l > 0 ? -g / l : glm::dvec3(0.0);
  }
  // the same geometry as the scan measured (the seed draws the geometry before the noise)
  [[nodiscard]] bool same_geometry(const Phantom& ph) const {
    const Phantom alone(wall_only_params_);
    if (alone.polyps().size() != ph.polyps().size()) return false;
    for (std::size_t k = 0; k < ph.polyps().size(); ++k)
      if (glm::length(alone.polyps()[k].centre - ph.polyps()[k].centre) > 1e-9) return false;
    return alone.fluid_level() == ph.fluid_level();
  }

private:
  Phantom wall_only(const std::string& preset) {
    PhantomParams q = phantom_preset(preset);
    q.fluid_hu = q.stool_hu = q.coating_hu = q.air_hu;
    q.fluid_hu_spread = 0, q.noise_sigma_hu = 0;
    wall_only_params_ = q;
    return Phantom(q);
  }
  PhantomParams wall_only_params_;
  Volume<std::uint16_t> ct_;
  CleansingRenderer<std::uint16_t> field_;
};

double angle_deg(const glm::dvec3& a, const glm::dvec3& b) {
  return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * 57.29577951308232;
}

// Measures one frame against the ground truth, every `stride`-th pixel on both axes.
// `baseline` tells which rays can see the fluid level (the plain iso-surface lies beyond it).
template <class T>
Stats measure(const Phantom& ph, const CleansingRenderer<T>& renderer, const Camera& cam, const RenderBuffers& b,
              const RenderBuffers& baseline, int stride, unsigned threads, Image8* error_map = nullptr,
              const WallAsScanned* scanned = nullptr) {
  const double level = ph.fluid_level();
  RenderParams defaults;
  defaults.gravity = ph.gravity();
  const double second_iso = renderer.resolve(defaults).second_iso_hu;
  const glm::dvec3 up = -ph.gravity();
  std::vector<std::size_t> pixels;
  for (std::uint32_t y = 0; y < b.height; y += std::uint32_t(stride))
    for (std::uint32_t x = 0; x < b.width; x += std::uint32_t(stride)) pixels.push_back(std::size_t(y) * b.width + x);
  struct Result {
    int category = -1;  // 0 air, 1 fluid, 2 level
    double error = 0, normal_deg = -1;
    bool in_lumen = false;  // the surface point lies in the lumen (in front of the true wall)
    bool level_pixel = false, false_surface = false, residual = false, in_fluid = false, in_fluid_ct = false, in_fluid_truth = false;
    bool reconstructed = false, false_cleansing = false, left = false, marked = false, reachable = false, missed = false;
    bool invisible = false, missed_grazing = false;
    double rough_deg = -1, air_normal_deg = -1;
    double junction_scanned_deg = -1, rough_scanned_deg = -1, air_scanned_deg = -1;  // against WallAsScanned
    double height_over_level = 0;
    bool facing_up = false;  // at the fluid line: the true wall's normal into the lumen within 45 degrees of up
    int polyp = -1, head = -1;
  };
  std::vector<Result> results(pixels.size());
  detail::parallel_for(pixels.size(), threads, [&](std::uint64_t k) {
    const std::size_t i = pixels[k];
    Result& r = results[k];
    if (b.transition[i] == std::uint8_t(Transition::EyeInTissue)) return;
    {  // wall missed: from where the ray meets the fluid level in the lumen, through the fluid to at
       // least 1.5 mm of tissue inside the volume (issue 24's definition)
      const auto ray = cam.ray(std::uint32_t(i % b.width), std::uint32_t(i / b.width), b.width, b.height);
      const double he = ph.height(cam.eye), rate = ray ? glm::dot(*ray, up) : 0.0;
      if (ray && he > level && rate < -1e-6) {
        const glm::dvec3 d = glm::normalize(*ray);
        const double t0 = (level - he) / glm::dot(d, up);
        const glm::dvec3 xl = cam.eye + d * t0;
        if (ph.lumen_function(xl) < 0 && ph.material(xl + d * 0.3) == Material::Fluid) {
          const Geometry& g = renderer.geometry();
          auto lumen_at = [&](double u) {
            const Material m = ph.material(cam.eye + d * u);
            return m == Material::Fluid || m == Material::Stool || m == Material::Air;
          };
          double t = t0 + 0.3;
          for (; t < t0 + 200.0; t += 0.25) {
            const glm::dvec3 idx = g.world_to_index(cam.eye + d * t);
            if (!(idx.x >= 0 && idx.y >= 0 && idx.z >= 0 && idx.x <= double(g.size.x - 1) && idx.y <= double(g.size.y - 1) &&
                  idx.z <= double(g.size.z - 1))) {
              t = -1;
              break;
            }
            if (lumen_at(t)) continue;
            // a wall: at least 1.5 mm of it along the ray (a ray that grazes a fold goes on)
            bool wall = true;
            for (double u = t + 0.25; u <= t + 1.5 && wall; u += 0.25) wall = !lumen_at(u);
            if (wall) break;
          }
          if (t > 0 && t < t0 + 200.0) {
            r.reachable = true;
            r.missed = !std::isfinite(b.depth[i]) || b.transition[i] == std::uint8_t(Transition::LeftVolume) ||
                       double(b.depth[i]) > t + 2.0;
            if (r.missed) {  // a wall the CT does not show: its tissue never takes the field below the second iso
              double u = t;
              while (u < t + 60.0 && !lumen_at(u)) u += 0.25;
              bool shown = false;
              for (double s = t; s <= u && !shown; s += 0.25) shown = renderer.hu(cam.eye + d * s) < second_iso;
              r.invisible = !shown && u < t + 60.0;
              // on the wall all the way from where the ray meets it to the surface drawn: a
              // grazing ray whose surface lies farther along the same wall
              if (!r.invisible && std::isfinite(b.depth[i]) && b.transition[i] != std::uint8_t(Transition::LeftVolume)) {
                bool along = true;
                for (double s = t; s <= double(b.depth[i]) && along; s += 0.25) along = std::abs(ph.lumen_function(cam.eye + d * s)) < 1.0;
                r.missed_grazing = along;
              }
            }
          }
        }
      }
    }
    if (!std::isfinite(b.depth[i])) return;
    const glm::dvec3 x(b.position[i]);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(b.position[i]) - cam.eye);
    r.left = b.transition[i] == std::uint8_t(Transition::LeftVolume);
    r.reconstructed = b.reconstructed[i] > 0;
    if (r.reconstructed && !r.left) {
      // tagged material within 3 mm behind the first surface, along the ray or below it (a
      // grazing ray runs above the fluid it looks across), or just in front of it (the
      // iso-surface sits in the layer's upper half)
      const glm::dvec3 x0 = cam.eye + dir * double(b.initial_depth[i]);
      bool tagged = false;
      for (double s = -0.5; s <= 3.0 && !tagged; s += 0.25)
        tagged = tagged_in_lumen(ph, x0 + dir * s) || (s >= 0 && tagged_in_lumen(ph, x0 + ph.gravity() * s));
      r.false_cleansing = !tagged;
    }
    // rays that meet the air-fluid interface inside the lumen before the plain iso-surface
    const double he = ph.height(cam.eye), rate = glm::dot(dir, up);
    double t_level = -1;
    if (he > level && rate < -1e-6 && std::isfinite(baseline.depth[i])) {
      t_level = (level - he) / rate;
      const glm::dvec3 xl = cam.eye + dir * t_level;
      if (ph.lumen_function(xl) < 0 && ph.material(xl + dir * 0.3) == Material::Fluid && baseline.depth[i] >= t_level - 1.0)
        r.level_pixel = true;
    }
    if (r.left) return;
    const glm::dvec3 q = ph.closest_mucosa_point(x);
    r.error = glm::length(x - q);
    r.in_lumen = ph.lumen_function(x) < 0;
    const double hq = ph.height(q);
    r.category = std::abs(hq - level) <= 2.0 ? 2 : (hq < level ? 1 : 0);
    if (r.level_pixel) {
      const bool on_interface = std::abs(double(b.depth[i]) - t_level) < 1.0;
      r.false_surface = on_interface && r.error > 1.0;
      r.residual = on_interface && ph.material(x + dir * 1.0) == Material::Fluid;
      r.in_fluid_ct = renderer.hu(x) > 450.0;
      r.in_fluid_truth = ph.material(x - dir * 1.0) == Material::Fluid && ph.material(x + dir * 1.0) == Material::Fluid;
      r.in_fluid = r.in_fluid_ct || r.in_fluid_truth;
    }
    const glm::dvec3 buffer_normal(b.normal[i]);
    const glm::dvec3 as_scanned = scanned ? scanned->normal(x) : glm::dvec3(0.0);
    const bool scanned_known = glm::length(as_scanned) > 0;
    if (r.reconstructed && hq < level - 2.0) {  // roughness: the wall under fluid away from the junction
      const glm::dvec3 wall = ph.mucosa_normal(q);
      if (glm::length(wall) > 0) r.rough_deg = angle_deg(-wall, buffer_normal);
      if (scanned_known) r.rough_scanned_deg = angle_deg(as_scanned, buffer_normal);
    }
    if (hq > level + 5.0 && !r.reconstructed) {  // the reference: wall in air far from the fluid
      const glm::dvec3 wall = ph.mucosa_normal(q);
      if (glm::length(wall) > 0) r.air_normal_deg = angle_deg(-wall, buffer_normal);
      if (scanned_known) r.air_scanned_deg = angle_deg(as_scanned, buffer_normal);
    }
    if (r.category == 2) {
      const glm::dvec3 wall = ph.mucosa_normal(q);
      if (glm::length(wall) > 0) r.normal_deg = angle_deg(-wall, buffer_normal);  // the truth into the lumen, towards the eye
      if (scanned_known) r.junction_scanned_deg = angle_deg(as_scanned, buffer_normal);
      r.height_over_level = ph.height(x) - level;
      r.facing_up = glm::length(wall) > 0 && glm::dot(-wall, up) > std::sqrt(0.5);
    }
    for (std::size_t j = 0; j < ph.polyps().size(); ++j) {
      const Polyp& p = ph.polyps()[j];
      if (glm::length(x - p.centre) < 0.5 * p.diameter + 0.5 && r.error < 1.0) r.polyp = int(j);
      // a polyp's head, as polyp_enhancement_report counts it: within 1.2 largest semi-axes
      if (glm::length(x - p.centre) < 1.2 * std::max(p.axes.x, std::max(p.axes.y, p.axes.z))) r.head = int(j);
    }
    static const PolypMark mark;
    r.marked = mark(b.k1[i], b.k2[i]);
  });
  Stats st;
  for (const Result& r : results) {
    if (r.category == 0) st.air.push_back(r.error);
    if (r.category == 1) st.fluid.push_back(r.error);
    if (r.category == 2) {
      st.level.push_back(r.error);
      st.level_error_by_height.emplace_back(r.height_over_level, r.error);
      st.level_signed_by_height.emplace_back(r.height_over_level, r.in_lumen ? r.error : -r.error);
      if (r.facing_up) st.level_signed_facing_up_by_height.emplace_back(r.height_over_level, r.in_lumen ? r.error : -r.error);
    }
    if (r.normal_deg >= 0) st.junction_normal.push_back(r.normal_deg);
    if (r.rough_deg >= 0) st.rough.push_back(r.rough_deg);
    if (r.air_normal_deg >= 0) st.air_normal.push_back(r.air_normal_deg);
    if (r.junction_scanned_deg >= 0) {
      st.junction_scanned.push_back(r.junction_scanned_deg);
      st.junction_by_height.emplace_back(r.height_over_level, r.junction_scanned_deg);
    }
    if (r.rough_scanned_deg >= 0) st.rough_scanned.push_back(r.rough_scanned_deg);
    if (r.air_scanned_deg >= 0) st.air_scanned.push_back(r.air_scanned_deg);
    st.wall_reachable += r.reachable, st.wall_missed += r.missed, st.wall_invisible += r.invisible;
    st.wall_missed_grazing += r.missed_grazing;
    st.level_pixels += r.level_pixel, st.false_surfaces += r.false_surface, st.residual_level += r.residual;
    st.wall_in_fluid_ct += r.in_fluid_ct, st.wall_in_fluid_truth += r.in_fluid_truth;
    st.wall_in_fluid += r.in_fluid, st.reconstructed += r.reconstructed, st.false_cleansing += r.false_cleansing;
    st.left_volume += r.left;
    if (r.polyp >= 0) ++st.polyp_pixels[std::size_t(r.polyp)];
    if (r.category < 0) continue;
    if (r.head >= 0) {
      ++st.head_pixels, st.head_marked += r.marked;
      st.polyp_marked[std::size_t(r.head)] += r.marked;
    } else {
      ++st.wall_pixels, st.wall_marked += r.marked;
    }
  }
  if (error_map) {  // level pixels: grey on the wall, red in fluid, yellow on the interface; blue false cleansing
    *error_map = Image8{b.width, b.height, 3, std::vector<std::uint8_t>(std::size_t(b.width) * b.height * 3, 0)};
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const Result& r = results[k];
      glm::u8vec3 c(0);
      if (r.level_pixel) c = r.residual ? glm::u8vec3(255, 220, 0) : r.in_fluid_truth ? glm::u8vec3(255, 0, 0) : r.in_fluid_ct ? glm::u8vec3(255, 120, 0) : glm::u8vec3(150);
      else if (r.false_cleansing) c = glm::u8vec3(0, 120, 255);
      else if (r.category >= 0) c = glm::u8vec3(60);
      for (int dy = 0; dy < stride; ++dy)
        for (int dx = 0; dx < stride; ++dx) {
          const std::size_t x = pixels[k] % b.width + std::size_t(dx), y = pixels[k] / b.width + std::size_t(dy);
          if (x >= b.width || y >= b.height) continue;
          for (int a = 0; a < 3; ++a) error_map->pixels[3 * (y * b.width + x) + std::size_t(a)] = c[a];
        }
    }
  }
  return st;
}

// The cleansed volume as `endocast cleanse` makes it: the lumen from the centreline found in the volume.
template <class T>
CleansedVolume<T> cleansed_like_the_cli(const Volume<T>& ct, const RenderParams& resolved, double band_mm, unsigned threads) {
  CentrelineParams line_params;
  line_params.threads = threads;
  CleanseParams q = CleanseParams::like(resolved);
  q.threads = threads;
  q.band_mm = band_mm;
  q.extra_seeds = find_centreline(ct, line_params).points();
  return cleanse_volume(ct, q);
}

Camera camera_of(const CameraPose& pose, Camera::Model lens) {
  Camera c;
  c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  c.model = lens;
  c.fov_degrees = lens == Camera::Model::Fisheye ? 120 : 90;
  return c;
}

struct Config {
  std::string lens, method;
  Stats st;
  double baseline_ms = 0, cleansing_ms = 0;  // 512 x 512, summed over the poses
  double baseline_ms_eye_in_air = 0, cleansing_ms_eye_in_air = 0;
  std::size_t poses = 0;
};

// Why a polyp under the fluid may stay unseen: its head's field against the rules that draw a
// wall under the fluid. A ray from an eye in air draws it where the field falls halfway from the
// peak in front to tissue, capped at the wall cap (the highest peak that a line of sight from
// such a pose to the head's centre meets is the most favourable); a ray from an eye in the fluid,
// and the cleansed volume's tagged-material rule, where it falls below the second iso.
struct FluidPolypContrast {
  std::string head;  // kind, size and depth
  double centre_hu = 0, tissue_hu = 0, second_iso_hu = 0;
  double peak_hu = -std::numeric_limits<double>::infinity(), halfway_hu = 0;  // -inf: no line of sight from a pose in air
};

FluidPolypContrast fluid_polyp_contrast(const Phantom& ph, const CleansingRenderer<std::uint16_t>& renderer,
                                        const RenderParams& resolved, std::size_t k) {
  const Polyp& p = ph.polyps()[k];
  FluidPolypContrast c;
  for (const CameraPose& pose : ph.poses()) {
    if (ph.material(pose.position) != Material::Air) continue;
    const glm::dvec3 to = p.centre - pose.position;
    const double length = glm::length(to);
    double in_front = -std::numeric_limits<double>::infinity();
    for (double t = 0; t < length; t += 0.1) {
      const glm::dvec3 x = pose.position + to * (t / length);
      if (ph.lumen_function(x) > 0) {  // entered tissue: the head's, or a wall in between
        if (glm::length(x - p.centre) <= 0.5 * p.diameter + 0.5) c.peak_hu = std::max(c.peak_hu, in_front);
        break;
      }
      in_front = std::max(in_front, double(renderer.hu(x)));
    }
  }
  double rise = 0;  // from the centre straight up to the head's surface
  while (rise < p.diameter && ph.lumen_function(p.centre - ph.gravity() * rise) > 0) rise += 0.01;
  c.head = std::string(polyp_kind_name(p.kind)) + ", " + fmt("%.1f mm", p.diameter) + ", its top " +
           fmt("%.2f mm", ph.fluid_level() - ph.height(p.centre) - rise) + " below the level";
  c.centre_hu = renderer.hu(p.centre);
  c.tissue_hu = resolved.tissue_hu, c.second_iso_hu = resolved.second_iso_hu;
  c.halfway_hu = std::min(0.5 * (c.peak_hu + c.tissue_hu), resolved.wall_cap_hu);
  return c;
}

// The head against the ray program's two rules, each verdict computed.
std::string against_the_ray_program(const FluidPolypContrast& c) {
  std::string about = c.head + ": the field at its centre " + fmt("%+.0f HU", c.centre_hu) + "; the second iso " +
                      fmt("%+.0f HU", c.second_iso_hu) + (c.centre_hu > c.second_iso_hu ? " (above it)" : " (below it)");
  if (!std::isfinite(c.peak_hu)) return about + "; no line of sight from a pose in air reaches it";
  return about + "; the highest peak in front of it on a line of sight from a pose in air " + fmt("%+.0f HU", c.peak_hu) +
         ", halfway from it to tissue (capped at the wall cap) " + fmt("%+.0f HU", c.halfway_hu) +
         (c.centre_hu > c.halfway_hu ? " (above it)" : " (below it)");
}

// The head against the cleansed volume's first rule (cleanse/cleansed_volume.hpp, step 1).
std::string against_the_cleansed_volume(const FluidPolypContrast& c) {
  return c.head + ": the field at its centre " + fmt("%+.0f HU", c.centre_hu) + ", the second iso " + fmt("%+.0f HU", c.second_iso_hu) +
         (c.centre_hu > c.second_iso_hu ? " (above it)" : " (below it)");
}

struct PresetResult {
  std::string preset;
  std::vector<Config> configs;  // fisheye levels, pinhole levels, fisheye paper, fisheye baseline
  std::size_t fluid_polyps = 0, fluid_polyps_seen = 0;
  std::string derived;
  std::vector<std::size_t> fluid_polyp_ids;
  std::map<std::size_t, FluidPolypContrast> fluid_polyp_contrasts;  // why one may stay unseen
  double cleanse_seconds = 0;  // centreline and cleanse_volume, once per volume (the cleansed method)
};

// The measured pixels that show polyp k.
std::size_t pixels_on(const Stats& s, std::size_t k) {
  const auto it = s.polyp_pixels.find(k);
  return it == s.polyp_pixels.end() ? 0 : it->second;
}

// The polyps under the fluid of which no pixel of any pose shows the head.
std::vector<std::size_t> unseen_fluid_polyps(const PresetResult& pr, const Stats& s) {
  std::vector<std::size_t> unseen;
  for (const std::size_t k : pr.fluid_polyp_ids)
    if (pixels_on(s, k) == 0) unseen.push_back(k);
  return unseen;
}

// Both lenses of one method merged.
Stats merged_stats(const PresetResult& pr, const std::string& method) {
  Stats s;
  for (const Config& c : pr.configs)
    if (c.method == method) s.merge(c.st);
  return s;
}

}  // namespace

int report_cleansing(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets,
                     bool quick) {
  std::filesystem::create_directories(out_dir / "images" / "cleansing");
  const int stride = quick ? 4 : 2;
  std::vector<PresetResult> all;
  ReportPage page("Cleansing: measured on the phantom presets", "endocast report cleansing", threads);
  detail::JsonWriter& j = page.json;
  j.key("presets");
  j.array_begin();
  for (const std::string& name : presets) {
    const Phantom ph(phantom_preset(name));
    const auto tg = std::chrono::steady_clock::now();
    const Volume<std::uint16_t> ct = ph.generate(threads);
    const CleansingRenderer<std::uint16_t> renderer(ct, threads);
    const WallAsScanned as_scanned(ph, name, threads);
    std::printf("%-12s generated in %.2f s\n", name.c_str(), seconds(tg));
    std::fflush(stdout);
    const RenderPlan plan = plan_from_histogram(ct);
    RenderParams levels;
    levels.gravity = ph.gravity();
    RenderParams paper = RenderParams::paper();
    paper.gravity = ph.gravity();
    const RenderParams resolved = renderer.resolve(levels);
    PresetResult pr;
    pr.preset = name;
    {
      std::ostringstream d;
      d << "iso " << resolved.iso_hu << ", second iso " << resolved.second_iso_hu << ", MIP " << resolved.classifier.mip_lo_hu
        << ".." << resolved.classifier.mip_hi_hu << " HU, gradient " << resolved.classifier.gradient_lo << ".."
        << resolved.classifier.gradient_hi << " HU/mm, levels " << renderer.tagging(ph.gravity()).levels.size();
      pr.derived = d.str();
    }
    // the cleansed-volume method (cleanse/cleansed_frame.hpp): the volume cleansed once, as
    // `endocast cleanse` does it, then plain iso-surfaces of it and of the original composed
    const auto t_cleanse = std::chrono::steady_clock::now();
    const CleansedVolume<std::uint16_t> cleansed_volume = cleansed_like_the_cli(ct, resolved, CleanseParams::derive, threads);
    const CleansingRenderer<std::uint16_t> cleansed_renderer(cleansed_volume.volume, threads);
    pr.cleanse_seconds = seconds(t_cleanse);
    const RenderParams plain = resolved;  // the original's iso for both: the cleansed histogram has no fluid peak
    struct Run {
      const char* lens;
      Camera::Model model;
      const char* method;
      const RenderParams* q;
    };
    auto frame = [&](const Run& run, const Camera& cam, std::uint32_t size) {
      if (std::string(run.method) != "cleansed") return renderer.render(cam, size, size, *run.q, plan, false, threads);
      return render_cleansed_frame(renderer, cleansed_renderer, cam, size, size, plain, plan, threads);
    };
    std::vector<Run> runs{{"fisheye", Camera::Model::Fisheye, "levels", &levels}};
    if (!quick) runs.push_back({"pinhole", Camera::Model::Pinhole, "levels", &levels});
    runs.push_back({"fisheye", Camera::Model::Fisheye, "paper", &paper});
    runs.push_back({"fisheye", Camera::Model::Fisheye, "cleansed", &plain});
    if (!quick) runs.push_back({"pinhole", Camera::Model::Pinhole, "cleansed", &plain});
    for (const Run& run : runs) {
      Config c;
      c.lens = run.lens, c.method = run.method;
      c.poses = ph.poses().size();
      for (const CameraPose& pose : ph.poses()) {
        const Camera cam = camera_of(pose, run.model);
        if (!quick) {
          auto t0 = std::chrono::steady_clock::now();
          (void)renderer.render(cam, 512, 512, *run.q, plan, true, threads);
          const double tb = seconds(t0) * 1000;
          t0 = std::chrono::steady_clock::now();
          (void)frame(run, cam, 512);
          const double tc = seconds(t0) * 1000;
          c.baseline_ms += tb, c.cleansing_ms += tc;
          if (ph.height(pose.position) > ph.fluid_level()) c.baseline_ms_eye_in_air += tb, c.cleansing_ms_eye_in_air += tc;
        }
        const RenderBuffers base = renderer.render(cam, 256, 256, paper, plan, true, threads);
        const RenderBuffers clean = frame(run, cam, 256);
        const bool in_fluid_picture = pose.name == "in_fluid" && !quick && std::string(run.method) == "levels";
        const bool picture = pose.name == "grazing" || (pose.name == "fluid_pool" && !quick) || in_fluid_picture ||
                             std::getenv("ENDOCAST_REPORT_ALL_PICTURES");
        Image8 map;
        c.st.merge(measure(ph, renderer, cam, clean, base, stride, threads, picture ? &map : nullptr, &as_scanned));
        if (in_fluid_picture && run.model == Camera::Model::Fisheye && !std::getenv("ENDOCAST_REPORT_ALL_PICTURES")) {
          // the eye in the deepest pool, the level seen from below (docs/cleansing.md, step 4)
          const Image8 b = shade(clean, cam);
          write_png(out_dir / "images" / "cleansing" / (name + "_in_fluid_cleansing.png"), b.width, b.height, 3, b.pixels.data());
        } else if (picture && run.model == Camera::Model::Fisheye) {
          const std::string stem = name + "_" + pose.name + "_";
          if (std::string(run.method) == "levels") {
            const Image8 a = shade(base, cam), b = shade(clean, cam);
            write_png(out_dir / "images" / "cleansing" / (stem + "baseline.png"), a.width, a.height, 3, a.pixels.data());
            write_png(out_dir / "images" / "cleansing" / (stem + "cleansing.png"), b.width, b.height, 3, b.pixels.data());
            if (pose.name == "grazing") {  // the same frame with the plain gradient at the fluid line, for docs/cleansing.md
              RenderParams plain_normals = *run.q;
              plain_normals.junction_normals = false;
              const Image8 pn = shade(renderer.render(cam, 256, 256, plain_normals, plan, false, threads), cam);
              write_png(out_dir / "images" / "cleansing" / (stem + "plain_normals.png"), pn.width, pn.height, 3, pn.pixels.data());
            }
            write_png(out_dir / "images" / "cleansing" / (stem + "errors.png"), map.width, map.height, 3, map.pixels.data());
            if (std::getenv("ENDOCAST_REPORT_ALL_PICTURES")) {
              const Image8 pi = buffer_image(clean.p, clean.width, clean.height, 0, 1);
              write_png(out_dir / "images" / "cleansing" / (stem + "p.png"), pi.width, pi.height, 1, pi.pixels.data());
              std::vector<float> tr(clean.transition.begin(), clean.transition.end());
              const Image8 ti = buffer_image(tr, clean.width, clean.height, 0, 6);
              write_png(out_dir / "images" / "cleansing" / (stem + "transition.png"), ti.width, ti.height, 1, ti.pixels.data());
            }
          } else {
            const Image8 b = shade(clean, cam);
            write_png(out_dir / "images" / "cleansing" / (stem + run.method + ".png"), b.width, b.height, 3, b.pixels.data());
            if (std::string(run.method) == "cleansed")
              write_png(out_dir / "images" / "cleansing" / (stem + "cleansed_errors.png"), map.width, map.height, 3, map.pixels.data());
          }
        }
      }
      const auto& s = c.st;
      std::printf("  %-7s %-6s level px %6zu: false %5.2f%% residual %5.2f%% in fluid %5.2f%% (CT %.2f%%, truth %.2f%%); false cleansing %5.2f%% of %zu; "
                  "error air %.3f fluid %.3f/%.2f level %.3f mm; junction normal p95 %.1f deg%s\n",
                  c.lens.c_str(), c.method.c_str(), s.level_pixels, 100 * share(s.false_surfaces, s.level_pixels),
                  100 * share(s.residual_level, s.level_pixels), 100 * share(s.wall_in_fluid, s.level_pixels),
                  100 * share(s.wall_in_fluid_ct, s.level_pixels), 100 * share(s.wall_in_fluid_truth, s.level_pixels),
                  100 * share(s.false_cleansing, s.reconstructed), s.reconstructed, summarise(s.air).median,
                  summarise(s.fluid).median, summarise(s.fluid).p95, summarise(s.level).median,
                  summarise(s.junction_normal).p95,
                  quick ? "" : fmt("; %.0f ms/frame", c.cleansing_ms / double(ph.poses().size())).c_str());
      std::fflush(stdout);
      pr.configs.push_back(std::move(c));
    }
    for (std::size_t k = 0; k < ph.polyps().size(); ++k)
      if (ph.polyps()[k].location == Polyp::Location::Fluid) {
        ++pr.fluid_polyps;
        pr.fluid_polyp_ids.push_back(k);
        pr.fluid_polyps_seen += pixels_on(pr.configs[0].st, k) > 0;
        pr.fluid_polyp_contrasts[k] = fluid_polyp_contrast(ph, renderer, resolved, k);
      }
    // JSON
    j.object_begin();
    j.field("preset", name);
    j.field("derived", pr.derived);
    j.key("configs");
    j.array_begin();
    for (const Config& c : pr.configs) {
      const auto& s = c.st;
      j.object_begin();
      j.key("lens"), j.string(c.lens);
      j.key("method"), j.string(c.method);
      j.key("level_pixels"), j.number(double(s.level_pixels));
      j.key("false_surface_share"), j.number(share(s.false_surfaces, s.level_pixels));
      j.key("residual_level_share"), j.number(share(s.residual_level, s.level_pixels));
      j.key("wall_in_fluid_share"), j.number(share(s.wall_in_fluid, s.level_pixels));
      j.key("reconstructed_pixels"), j.number(double(s.reconstructed));
      j.key("false_cleansing_share"), j.number(share(s.false_cleansing, s.reconstructed));
      j.key("left_volume_pixels"), j.number(double(s.left_volume));
      j.key("polyp_head_marked_share"), j.number(share(s.head_marked, s.head_pixels));
      j.key("other_wall_marked_share"), j.number(share(s.wall_marked, s.wall_pixels));
      j.key("wall_reachable_pixels"), j.number(double(s.wall_reachable));
      j.key("wall_missed_share"), j.number(share(s.wall_missed, s.wall_reachable));
      j.key("wall_missed_invisible_share"), j.number(share(s.wall_invisible, s.wall_reachable));
      j.key("wall_missed_grazing_share"), j.number(share(s.wall_missed_grazing, s.wall_reachable));
      const std::pair<const char*, const std::vector<double>*> sums[] = {
          {"error_mm_air", &s.air}, {"error_mm_fluid", &s.fluid}, {"error_mm_level", &s.level}, {"junction_normal_deg", &s.junction_normal},
          {"roughness_under_fluid_deg", &s.rough}, {"junction_normal_as_scanned_deg", &s.junction_scanned},
          {"roughness_as_scanned_deg", &s.rough_scanned}, {"air_normal_deg", &s.air_normal}, {"air_normal_as_scanned_deg", &s.air_scanned}};
      for (const auto& [key, v] : sums) {
        const Summary m = summarise(*v);
        j.key(key);
        j.object_begin();
        j.key("median"), j.number(m.median);
        j.key("p95"), j.number(m.p95);
        j.key("max"), j.number(m.max);
        j.key("pixels"), j.number(double(m.count));
        j.object_end();
      }
      if (!quick) {
        j.key("baseline_ms_per_frame"), j.number(c.baseline_ms / double(ph.poses().size()));
        j.key("cleansing_ms_per_frame"), j.number(c.cleansing_ms / double(ph.poses().size()));
      }
      j.object_end();
    }
    j.array_end();
    j.key("fluid_polyps"), j.number(double(pr.fluid_polyps));
    j.key("fluid_polyps_seen"), j.number(double(pr.fluid_polyps_seen));
    j.object_end();
    all.push_back(std::move(pr));
  }
  j.array_end();
  j.object_end();

  // Markdown
  std::string& md = page.markdown;
  md +=
      "Every "
      "evaluation pose of every preset (docs/phantom.md), rendered 256 x 256 with the plain first iso-surface "
      "(baseline), with cleansing by the default classifier (`levels`: defaults derived from the volume, fluid levels "
      "found once per volume, decided rather than blended), by the paper's classifier with its fixed values "
      "(`paper`, fisheye only), and the volume cleansed once as `endocast cleanse` writes it, rendered as its plain "
      "iso-surface and composed with the original's first surface (`cleansed`, `endocast render --cleansed`, "
      "cleanse/cleansed_frame.hpp). One set of defaults for every preset; nothing is tuned per preset. Every " +
      std::to_string(stride) + "nd pixel on both axes is measured against the ground truth:\n\n"
      "- *level pixels*: rays that meet the air-fluid interface inside the lumen before the plain iso-surface;\n"
      "- *false surfaces*: level pixels whose final surface lies on that interface (within 1 mm) and more than 1 mm "
      "from the wall (the measure of the earlier reports);\n"
      "- *residual level*: level pixels whose final surface stays on the interface (within 1 mm, fluid behind it);\n"
      "- *wall inside fluid*: level pixels whose final surface lies in fluid (the field above +450 HU there, or fluid "
      "1 mm in front of it and 1 mm behind);\n"
      "- *false cleansing*: reconstructed pixels with no tagged material in the lumen from 0.5 mm in front of to 3 mm "
      "behind the first surface, along the ray or along gravity below it (share of the reconstructed pixels);\n"
      "- *surface error*: distance from the surface point to the true mucosa, split by where the closest mucosa point "
      "lies (in air, under fluid, within 2 mm of the fluid line); rays that left the volume in fluid (their own "
      "transition, `LeftVolume`) are not surfaces and are counted apart;\n"
      "- *junction normal*: angle between the buffer's normal and the true one where the closest mucosa point lies "
      "within 2 mm of the fluid line;\n"
      "- *polyp enhancement*: the viewer's polyp lookup over (k1, k2) at its default settings marks a pixel at "
      "weight 0.5; polyp heads are surface pixels within 1.2 largest semi-axes of a polyp's centre (as "
      "`polyp_enhancement_report` counts them), the other wall is every other measured surface pixel; a polyp counts "
      "as marked when any of its head pixels is;\n"
      "- *error maps* (`images/cleansing/PRESET_grazing_errors.png`): the level pixels grey on the wall, red in "
      "fluid, orange above +450 HU, yellow on the interface; false cleansing blue.\n\n";
  md += "| preset | lens | method | level px | false surfaces | residual level | wall inside fluid | false cleansing | "
        "left volume px | error air median / p95 / max (mm) | under fluid | at the level | junction normal median / p95 (deg) "
        "| polyp heads marked / other wall marked | ms per 512^2 frame (cleansing / baseline) |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const PresetResult& pr : all)
    for (const Config& c : pr.configs) {
      const auto& s = c.st;
      auto sum3 = [](const std::vector<double>& v) {
        const Summary m = summarise(v);
        return m.count ? fmt("%.3f", m.median) + " / " + fmt("%.2f", m.p95) + " / " + fmt("%.1f", m.max) : std::string("-");
      };
      const Summary jn = summarise(s.junction_normal);
      md += "| " + pr.preset + " | " + c.lens + " | " + c.method + " | " + std::to_string(s.level_pixels) + " | " +
            fmt("%.2f %%", 100 * share(s.false_surfaces, s.level_pixels)) + " | " +
            fmt("%.2f %%", 100 * share(s.residual_level, s.level_pixels)) + " | " +
            fmt("%.2f %%", 100 * share(s.wall_in_fluid, s.level_pixels)) + " | " +
            fmt("%.2f %%", 100 * share(s.false_cleansing, s.reconstructed)) + " | " + std::to_string(s.left_volume) + " | " +
            sum3(s.air) + " | " + sum3(s.fluid) + " | " + sum3(s.level) + " | " +
            (jn.count ? fmt("%.1f", jn.median) + " / " + fmt("%.1f", jn.p95) : std::string("-")) + " | " +
            fmt("%.1f %%", 100 * share(s.head_marked, s.head_pixels)) + " / " + fmt("%.2f %%", 100 * share(s.wall_marked, s.wall_pixels)) + " | " +
            (c.baseline_ms > 0 ? fmt("%.0f", c.cleansing_ms / double(c.poses)) + " / " + fmt("%.0f", c.baseline_ms / double(c.poses))
                              : std::string("-")) + " |\n";
    }
  // goals per method, both lenses merged: the default ray program and the cleansed volume
  auto goals_table = [&](const std::string& method, const std::string& heading) {
  md += "\n## " + heading + "\n\n| goal |";
  for (const PresetResult& pr : all) md += " " + pr.preset + " |";
  md += "\n| --- |";
  for (std::size_t k = 0; k < all.size(); ++k) md += " --- |";
  md += "\n";
  auto config_of = [&](const PresetResult& pr) -> const Config& {
    for (const Config& c : pr.configs)
      if (c.method == method && c.lens == "fisheye") return c;
    return pr.configs[0];
  };
  auto merged = [&](const PresetResult& pr) { return merged_stats(pr, method); };
  auto goal_row = [&](const std::string& title, auto value, const char* f, double limit, double scale) {
    md += "| " + title + " |";
    for (const PresetResult& pr : all) {
      const double v = value(pr, merged(pr));
      md += " " + fmt(f, scale * v) + (v <= limit ? " (met)" : " (not met)") + " |";
    }
    md += "\n";
  };
  goal_row("residual level < 1 %", [](const PresetResult&, const Stats& s) { return share(s.residual_level, s.level_pixels); },
           "%.2f %%", 0.01, 100);
  if (method == "cleansed")  // its wall lies at the half maximum, which the original's noise lifts above +450 HU
    goal_row("wall inside fluid < 2 % (by the truth alone: fluid 1 mm in front and behind)",
             [](const PresetResult&, const Stats& s) { return share(s.wall_in_fluid_truth, s.level_pixels); }, "%.2f %%", 0.02, 100);
  else
    goal_row("wall inside fluid < 2 %", [](const PresetResult&, const Stats& s) { return share(s.wall_in_fluid, s.level_pixels); },
             "%.2f %%", 0.02, 100);
  goal_row("false cleansing < 1 %", [](const PresetResult&, const Stats& s) { return share(s.false_cleansing, s.reconstructed); },
           "%.2f %%", 0.01, 100);
  goal_row("median error under fluid < 0.3 mm", [](const PresetResult&, const Stats& s) { return summarise(s.fluid).median; },
           "%.3f mm", 0.3, 1);
  goal_row("95th percentile under fluid < 1.5 mm", [](const PresetResult&, const Stats& s) { return summarise(s.fluid).p95; },
           "%.2f mm", 1.5, 1);
  goal_row("error at the fluid line (mucosa within 2 mm of it): 95th percentile < 0.8 mm (issue 24)",
           [](const PresetResult&, const Stats& s) { return summarise(s.level).p95; }, "%.2f mm", 0.8, 1);
  goal_row("junction normal median < 8 deg (issue 24)",
           [](const PresetResult&, const Stats& s) { return summarise(s.junction_normal).median; }, "%.1f deg", 8, 1);
  goal_row("junction normal 95th percentile < 25 deg",
           [](const PresetResult&, const Stats& s) { return summarise(s.junction_normal).p95; }, "%.1f deg", 25, 1);
  auto median_p95_row = [&](const std::string& title, std::vector<double> Stats::*of) {
    md += "| " + title + " |";
    for (const PresetResult& pr : all) {
      const Summary a = summarise(merged(pr).*of);
      md += " " + fmt("%.1f", a.median) + " / " + fmt("%.1f deg", a.p95) + " |";
    }
    md += "\n";
  };
  median_p95_row("of it, against the wall as the scan shows it (no goal: the normal of the same phantom without tagging or "
                 "noise, blurred alike), median / p95",
                 &Stats::junction_scanned);
  median_p95_row("reference, no goal: normal error of the wall in air more than 5 mm above the level, median / p95",
                 &Stats::air_normal);
  median_p95_row("the reference against the wall as the scan shows it, median / p95", &Stats::air_scanned);
  goal_row("wall missed < 0.3 % (issue 24)", [](const PresetResult&, const Stats& s) { return share(s.wall_missed, s.wall_reachable); },
           "%.2f %%", 0.003, 100);
  // a row of the share of the reachable walls that `count` counts, per preset
  auto wall_share_row = [&](const char* title, std::size_t Stats::*count) {
    md += std::string("| ") + title + " |";
    for (const PresetResult& pr : all) {
      const Stats s = merged(pr);
      md += " " + fmt("%.2f %%", 100 * share(s.*count, s.wall_reachable)) + " |";
    }
    md += "\n";
  };
  wall_share_row("of it, walls the CT does not show (no goal: thin tissue between fluid on both sides whose field stays above "
                 "the second iso)",
                 &Stats::wall_invisible);
  wall_share_row("of it, grazing the wall (no goal: of the rest, the ray stays within 1 mm of the mucosa from where it meets "
                 "the wall to its surface, drawn more than 2 mm beyond along the ray, on the same wall)",
                 &Stats::wall_missed_grazing);
  goal_row("roughness under fluid: normal error 95th percentile < 20 deg (issue 24)",
           [](const PresetResult&, const Stats& s) { return summarise(s.rough).p95; }, "%.1f deg", 20, 1);
  median_p95_row("of it, against the wall as the scan shows it, median / p95", &Stats::rough_scanned);
  goal_row("polyps seen but never marked = 0",
           [](const PresetResult& pr, const Stats& s) {
             (void)pr;
             std::size_t unmarked = 0;
             for (const auto& [k, v] : s.polyp_pixels) {
               const auto it = s.polyp_marked.find(k);
               if (v > 0 && (it == s.polyp_marked.end() || it->second == 0)) ++unmarked;
             }
             return double(unmarked);
           },
           "%.0f", 0, 1);
  goal_row("other wall marked < 1 %", [](const PresetResult&, const Stats& s) { return share(s.wall_marked, s.wall_pixels); },
           "%.2f %%", 0.01, 100);
  goal_row("polyps under fluid unseen = 0",
           [](const PresetResult& pr, const Stats& s) { return double(unseen_fluid_polyps(pr, s).size()); }, "%.0f", 0, 1);
  md += "| of them, the measured pixels on each (no goal) |";
  for (const PresetResult& pr : all) {
    const Stats s = merged(pr);
    std::string cell;
    for (const std::size_t k : pr.fluid_polyp_ids)
      cell += std::string(cell.empty() ? "" : ", ") + "polyp " + std::to_string(k) + ": " + std::to_string(pixels_on(s, k));
    md += " " + (cell.empty() ? std::string("-") : cell) + " |";
  }
  md += "\n";
  if (!quick)
    goal_row(method == "cleansed" ? "cleansed / baseline time <= 1.6 (eye in air; the cleansing of the volume once, apart)"
                                  : "cleansing / baseline time <= 1.6 (eye in air)",
             [&](const PresetResult& pr, const Stats&) {
               const Config& c = config_of(pr);
               return c.cleansing_ms_eye_in_air / std::max(c.baseline_ms_eye_in_air, 1e-9);
             },
             "%.2f", 1.6, 1);
  };
  goals_table("levels", "Goals (default classifier, both lenses)");
  goals_table("cleansed", "Goals (the cleansed volume, both lenses)");
  // where the junction's normal errors lie: by the surface's height over the level
  {
    struct Band {
      const char* name;
      double lo, hi;
    };
    const Band bands[] = {{"below -1.5 mm", -1e9, -1.5}, {"-1.5 to -0.5 mm", -1.5, -0.5}, {"-0.5 to 0 mm", -0.5, 0.0},
                          {"0 to 0.5 mm", 0.0, 0.5},      {"0.5 to 1.5 mm", 0.5, 1.5},   {"above 1.5 mm", 1.5, 1e9}};
    using ByHeight = std::vector<std::pair<double, double>> Stats::*;
    auto in_band = [&](ByHeight of, const Band& band) {
      std::vector<double> in;
      for (const PresetResult& pr : all)
        for (const Config& c : pr.configs)
          if (c.method == "levels")
            for (const auto& [h, e] : c.st.*of)
              if (h >= band.lo && h < band.hi) in.push_back(e);
      return in;
    };
    // per band: pixels, median / p95, the share over `limit`, and, when given, the median of
    // `signed_of` and the share and signed median of `facing_up_of`
    auto by_height = [&](ByHeight of, const char* value_format, double limit, ByHeight signed_of, ByHeight facing_up_of) {
      for (const Band& band : bands) {
        const std::vector<double> in = in_band(of, band);
        const Summary m = summarise(in);
        const auto over = std::size_t(std::count_if(in.begin(), in.end(), [&](double e) { return e > limit; }));
        md += std::string("| ") + band.name + " | " + std::to_string(in.size()) + " | " + fmt(value_format, m.median) + " / " +
              fmt(value_format, m.p95) + " | " + fmt("%.1f %%", 100 * share(over, in.size())) + " |";
        if (signed_of) md += " " + fmt("%+.2f", summarise(in_band(signed_of, band)).median) + " |";
        if (facing_up_of) {
          const std::vector<double> up_in = in_band(facing_up_of, band);
          md += " " + fmt("%.0f %%", 100 * share(up_in.size(), in.size())) + " / " + fmt("%+.2f", summarise(up_in).median) + " |";
        }
        md += "\n";
      }
    };
    md += "\n## The junction normals of the default classifier by the surface's height over the level\n\n"
          "Against the wall as the scan shows it, every preset, both lenses: pixels, median / 95th percentile (deg), and the "
          "share of the pixels more than 25 degrees off.\n\n| height | pixels | median / p95 | over 25 deg |\n| --- | --- | --- | --- |\n";
    by_height(&Stats::junction_by_height, "%.1f", 25.0, nullptr, nullptr);
    md += "\n## The error at the fluid line of the default classifier by the surface's height over the level\n\n"
          "The pixels whose closest mucosa point lies within 2 mm of the fluid line (the goal's), every preset, both lenses: "
          "pixels, the distance to the true mucosa, median / 95th percentile (mm), the share more than 0.8 mm off, and the "
          "median of the error signed (mm; positive: the surface lies in the lumen, in front of the wall); then, of them, "
          "those on walls facing up (the true wall's normal within 45 degrees of up: shores and floors under a film): "
          "their share and their signed median.\n\n"
          "| height | pixels | median / p95 | over 0.8 mm | signed median | facing up: share / signed median |\n"
          "| --- | --- | --- | --- | --- | --- |\n";
    by_height(&Stats::level_error_by_height, "%.2f", 0.8, &Stats::level_signed_by_height, &Stats::level_signed_facing_up_by_height);
  }
  md += "\nThe cleansed volume is made once per volume (centreline and cleansing, seconds):";
  for (const PresetResult& pr : all) md += " " + pr.preset + " " + fmt("%.2f", pr.cleanse_seconds) + ";";
  md += " its frames then cost two plain iso-surfaces (the cleansed one and the original's first surface for the mask).\n";
  // the polyps under the fluid that a method never shows, each with its head's field against the
  // method's rules (fluid_polyp_contrast)
  auto unseen_polyps_bullet = [&]() {
    std::string by_levels, by_cleansed;
    std::size_t cleansed_unseen = 0, of_them_shown_by_levels = 0;
    for (const PresetResult& pr : all) {
      const Stats levels = merged_stats(pr, "levels");
      for (const std::size_t k : unseen_fluid_polyps(pr, levels))
        by_levels += std::string(by_levels.empty() ? "" : "; ") + "`" + pr.preset + "` polyp " + std::to_string(k) + " (" +
                     against_the_ray_program(pr.fluid_polyp_contrasts.at(k)) + ")";
      for (const std::size_t k : unseen_fluid_polyps(pr, merged_stats(pr, "cleansed"))) {
        by_cleansed += std::string(by_cleansed.empty() ? "" : "; ") + "`" + pr.preset + "` polyp " + std::to_string(k) + " (" +
                       against_the_cleansed_volume(pr.fluid_polyp_contrasts.at(k)) + ")";
        ++cleansed_unseen, of_them_shown_by_levels += pixels_on(levels, k) > 0;
      }
    }
    std::string bullet;
    if (!by_levels.empty())
      bullet += "- Polyps under fluid unseen by the default classifier: " + by_levels +
                ". A head this small at the level lies within the level's blurred edge and shows in the scan as a shallow "
                "dip of the fluid's field. A ray from an eye in air draws a wall under the fluid where the field falls "
                "halfway from the peak in front of it to tissue (at most the wall cap), a ray from an eye in the fluid "
                "where it falls below the second iso (a rule nearer the fluid would take the fluid's own unevenness and "
                "the level's edge for walls); a head whose centre lies above both is drawn by neither.\n";
    if (!by_cleansed.empty())
      bullet += "- Polyps under fluid unseen by the cleansed volume: " + by_cleansed +
                ". The cleansing takes what is brighter than the second iso next to the lumen's air for tagged "
                "material and turns it to air, with the air-fluid layer around it; a small head at the fluid line whose "
                "blurred field stays above the second iso goes with the fluid (`endocast cleanse` erases it from the 2D "
                "slices as well). The ray program, whose wall under the fluid is taken along each ray from the peak in "
                "front of it, shows " +
                std::to_string(of_them_shown_by_levels) + " of these " + std::to_string(cleansed_unseen) + ".\n";
    return bullet;
  };
  md += "\nWhy the unmet goals are not met (the figures are in the tables above):\n\n"
        "- Wall missed: the row below it counts the walls the CT does not show, thin tissue (a fold's crest grazed under "
        "the fluid, a few millimetres along the ray with fluid on both sides) whose field never falls below the second "
        "iso: taking a dip of the field below the half maximum between the fluid in front and tissue for a wall finds "
        "some of them but draws more walls where none is (the level's edge and the fluid line's mix dip as well), so the "
        "ray program does not. The rest are the ray "
        "program's own misses (the row \"grazing the wall\" counts those of them whose ray runs along the wall "
        "within 1 mm of it to a surface farther along the same wall): rays through a film "
        "or the fluid line whose walk takes the wall for the layer and goes on to the next surface; the cleansed volume, "
        "decided once per voxel from its gradient, leaves most of them (method `cleansed`).\n"
        "- Junction normals: within 2 mm of the fluid line the gradient is the sum of the wall's and the air-fluid "
        "edge's (the three-material distortion of the paper's section 6). The ray program takes the level edge's own "
        "gradient off with a model of a plane wall meeting the level (docs/cleansing.md, step 7; the knob table's "
        "`no junction normals` row is the plain gradient). What is left: the model takes the point to lie on the wall's "
        "half-way surface, so just above the level on a wall tilted towards it, and on folds and polyps narrower than "
        "the +-2 sigma it samples, its passes drift (on a noise-free analytic wall tilted 30 degrees: 5 degrees median, "
        "up to 50 at the 95th percentile); shallow pools (`thin-pools`) have no fluid below the plane for it to model; "
        "and the measure: its reference row, the wall in air far from any fluid, is far worse against the sharp mucosa "
        "(folds' crests and polyps' necks, which the scan's blur rounds) than against the wall as the scan shows it; at "
        "the junction the two measures differ little, so what is left there is the model's (the table of the junction "
        "by height above shows where). The cleansed "
        "volume has no level edge; what is left there is its voxel-wise decisions at the junction (a lumpy rim in its "
        "pictures).\n"
        "- Error at the fluid line (its table by height is above): the largest errors lie just above the level (0 to "
        "0.5 mm, the surface in front of the wall: the fluid's blur beside the air-tissue wall raises the field there, so "
        "the first iso-surface, which the cleansing leaves as it is, lies in the lumen) and more than 1.5 mm below it "
        "(the surface behind the wall). There four fifths of the pixels lie on walls facing up (the table's last "
        "column), shores and floors under a film 1.5 to 2 mm deep: the film's blurred peak stays below the fluid's value "
        "(the air's blur above it and the wall's below both lower it), so the half maximum between that peak and tissue "
        "lies too deep. A model of the film as two parallel blurred edges, the fluid solved from the peak, was tried and "
        "moved these surfaces little (a shore is a wedge, not a parallel film); it is not in the ray program. Under "
        "bright fluid the half maximum's cap (+440 HU, which keeps the surface below what marks fluid) puts the wall "
        "under the fluid deeper as well (the knob table's `no wall cap` row: its median error under fluid falls, its "
        "error at the level does not move). The cleansed volume's wall, the half maximum "
        "voxel by voxel, has the smaller error there on every preset but `thin-pools`.\n"
        "- Roughness under fluid on the 34 HU presets, and the cleansed volume's: the wall under the fluid is the half "
        "maximum between tissue and the local fluid, whose noise (the fluid's and the tissue's together) tilts the "
        "normal; the cleansed volume keeps each voxel's noise, which its exchange for air makes steeper. Part of the "
        "95th percentile is the sharp mucosa's folds and polyps, which the blur rounds: the row against the wall as the "
        "scan shows it gives the noise's part alone.\n"
        "- `thin-pools`, residual level, false cleansing and the median under fluid: where a pool is thinner than about "
        "two voxels along the ray its blurred peak barely rises above tissue, so neither the film cue nor the half maximum "
        "finds its wall reliably; and its long, gently sloping shores put wall in air within a millimetre or two of the "
        "level with fluid behind it along the normal, which the paper's cues (MIP, gradient, gravity) take for the "
        "layer. The cleansed volume leaves such films where they touch no material above the second iso (its rule "
        "against noise and bright plastic), so their level stays in its frames. Both are at the resolution limit of a "
        "0.75 mm scan with a 1-voxel blur.\n"
        + unseen_polyps_bullet() +
        "- Wall inside fluid of the cleansed volume is the truth's alone: its wall lies at the half maximum between "
        "tissue and fluid, about +420 HU for 800 HU fluid, which the original's noise lifts above the +450 HU of the "
        "CT criterion.\n"
        "- Polyp enhancement: the viewer's (k1, k2) lookup at its default threshold (0.1 / mm, roundness 0.5) marks "
        "noise-driven curvature spots on the wall of the 34 HU presets above 1 %; one small or flat polyp per clinical "
        "preset never reaches the threshold. The lookup is unchanged by this work; its threshold is the knob.\n"
        "- Time: the levels parts cost a brick lookup per first hit and the layer walk where a level is hit, and the "
        "junction normals up to 25 gradients and 50 values where a surface lies within 2.5 sigma of a level (the knob "
        "table: defaults against `no junction normals`), and the half maximum's fluid beside the wall a gradient and a "
        "value per wall under fluid (docs/performance.md); on `paper` the deepest pool makes more rays walk the layer "
        "and march the fluid. The ratio is measured at 512 x 512 on this 2-core machine with both threads busy.\n";
  md += "\n## Derived defaults per preset (printed by `endocast render`)\n\n";
  for (const PresetResult& pr : all) md += "- `" + pr.preset + "`: " + pr.derived + "\n";
  // error against run time over the knobs, on the clinical preset's fluid_pool pose
  if (!quick) {
    const Phantom ph(phantom_preset("clinical"));
    const Volume<std::uint16_t> ct = ph.generate(threads);
    const CleansingRenderer<std::uint16_t> renderer(ct, threads);
    const RenderPlan plan = plan_from_histogram(ct);
    const CameraPose* pose = &ph.poses()[0];
    for (const auto& p : ph.poses())
      if (p.name == "fluid_pool") pose = &p;
    const Camera cam = camera_of(*pose, Camera::Model::Fisheye);
    struct Knob {
      std::string name;
      RenderParams q;
    };
    RenderParams base;
    base.gravity = ph.gravity();
    std::vector<Knob> knobs{{"defaults", base}};
    for (double st : {0.25, 1.0}) knobs.push_back({"step " + fmt("%.2f", st), base}), knobs.back().q.step_voxels = st;
    for (int r : {0, 4}) knobs.push_back({"refine " + std::to_string(r), base}), knobs.back().q.refine_steps = r;
    knobs.push_back({"Illinois 3", base}), knobs.back().q.refinement = Refinement::Illinois, knobs.back().q.refine_steps = 3;
    for (int n : {3, 7}) knobs.push_back({"n " + std::to_string(n), base}), knobs.back().q.classifier.mip_samples = n;
    for (int k : {6, 24}) knobs.push_back({"k " + std::to_string(k), base}), knobs.back().q.k = k;
    for (double t : {0.75, 3.0}) knobs.push_back({"tolerance " + fmt("%.2f", t), base}), knobs.back().q.classifier.level_tolerance_voxels = t;
    knobs.push_back({"no half max", base}), knobs.back().q.half_maximum_wall = false;
    // the wall's cap under bright fluid (params.hpp), lifted to the 12-bit range's top
    knobs.push_back({"no wall cap", base}), knobs.back().q.wall_cap_hu = 3071;
    knobs.push_back({"no junction normals", base}), knobs.back().q.junction_normals = false;
    RenderParams paper = RenderParams::paper();
    paper.gravity = ph.gravity();
    knobs.push_back({"paper", paper});
    md += "\n## Error against run time over the knobs\n\nPreset `clinical`, pose `fluid_pool`, fisheye 256 x 256 on " + std::to_string(page.threads) + " threads, "
          "every 2nd pixel measured; each row changes one knob from the defaults (step 0.5 voxel, bisection 10 steps, n 5, "
          "k 12, level tolerance 1.5 voxels, half maximum on, capped at +440 HU), then the paper's classifier, then the cleansed volume "
          "(method `cleansed`) at three bands, its frame time being its two plain iso-surfaces and its one-time cleansing "
          "(with the centreline) in the row's name; its wall inside fluid is the truth's alone.\n\n"
          "| knob | ms | median error under fluid (mm) | at the level | residual level | wall inside fluid | junction normal median / p95 (deg) | wall missed |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    const RenderBuffers reference_base = renderer.render(cam, 256, 256, paper, plan, true, threads);
    std::vector<PlotSeries> series(1);
    series[0].name = "clinical, fluid_pool";
    std::vector<PlotSeries> junction{{"clinical, fluid_pool", {}}, {"clinical, fluid_pool, the cleansed volume", {}}};
    for (const Knob& k : knobs) {
      (void)renderer.render(cam, 256, 256, k.q, plan, false, threads);  // warm the level cache and the caches
      const auto t0 = std::chrono::steady_clock::now();
      const RenderBuffers b = renderer.render(cam, 256, 256, k.q, plan, false, threads);
      const double ms = seconds(t0) * 1000;
      const Stats st = measure(ph, renderer, cam, b, reference_base, 2, threads);
      const double fluid = summarise(st.fluid).median;
      md += "| " + k.name + " | " + fmt("%.0f", ms) + " | " + fmt("%.3f", fluid) + " | " + fmt("%.3f", summarise(st.level).median) +
            " | " + fmt("%.2f %%", 100 * share(st.residual_level, st.level_pixels)) + " | " +
            fmt("%.2f %%", 100 * share(st.wall_in_fluid, st.level_pixels)) + " | " + fmt("%.1f", summarise(st.junction_normal).median) +
            " / " + fmt("%.1f", summarise(st.junction_normal).p95) + " | " + fmt("%.2f %%", 100 * share(st.wall_missed, st.wall_reachable)) + " |\n";
      series[0].points.push_back({ms, fluid, k.name});
      junction[0].points.push_back({ms, summarise(st.junction_normal).p95, k.name});
      std::printf("  knob %-14s %5.0f ms, median error under fluid %.3f mm\n", k.name.c_str(), ms, fluid);
      std::fflush(stdout);
    }
    // the cleansed volume's knob: how far from tagged material voxels may change (the band)
    series.push_back({"clinical, fluid_pool, the cleansed volume", {}});
    const RenderParams resolved = renderer.resolve(base);
    for (const double band : {CleanseParams::derive, 1.5, 2.5}) {
      const auto tc = std::chrono::steady_clock::now();
      const CleansedVolume<std::uint16_t> cv = cleansed_like_the_cli(ct, resolved, band, threads);
      const CleansingRenderer<std::uint16_t> cr(cv.volume, threads);
      const double once = seconds(tc);
      (void)render_cleansed_frame(renderer, cr, cam, 256, 256, resolved, plan, threads);
      const auto t0 = std::chrono::steady_clock::now();
      const RenderBuffers b = render_cleansed_frame(renderer, cr, cam, 256, 256, resolved, plan, threads);
      const double ms = seconds(t0) * 1000;
      const Stats st = measure(ph, renderer, cam, b, reference_base, 2, threads);
      const double fluid = summarise(st.fluid).median;
      const std::string name = "cleansed, band " + (std::isnan(band) ? fmt("%.2f", cv.band_mm) + " (derived)" : fmt("%.2f", band)) +
                               fmt(", %.1f s once", once);
      md += "| " + name + " | " + fmt("%.0f", ms) + " | " + fmt("%.3f", fluid) + " | " + fmt("%.3f", summarise(st.level).median) +
            " | " + fmt("%.2f %%", 100 * share(st.residual_level, st.level_pixels)) + " | " +
            fmt("%.2f %%", 100 * share(st.wall_in_fluid_truth, st.level_pixels)) + " (truth) | " +
            fmt("%.1f", summarise(st.junction_normal).median) + " / " + fmt("%.1f", summarise(st.junction_normal).p95) + " | " +
            fmt("%.2f %%", 100 * share(st.wall_missed, st.wall_reachable)) + " |\n";
      junction[1].points.push_back({ms, summarise(st.junction_normal).p95, "band " + fmt("%.2f", cv.band_mm)});
      series[1].points.push_back({ms, fluid, "band " + fmt("%.2f", cv.band_mm) + (std::isnan(band) ? " (derived)" : "")});
      std::printf("  knob %-30s %5.0f ms, median error under fluid %.3f mm\n", name.c_str(), ms, fluid);
      std::fflush(stdout);
    }
    write_text(out_dir / "images" / "cleansing-knobs.svg",
               svg_plot("cleansing on clinical: error against run time", "time per 256 x 256 frame (ms)",
                        "median surface error under fluid (mm)", series));
    write_text(out_dir / "images" / "cleansing-knobs-junction.svg",
               svg_plot("cleansing on clinical: junction normals against run time", "time per 256 x 256 frame (ms)",
                        "junction normal error, 95th percentile (deg)", junction));
    md += "\n![knobs](images/cleansing-knobs.svg)\n\n![junction normals against time](images/cleansing-knobs-junction.svg)\n";
  }
  md += "\n## Pictures at the fluid line (pose `grazing`, fisheye; baseline, paper's classifier, default, the cleansed "
        "volume)\n\n";
  for (const PresetResult& pr : all) {
    const std::string stem = "images/cleansing/" + pr.preset + "_grazing_";
    if (!std::filesystem::exists(out_dir / (stem + "baseline.png"))) continue;
    md += "`" + pr.preset + "`\n\n![](" + stem + "baseline.png) ![](" + stem + "paper.png) ![](" + stem + "cleansing.png) ![](" +
          stem + "cleansed.png)\n\n";
  }
  if (!quick) {
    md += "\n## The eye in the deepest pool (pose `in_fluid`, fisheye, default; where the pool is deep enough for it)\n\n"
          "The level seen from below: the wall in the air beyond it, not the level drawn as a wall (docs/cleansing.md, "
          "step 4).\n\n";
    for (const PresetResult& pr : all) {
      const std::string file = "images/cleansing/" + pr.preset + "_in_fluid_cleansing.png";
      if (std::filesystem::exists(out_dir / file)) md += "![" + pr.preset + "](" + file + ") ";
    }
    md += "\n";
  }
  write_text(out_dir / (quick ? "cleansing-report-quick.json" : "cleansing-report.json"), j.str() + "\n");
  write_text(out_dir / (quick ? "cleansing-report-quick.md" : "cleansing-report.md"), md);
  std::printf("wrote %s\n", (out_dir / (quick ? "cleansing-report-quick.md" : "cleansing-report.md")).string().c_str());
  return 0;
}

}  // namespace endocast::cli
