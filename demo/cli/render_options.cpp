#include "render_options.hpp"

#include <limits>

#include <charconv>
#include <tuple>
#include <cmath>
#include <cstdio>
#include <vector>

#include <endocast/detail/text.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/png.hpp>
#include <endocast/render/camera_file.hpp>
#include <endocast/render/simple_shading.hpp>

namespace endocast::cli {

namespace {
// Every classifier and partial-volume knob: option name, help, and the field it sets.
struct Knob {
  const char* name;
  const char* help;
  double RenderParams::*field = nullptr;
  double TransitionParams::*classifier_field = nullptr;
};
const std::vector<Knob>& knobs() {
  static const std::vector<Knob> k{
      {"tissue-hu", "soft tissue HU for the half maximum (derived: histogram peak)", &RenderParams::tissue_hu},
      {"edge-width", "air-fluid edge 10-90 % rise, mm (derived: measured)", &RenderParams::edge_width_mm},
      {"wall-cap", "cap of the half maximum, HU (default 440)", &RenderParams::wall_cap_hu},
      {"pv-step", "partial-volume step, voxels (default 0.5)", &RenderParams::pv_step_voxels},
      {"tf-centre", "transfer function centre, HU (default 40)", &RenderParams::tf_centre_hu},
      {"tf-half-width", "transfer function half width, HU (default 250)", &RenderParams::tf_half_width_hu},
      {"tf-gradient-lo", "transfer function fades out from this gradient, HU/mm (derived)", &RenderParams::tf_gradient_lo},
      {"tf-gradient-hi", "... to this one (derived)", &RenderParams::tf_gradient_hi},
      {"tf-opacity", "opacity per mm at the transfer function's peak (default 2)", &RenderParams::tf_opacity_per_mm},
      {"full-opacity", "opacity that ends the partial-volume pass (default 0.95)", &RenderParams::full_opacity},
      {"mip-lo", "MIP cue low edge, HU (derived)", nullptr, &TransitionParams::mip_lo_hu},
      {"mip-hi", "MIP cue high edge, HU (derived)", nullptr, &TransitionParams::mip_hi_hu},
      {"mip-step", "spacing of the MIP samples, mm (derived: half the mean spacing)", nullptr, &TransitionParams::mip_step_mm},
      {"gradient-lo", "gradient cue low edge, HU/mm (derived)", nullptr, &TransitionParams::gradient_lo},
      {"gradient-hi", "gradient cue high edge, HU/mm (derived)", nullptr, &TransitionParams::gradient_hi},
      {"align-lo", "gravity cue low edge, dot(normal, up) (default 0.3)", nullptr, &TransitionParams::align_lo},
      {"align-hi", "gravity cue high edge (default 0.9)", nullptr, &TransitionParams::align_hi},
      {"w-gradient", "weight of the gradient cue, 0..1 (default 0.5)", nullptr, &TransitionParams::w_gradient},
      {"w-gravity", "weight of the gravity cue, 0..1 (default 0.5)", nullptr, &TransitionParams::w_gravity},
      {"level-tolerance", "levels: a hit this close to a level plane lies on it, voxels (default 1.5)", nullptr,
       &TransitionParams::level_tolerance_voxels},
      {"film-lo", "levels: on a level, fluid from a MIP above this, HU (derived)", nullptr, &TransitionParams::film_lo_hu},
      {"film-hi", "levels: ... ramping to this (derived)", nullptr, &TransitionParams::film_hi_hu},
      {"decide-lo", "levels: p below this becomes 0 (default 0.35)", nullptr, &TransitionParams::decide_lo},
      {"decide-hi", "levels: p above this becomes 1 (default 0.65)", nullptr, &TransitionParams::decide_hi}};
  return k;
}
}  // namespace

const std::set<std::string>& classifier_option_names() {
  static const std::set<std::string> o = [] {
    std::set<std::string> names{"iso", "second-iso", "n", "k", "subsamples", "classifier"};
    for (const auto& n : gravity_option_names()) names.insert(n);
    for (const Knob& k : knobs()) names.insert(k.name);
    return names;
  }();
  return o;
}

const std::set<std::string>& render_option_names() {
  static const std::set<std::string> o = [] {
    std::set<std::string> names{"pose", "eye", "look", "look-at", "up", "fov", "size-px", "step", "refine",
                                "refine-steps", "on-centreline", "camera"};
    for (const auto& n : centreline_option_names()) names.insert(n);
    for (const auto& n : classifier_option_names()) names.insert(n);
    return names;
  }();
  return o;
}

std::string classifier_options_help() {
  std::string h = R"(Cleansing (defaults derived from the volume where marked; docs/cleansing.md):
  --classifier C       levels (default: fluid levels found once per volume, decided) or paper
                       (the paper's fixed cues and thresholds, blended)
  --iso HU             first surface threshold (derived: half way from air to tissue)
  --second-iso HU      fluid-tissue threshold (derived from the pools' 10th percentile)
  --no-half-maximum    keep the second surface at --second-iso (no half-maximum refinement)
  --no-junction-normals  at a fluid line, keep the field's gradient as the normal (render only;
                       the default takes the level edge's own gradient off, docs/cleansing.md)
  --n N                MIP samples behind the surface (default 5)
  --k K                partial-volume steps at normal incidence (default 12)
  --subsamples N       linear sub-samples between tricubic ones (default 4)
)";
  for (const Knob& k : knobs()) {
    std::string line = std::string("  --") + k.name + " V";
    line.resize(std::max<std::size_t>(line.size() + 1, 23), ' ');
    h += line + k.help + "\n";
  }
  return h + "\n" + gravity_options_help();  // a heading of its own, after the cleansing's
}

RenderParams classifier_params(const Arguments& args, const Input& in) {
  RenderParams r;
  r.gravity = input_gravity(args, in);
  apply_classifier_options(args, r);
  validate_options(r);
  return r;
}

void apply_classifier_options(const Arguments& args, RenderParams& q) {
  const std::string mode = args.text("classifier", "levels");
  if (mode != "levels" && mode != "paper") throw UsageError("--classifier must be levels or paper, got '" + mode + "'");
  if (mode == "paper") {
    const glm::dvec3 g = q.gravity;
    q = RenderParams::paper();
    q.gravity = g;
  }
  q.iso_hu = args.number("iso", q.iso_hu);
  q.second_iso_hu = args.number("second-iso", q.second_iso_hu);
  if (args.has("no-half-maximum")) q.half_maximum_wall = false;
  if (args.has("no-junction-normals")) q.junction_normals = false;
  q.classifier.mip_samples = static_cast<int>(args.integer("n", q.classifier.mip_samples, 1, 64));
  q.k = static_cast<int>(args.integer("k", q.k, 0, 256));
  q.subsamples = static_cast<int>(args.integer("subsamples", q.subsamples, 0, 64));
  for (const Knob& k : knobs()) {
    if (!args.has(k.name)) continue;
    double& field = k.field ? q.*(k.field) : q.classifier.*(k.classifier_field);
    field = args.number(k.name, field);
  }
}

std::string describe_params(const RenderParams& q) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "classifier %s; iso %.0f HU, second iso %.0f HU%s, tissue %.0f HU, edge width %.2f mm; MIP %d x %.2f mm, "
                "edges %.0f..%.0f HU; gradient edges %.0f..%.0f HU/mm; gravity cue %.2f..%.2f; weights %.2f, %.2f; "
                "level tolerance %.2f voxels, film %.0f..%.0f HU, decided over %.2f..%.2f; transfer function %.0f +- %.0f HU, "
                "gradient %.0f..%.0f HU/mm; k %d, %d sub-samples",
                q.classifier.mode == ClassifierMode::Levels ? "levels" : "paper", q.iso_hu, q.second_iso_hu,
                q.half_maximum_wall ? " (then the half maximum)" : "", q.tissue_hu, q.edge_width_mm,
                q.classifier.mip_samples, q.classifier.mip_step_mm, q.classifier.mip_lo_hu, q.classifier.mip_hi_hu,
                q.classifier.gradient_lo, q.classifier.gradient_hi, q.classifier.align_lo, q.classifier.align_hi,
                q.classifier.w_gradient, q.classifier.w_gravity, q.classifier.level_tolerance_voxels, q.classifier.film_lo_hu,
                q.classifier.film_hi_hu, q.classifier.decide_lo, q.classifier.decide_hi, q.tf_centre_hu, q.tf_half_width_hu,
                q.tf_gradient_lo, q.tf_gradient_hi, q.k, q.subsamples);
  return buf;
}

