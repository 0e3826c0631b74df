#pragma once
/// @file intensity_check.hpp
/// @brief Does a volume look like CT in Hounsfield units? `check_ct_intensities` finds the air
/// peak and the share of air and bright voxels from the HU histogram and says, in words, what
/// looks wrong and what to do: air far from -1000 HU (an offset stored without rescale, such as
/// HU + 1024), no air lumen, no tagged fluid (from a `TaggingMeasurement` when one is given).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tagging.hpp"
#include "../volume.hpp"

namespace endocast {

/// What `check_ct_intensities` found.
struct IntensityCheck {
  double air_peak_hu = std::numeric_limits<double>::quiet_NaN();  ///< median of the voxels within 250 HU of the 5th percentile (10 HU bins)
  double air_share = 0;     ///< voxels below -400 HU
  double bright_share = 0;  ///< voxels above +200 HU (tagged fluid, bone, contrast)
  double dark_p5_hu = std::numeric_limits<double>::quiet_NaN();    ///< 5th percentile
  double bright_p95_hu = std::numeric_limits<double>::quiet_NaN();  ///< 95th percentile
  /// Suggested change of the rescale intercept that puts the air near -1000 HU (0 when it is
  /// there, or when the evidence is too weak to suggest one); snapped to the usual stored offset (intercept -1024) when within 100 HU of it.
  double suggested_intercept_shift = 0;
  std::vector<std::string> warnings;  ///< each: what looks wrong, and what to do
  [[nodiscard]] bool looks_like_ct() const noexcept { return warnings.empty(); }
};

/// The fewest voxels whose histogram earns a suggested rescale intercept.
inline constexpr std::uint64_t min_voxels_for_rescale_advice = 4096;

/// Checks the HU histogram of `volume` (see the file comment). Air (`air_peak_hu`)
/// is expected within -1100..-850 HU and over 500 HU below the 95th percentile, with at least
/// 0.2 % of the voxels below -400 HU: a dark population elsewhere is an offset (the warning
/// names the intercept that moves it to -1000, but only with strong evidence: at least
/// `min_voxels_for_rescale_advice` voxels, the dark population inside -4096..+6144 HU, and the
/// body's 95th percentile left within -200..3000 HU by the shift; otherwise it says why no advice
/// is given), none at all is "no air lumen"; with `tagging`, a measurement
/// that found no fluid adds a warning that cleansing has nothing to remove. NaN voxels are
/// skipped. Linear in the voxel count; every 4th voxel is read for volumes above 16 M voxels.
template <class V>
IntensityCheck check_ct_intensities(const V& volume, const TaggingMeasurement* tagging = nullptr) {
  const auto v = const_view(volume);
  IntensityCheck c;
  constexpr double lo = -4096, bin = 10;
  constexpr std::size_t bins = 1024;  // -4096 .. +6144 HU, the ends collect the rest
  std::vector<std::uint64_t> hist(bins, 0);
  const std::uint64_t n = v.voxel_count(), stride = n > (std::uint64_t{1} << 24) ? 4 : 1;
  std::uint64_t seen = 0, air = 0, bright = 0;
  for (std::uint64_t i = 0; i < n; i += stride) {
    const double hu = v.rescale().to_hu(double(v.data()[i]));
    if (std::isnan(hu)) continue;
    ++seen;
    air += hu < -400;
    bright += hu > 200;
    const double b = std::floor((hu - lo) / bin);
    ++hist[b < 0 ? 0 : b >= double(bins) ? bins - 1 : static_cast<std::size_t>(b)];
  }
  if (seen == 0) {
    c.warnings.push_back("every voxel is NaN: there is nothing to look at");
    return c;
  }
  c.air_share = double(air) / double(seen);
  c.bright_share = double(bright) / double(seen);
  // the darkest 5 %: its mode is the air of the lumen and around the body in any CT
  std::uint64_t acc = 0;
  std::size_t p5 = 0;
  const std::uint64_t five = std::max<std::uint64_t>(1, seen / 20);
  while (p5 + 1 < bins && (acc += hist[p5]) < five) ++p5;
  c.dark_p5_hu = lo + bin * (double(p5) + 0.5);
  // the dark population: up to 250 HU above the 5th percentile (its median, not its mode: many
  // scanners clamp air at -1024, which piles the lower tail of the noise into one bin)
  const std::size_t dark_end = std::min(bins, p5 + 26);
  std::uint64_t dark = 0, half = 0;
  for (std::size_t b = 0; b < dark_end; ++b) dark += hist[b];
  std::size_t median = 0;
  while (median + 1 < dark_end && (half += hist[median]) < dark / 2) ++median;
  c.air_peak_hu = lo + bin * (double(median) + 0.5);
  std::size_t p95 = p5;
  while (p95 + 1 < bins && acc + hist[p95 + 1] <= seen - five) acc += hist[++p95];
  c.bright_p95_hu = lo + bin * (double(p95) + 0.5);
  char buf[512];
  const bool dark_population = c.bright_p95_hu - c.air_peak_hu > 500;  // air apart from the body's tissue
  if (!(c.air_peak_hu >= -1100 && c.air_peak_hu <= -850) && dark_population) {
    // the usual stored offsets are 1024 and 1000 (air is -1000 +- noise): snap to them when near
    double intercept = v.rescale().intercept + (-1000.0 - c.air_peak_hu) * 1.0;
    if (std::abs(intercept + 1024) <= 100) intercept = -1024;
    else intercept = std::round(intercept / 10) * 10;
    const double shift = intercept - v.rescale().intercept;
    // advice that would corrupt data is worse than none: only a sizeable dark population inside
    // the histogram's range, whose shift leaves the body's tissue where CT puts it, earns one
    const double shifted_p95 = c.bright_p95_hu + shift;
    char why[160] = "";
    if (seen < min_voxels_for_rescale_advice)
      std::snprintf(why, sizeof why, "only %llu voxels, too few to tell", static_cast<unsigned long long>(seen));
    else if (p5 == 0 || median + 1 >= dark_end || median + 1 >= bins)
      std::snprintf(why, sizeof why, "they lie at the end of any CT range, beyond %.0f HU", c.air_peak_hu < 0 ? lo : lo + bin * bins);
    else if (!(shifted_p95 > -200 && shifted_p95 < 3000))
      std::snprintf(why, sizeof why, "moving them to -1000 HU would put the brightest 5 %% at %.0f HU, which is not CT either", shifted_p95);
    if (why[0] == 0) {
      c.suggested_intercept_shift = shift;
      std::snprintf(buf, sizeof buf,
                    "the darkest voxels (air) lie at %.0f HU, not near -1000 HU: the intensities do not look like CT in "
                    "HU (an offset stored without a rescale?); if air should be -1000, give --rescale-intercept %g",
                    c.air_peak_hu, intercept);
    } else {
      std::snprintf(buf, sizeof buf,
                    "the darkest voxels lie at %.0f HU, not near -1000 HU: the intensities do not look like CT in HU; "
                    "no rescale is suggested (%s): check the file's data type, rescale slope and intercept",
                    c.air_peak_hu, why);
    }
    c.warnings.emplace_back(buf);
  } else if (!dark_population || c.air_share < 0.002) {
    std::snprintf(buf, sizeof buf,
                  "no air lumen found: the darkest voxels lie at %.0f HU, %.3f %% of them below -400 HU (a distended "
                  "colon holds several percent); is this a CT colonography scan in HU?", c.air_peak_hu, 100.0 * c.air_share);
    c.warnings.emplace_back(buf);
  }
  if (tagging && tagging->fluid_voxels == 0 && tagging->levels.empty())
    c.warnings.emplace_back("no tagged fluid found: nothing is cleansed, the picture is the plain first surface "
                            "(what --baseline renders)");
  return c;
}

}  // namespace endocast
