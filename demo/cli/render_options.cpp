#include "render_options.hpp"

#include <charconv>
#include <cmath>

#include <endocast/io/nrrd.hpp>
#include <endocast/io/png.hpp>
#include <endocast/simple_shading.hpp>

namespace endocast::cli {

const std::set<std::string>& render_option_names() {
  static const std::set<std::string> o{"pose", "eye", "look", "up", "fov", "size-px", "iso", "second-iso", "step",
                                       "refine", "refine-steps", "n", "k", "subsamples"};
  return o;
}

const char* render_options_help() {
  return R"(Camera and ray program:
  --pose N             the phantom's evaluation pose N (default 0); needs --phantom
  --eye X,Y,Z          or: the eye in world mm ...
  --look X,Y,Z         ... the view direction ...
  --up X,Y,Z           ... and up (default 0,1,0)
  --pinhole            pinhole instead of the fisheye (equidistant) lens
  --fov DEG            field of view (default 120)
  --size-px WxH        image size (default 512x512)
  --iso HU             first surface threshold (default -500)
  --second-iso HU      fluid-tissue threshold (default 300)
  --step VOXELS        march step (default 0.5)
  --refine M           bisection (default) or illinois
  --refine-steps N     refinement steps (default 10)
  --n N                MIP samples behind the surface (default 5)
  --k K                partial-volume steps at normal incidence (default 12)
  --subsamples N       linear sub-samples between tricubic ones (default 4)
  --no-curvature       leave out k1, k2 (no Hessian)
)";
}

RenderSetup render_setup(const Arguments& args, const Input& in) {
  RenderSetup s;
  if (args.has("size-px")) {
    const std::string t = args.text("size-px");
    const auto x = t.find('x');
    unsigned long w = 0, h = 0;
    const auto parse = [](const std::string& part, unsigned long& v) {
      const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
      return ec == std::errc() && end == part.data() + part.size();
    };
    if (x == std::string::npos || !parse(t.substr(0, x), w) || !parse(t.substr(x + 1), h))
      throw UsageError("--size-px expects WxH, got '" + t + "'");
    s.width = static_cast<std::uint32_t>(std::min(w, 100000ul));
    s.height = static_cast<std::uint32_t>(std::min(h, 100000ul));
  }
  if (s.width == 0 || s.height == 0 || s.width > 8192 || s.height > 8192) throw UsageError("--size-px must be 1..8192 each");
  Camera& c = s.camera;
  c.model = args.has("pinhole") ? Camera::Model::Pinhole : Camera::Model::Fisheye;
  c.fov_degrees = args.number("fov", 120.0);
  if (args.has("eye")) {
    if (!args.has("look")) throw UsageError("--eye needs --look");
    c.eye = args.vec3("eye", {0, 0, 0});
    c.direction = args.vec3("look", {0, 0, 1});
    c.up = args.vec3("up", {0, 1, 0});
  } else {
    if (!in.phantom) throw UsageError("give the camera with --eye X,Y,Z --look X,Y,Z (or use --phantom and --pose N)");
    const auto& poses = in.phantom->poses();
    const auto n = args.integer("pose", 0, 0, static_cast<std::int64_t>(poses.size()) - 1);
    const CameraPose& pose = poses[static_cast<std::size_t>(n)];
    c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  }
  try {
    c.validate();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  const Geometry& g = geometry(in.volume);
  if (!g.contains_index(g.world_to_index(c.eye)))
    throw Error("camera", "the eye (" + std::to_string(c.eye.x) + ", " + std::to_string(c.eye.y) + ", " +
                              std::to_string(c.eye.z) + ") mm lies outside the volume; put it inside the colon");
  RenderParams& q = s.params;
  q.iso_hu = args.number("iso", q.iso_hu);
  q.second_iso_hu = args.number("second-iso", q.second_iso_hu);
  q.step_voxels = args.number("step", q.step_voxels);
  const std::string refine = args.text("refine", "bisection");
  if (refine != "bisection" && refine != "illinois") throw UsageError("--refine must be bisection or illinois");
  q.refinement = refine == "illinois" ? Refinement::Illinois : Refinement::Bisection;
  q.refine_steps = static_cast<int>(args.integer("refine-steps", q.refine_steps, 0, 60));
  q.classifier.mip_samples = static_cast<int>(args.integer("n", q.classifier.mip_samples, 1, 64));
  q.k = static_cast<int>(args.integer("k", q.k, 0, 256));
  q.subsamples = static_cast<int>(args.integer("subsamples", q.subsamples, 0, 64));
  if (in.phantom) q.gravity = in.phantom->gravity();
  try {
    q.validate();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  return s;
}

void write_buffers(const std::filesystem::path& dir, const RenderBuffers& b, const Camera& camera) {
  const std::uint32_t w = b.width, h = b.height;
  auto png = [&](const std::string& name, const Image8& img) { write_png(dir / (name + ".png"), img.width, img.height, img.channels, img.pixels.data()); };
  auto nrrd = [&](const std::string& name, const std::vector<float>& v) {
    Geometry g;
    g.size = {w, h, 1};
    Volume<float> out(g);
    std::copy(v.begin(), v.end(), out.data());
    write_nrrd(dir / (name + ".nrrd"), out);
  };
  auto nrrd3 = [&](const std::string& name, const std::vector<glm::vec3>& v) {
    for (int k = 0; k < 3; ++k) {
      std::vector<float> c(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) c[i] = v[i][k];
      nrrd(name + "_" + "xyz"[k], c);
    }
  };
  float dmax = 1;
  for (float d : b.depth) if (std::isfinite(d)) dmax = std::max(dmax, d);
  png("shaded", shade(b, camera));
  png("high_intensity", buffer_image(b.high_intensity, w, h, 0, 1));
  png("reconstructed", buffer_image(b.reconstructed, w, h, 0, 1));
  png("initial_depth", buffer_image(b.initial_depth, w, h, 0, dmax));
  png("depth", buffer_image(b.depth, w, h, 0, dmax));
  png("fluid_depth", buffer_image(b.fluid_depth, w, h, 0, 30));
  png("p", buffer_image(b.p, w, h, 0, 1));
  png("k1", buffer_image(b.k1, w, h, -0.3f, 0.3f));
  png("k2", buffer_image(b.k2, w, h, -0.3f, 0.3f));
  png("normal", buffer_image(b.normal, w, h, glm::vec3(-1), glm::vec3(1)));
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (std::size_t i = 0; i < b.position.size(); ++i)
    if (std::isfinite(b.depth[i])) lo = glm::min(lo, b.position[i]), hi = glm::max(hi, b.position[i]);
  png("position", buffer_image(b.position, w, h, lo, glm::max(hi, lo + 1.0f)));
  std::vector<float> transition(b.transition.begin(), b.transition.end());
  png("transition", buffer_image(transition, w, h, 0, 5));
  for (const auto& [name, v] : {std::pair{"high_intensity", &b.high_intensity}, {"reconstructed", &b.reconstructed},
                                {"initial_depth", &b.initial_depth}, {"depth", &b.depth}, {"fluid_depth", &b.fluid_depth},
                                {"p", &b.p}, {"k1", &b.k1}, {"k2", &b.k2}})
    nrrd(name, *v);
  nrrd("transition", transition);
  nrrd3("normal", b.normal);
  nrrd3("position", b.position);
}

}  // namespace endocast::cli