const char* render_options_help() {
  return R"(Camera and ray program:
  --pose N             the phantom's evaluation pose N (default 0); needs --phantom
  --eye X,Y,Z          or: the eye in world mm ...
  --look X,Y,Z         ... the view direction (or --look-at X,Y,Z: a point to look at) ...
  --up X,Y,Z           ... and up (default: against gravity, so fluid lies at the bottom)
  --on-centreline F    or: on the lumen's centreline (any volume), at fraction F (0..1) of its
                       longest segment, looking along it, up against gravity (the centreline
                       options of `endocast centreline --help` apply)
  --camera FILE.json   or: the camera a --save-camera wrote (eye, look, up, field of view,
                       lens; --fov and --pinhole given as well replace the file's)
  --pinhole            pinhole instead of the fisheye (equidistant) lens
  --fov DEG            field of view (default 120)
  --size-px WxH        image size (default 512x512)
  --step VOXELS        march step (default 0.5)
  --refine M           bisection (default) or illinois
  --refine-steps N     refinement steps (default 10)
  --no-curvature       leave out k1, k2 (no Hessian); --baseline leaves them out unless
                       --curvature is given
)";
}

std::pair<std::uint32_t, std::uint32_t> size_px_option(const Arguments& args, std::uint32_t width, std::uint32_t height) {
  if (!args.has("size-px")) return {width, height};
  const std::string t = args.text("size-px");
  const auto x = t.find('x');
  unsigned long w = 0, h = 0;
  const auto parse = [](const std::string& part, unsigned long& v) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    return ec == std::errc() && end == part.data() + part.size();
  };
  if (x == std::string::npos || !parse(t.substr(0, x), w) || !parse(t.substr(x + 1), h))
    throw UsageError("--size-px expects WxH, got '" + t + "'");
  if (w == 0 || h == 0 || w > 8192 || h > 8192) throw UsageError("--size-px must be 1..8192 each, got '" + t + "'");
  return {std::uint32_t(w), std::uint32_t(h)};
}

