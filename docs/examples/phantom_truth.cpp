// The phantom's ground truth: what it contains, and the exact answers that accuracy figures are
// measured against (material at a point, distance to the true mucosa).
#include <endocast/phantom/phantom.hpp>

#include <cstdio>

int main() {
  endocast::PhantomParams params;  // the default: 256^3 at 0.7 x 0.7 x 1.0 mm, seed 1
  const endocast::Phantom phantom(params);
  std::printf("centreline %.1f mm, %zu polyps, %zu stool blobs, %zu folds, %zu poses\n", phantom.centreline_length(),
              phantom.polyps().size(), phantom.stools().size(), phantom.folds().size(), phantom.poses().size());
  for (const endocast::Polyp& p : phantom.polyps())
    if (p.location == endocast::Polyp::Location::Fluid)
      std::printf("polyp under fluid: %s, %.1f mm across\n", p.kind == endocast::Polyp::Kind::Sessile ? "sessile" : "pedunculated",
                  p.diameter);
  const glm::dvec3 eye = phantom.poses().front().position;
  std::printf("at the first pose: %s, %.2f mm from the mucosa, %.2f mm above the fluid level\n",
              endocast::material_name(phantom.material(eye)), phantom.distance_to_mucosa(eye),
              phantom.height(eye) - phantom.fluid_level());
  double down = 0;  // walk down along gravity until the air ends
  while (down < 100 && phantom.material(eye + phantom.gravity() * down) == endocast::Material::Air) down += 0.25;
  std::printf("straight down, %s begins after %.2f mm\n", endocast::material_name(phantom.material(eye + phantom.gravity() * down)),
              down);
  return 0;
}
