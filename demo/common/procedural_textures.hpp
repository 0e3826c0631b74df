#pragma once
// Textures the viewer makes itself (no third-party images; shared with the reports): a tileable vessel pattern for the
// tri-planar mucosa texture, and the k1-k2 lookup of the polyp enhancement.

#include <cstdint>
#include <vector>

namespace endocast::viewer {

/// A size x size grey image, 0 mucosa to 255 vessel centre; tileable (vessels wrap around).
/// The same seed gives the same bytes.
std::vector<std::uint8_t> vessel_texture(int size, std::uint64_t seed = 7);

/// A size x size weight image over (k1, k2) in [-range, range]^2 (k1 along x, k2 along y, both
/// in 1/mm): 255 where both principal curvatures exceed `min_curvature` (a polyp-like cap of
/// radius below 1 / min_curvature), fading to 0 at half of it, and the cap is round enough
/// (k2 / k1 above `min_roundness`, fading to 0 at 0.6 of it: ridges such as fold crests stay
/// plain; 0 turns the test off); 0 below the diagonal (k1 < k2 does not occur) and wherever
/// either curvature is negative.
std::vector<std::uint8_t> polyp_lookup(int size, float range, float min_curvature, float min_roundness);

/// The polyp enhancement's defaults: the viewer's settings start from them, and
/// `endocast report cleansing` measures the enhancement at them.
struct PolypLookupDefaults {
  static constexpr float curvature_per_mm = 0.1f;  ///< min_curvature of polyp_lookup()
  static constexpr float roundness = 0.5f;         ///< min_roundness of polyp_lookup()
};

}  // namespace endocast::viewer