RenderSetup render_setup(const Arguments& args, const Input& in) {
  RenderSetup s;
  std::tie(s.width, s.height) = size_px_option(args, s.width, s.height);
  Camera& c = s.camera;
  c.model = args.has("pinhole") ? Camera::Model::Pinhole : Camera::Model::Fisheye;
  c.fov_degrees = args.number("fov", 120.0);
  const glm::dvec3 gravity = input_gravity(args, in);
  if (args.has("camera")) {
    if (args.has("eye") || args.has("pose") || args.has("on-centreline"))
      throw UsageError("give one of --camera, --on-centreline, --eye/--look and --pose");
    c = read_camera_json(args.text("camera"));
    if (args.has("pinhole")) c.model = Camera::Model::Pinhole;
    if (args.has("fov")) c.fov_degrees = args.number("fov", c.fov_degrees);
  } else if (args.has("on-centreline")) {
    if (args.has("eye") || args.has("pose")) throw UsageError("give one of --camera, --on-centreline, --eye/--look and --pose");
    const double f = args.number("on-centreline", 0.5);
    if (!(f >= 0 && f <= 1)) throw UsageError("--on-centreline takes a fraction 0..1 of the longest segment");
    const Centreline line = input_centreline(args, in);
    if (line.segments.empty()) throw Error(in.name, "no colon lumen found for --on-centreline: " + line.note);
    const auto [eye, along] = line.segments.front().at(f);
    c.eye = eye, c.direction = along;
    c.up = up_against_gravity(gravity, along);
    std::printf("camera: on the centreline at %.2f of %.1f mm: eye (%.1f, %.1f, %.1f), looking (%.3f, %.3f, %.3f)\n", f,
                line.segments.front().length_mm, eye.x, eye.y, eye.z, along.x, along.y, along.z);
  } else if (args.has("eye")) {
    if (args.has("pose")) throw UsageError("give either --pose or --eye, not both");
    if (args.has("look") == args.has("look-at")) throw UsageError("--eye needs --look (a direction) or --look-at (a point)");
    c.eye = args.vec3("eye", {0, 0, 0});
    c.direction = args.has("look") ? args.vec3("look", {0, 0, 1}) : args.vec3("look-at", {0, 0, 1}) - c.eye;
    // fluid at the bottom of the picture unless told otherwise
    c.up = args.has("up") ? args.vec3("up", {0, 1, 0}) : up_against_gravity(gravity, c.direction);
  } else {
    if (!in.phantom)
      throw UsageError("give the camera with --on-centreline F, --eye X,Y,Z --look X,Y,Z or --camera FILE.json (or use "
                       "--phantom and --pose N)");
    const auto& poses = in.phantom->poses();
    const auto n = args.integer("pose", 0, 0, static_cast<std::int64_t>(poses.size()) - 1);
    const CameraPose& pose = poses[static_cast<std::size_t>(n)];
    c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  }
  validate_options(c);
  const Geometry& g = geometry(in.volume);
  if (!g.contains_index(g.world_to_index(c.eye)))
    throw Error("camera", "the eye (" + detail::format_double(c.eye.x) + ", " + detail::format_double(c.eye.y) + ", " +
                              detail::format_double(c.eye.z) + ") mm lies outside the volume; put it inside the colon");
  RenderParams& q = s.params;
  q.gravity = gravity;
  apply_classifier_options(args, q);
  q.step_voxels = args.number("step", q.step_voxels);
  const std::string refine = args.text("refine", "bisection");
  if (refine != "bisection" && refine != "illinois") throw UsageError("--refine must be bisection or illinois");
  q.refinement = refine == "illinois" ? Refinement::Illinois : Refinement::Bisection;
  q.refine_steps = static_cast<int>(args.integer("refine-steps", q.refine_steps, 0, 60));
  validate_options(q);
  return s;
}

void write_buffers(const std::filesystem::path& dir, const RenderBuffers& b, const Camera& camera) {
  const std::uint32_t w = b.width, h = b.height;
  auto png = [&](const std::string& name, const Image8& img) { write_png(dir / (name + ".png"), img.width, img.height, img.channels, img.pixels.data()); };
  // the raw buffers in pixel units; NaN where the ray met no surface (docs/cli.md lists them)
  constexpr float none = std::numeric_limits<float>::quiet_NaN();
  auto hit = [&](std::size_t i) { return std::isfinite(b.depth[i]) && b.depth[i] > 0; };
  auto nrrd = [&](const std::string& name, const std::vector<float>& v, const std::string& content) {
    std::vector<float> out(v);
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!hit(i)) out[i] = none;
    write_nrrd_image(dir / (name + ".nrrd"), w, h, 1, out.data(), content);
  };
  auto nrrd3 = [&](const std::string& name, const std::vector<glm::vec3>& v, const std::string& content) {
    std::vector<float> out(3 * v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int k = 0; k < 3; ++k) out[3 * i + std::size_t(k)] = hit(i) ? v[i][k] : none;
    write_nrrd_image(dir / (name + ".nrrd"), w, h, 3, out.data(), content);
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
  png("transition", buffer_image(transition, w, h, 0, 6));
  nrrd("high_intensity", b.high_intensity, "1 where the first surface was taken for a partial-volume layer");
  nrrd("reconstructed", b.reconstructed, "1 where the wall shown lies under tagged material");
  nrrd("initial_depth", b.initial_depth, "mm from the eye to the first iso-surface");
  nrrd("depth", b.depth, "mm from the eye to the surface shown");
  nrrd("fluid_depth", b.fluid_depth, "mm of tagged material passed");
  nrrd("p", b.p, "probability that the first hit is a partial-volume layer");
  nrrd("k1", b.k1, "first principal curvature, 1/mm");
  nrrd("k2", b.k2, "second principal curvature, 1/mm");
  // the transition code is defined for every pixel (0: the ray met no surface)
  write_nrrd_image(dir / "transition.nrrd", w, h, 1, transition.data(), "transition code (cleansing_renderer.hpp), 0 no surface");
  nrrd3("normal", b.normal, "unit surface normal, world (LPS)");
  nrrd3("position", b.position, "surface point, world mm (LPS)");
}

}  // namespace endocast::cli
