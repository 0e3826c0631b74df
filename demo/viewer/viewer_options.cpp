#include "viewer_options.hpp"

#include "input.hpp"

#include <endocast/detail/text.hpp>
#include <endocast/render/camera_file.hpp>

#include <charconv>

namespace endocast::viewer {

const char* usage() {
  return R"(Usage: endocast-viewer [FILE | --phantom [phantom options]] [options]

Flies through a CT colonography volume with the real-time cleansing renderer (GPU ray program,
deferred shading). Without FILE it opens the built-in phantom at evaluation pose 0.

Options:
  --pose N               start at the phantom's evaluation pose N
  --eye X,Y,Z --look X,Y,Z [--up X,Y,Z]   or start here (world mm), looking along --look
                         (up: against gravity unless given, so fluid lies at the bottom)
  --look-at X,Y,Z        ... or towards this point (world mm), as VTK's and Slicer's focal point
  --camera FILE.json     or start with the camera a `render` or --save-camera wrote (eye, look,
                         up, field of view, lens)
  --size WxH             window (or picture) size in pixels (default 1024x768)
  --settings FILE        settings file (default $XDG_CONFIG_HOME/endocast/viewer.conf or
                         ~/.config/endocast/viewer.conf); saved on exit in interactive use
  --no-settings          neither read nor write a settings file
  --set NAME=VALUE       change one setting (repeatable), after the file; names as in the file
  --screenshot FILE.png  render --frames N frames, write the picture (no GUI) and exit
  --frames N             frames before the screenshot (default 1)
  --save-camera FILE     with --screenshot: also the last frame's camera (JSON)
  --with-gui             the screenshot shows the GUI and the timings too
  --fly                  start the automatic flight along the centreline (the phantom's, or the
                         one found in a file's lumen)
  --coverage             track what the frames show of the wall (wall_coverage.hpp's rule) and
                         tint the wall not yet seen (builds the wall mesh first: seconds on a
                         whole colon); key U then visits the next unseen patch
  --visit-unseen N       scripted: after the frames, fly to the next unseen patch N times
                         (implies --coverage)
  --polyps               find the polyp candidates (as `endocast polyps`: seconds on a whole
                         colon), mark them in the picture and list them in the GUI, where a
                         click flies to one and the reader accepts or rejects it
  --visit-polyp N        scripted (--headless): after the frames, fly to candidate N (1: the
                         best scored; implies --polyps)
  --accept N, --reject N scripted (--headless): record the verdict on candidate N (repeatable;
                         implies --polyps) in the findings file
  --findings FILE        where the verdicts go (default beside the scan: FILE.findings.json,
                         for the phantom phantom.findings.json in the current directory)
  --buffers DIR          with --screenshot: also DIR/surface.png, fluid.png, reconstructed.png,
                         polyp.png and mpr.png, masks of where each effect may change the picture
  --headless             no window: render through EGL (needs --screenshot)
  --phantom-size N|XxYxZ the phantom's voxels
  --patient-position P   supine, prone, left-decubitus, right-decubitus or DICOM's HFS, FFS,
                         HFP, ... (default: what the file states, else supine with a warning)
  --gravity X,Y,Z        gravity itself, world frame LPS (overrides --patient-position)
  The phantom options of `endocast phantom --help` (--spacing, --phantom-seed, --noise, ...) apply.

Keys: W/S forward/back, A/D left/right, R/F up/down, right mouse button drag to look, wheel for
speed, Space starts or stops the flight along the centreline (antegrade to the caecum, then back
to the rectum: it turns round at either end), B flies the other way, N next pose, Home back to the
pose, U flies to the next unseen patch of the wall (tracking what is seen from then on), C to
the next polyp candidate (finding them first), 0-9
buffer views, G hides the GUI, T the timings, P writes a screenshot (endocast-N.png, and its camera
as endocast-N.camera.json), Esc quits.
)";
}

namespace {
glm::dvec3 parse_vec3(const std::string& name, const std::string& text) {
  glm::dvec3 v(0.0);
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int k = 0; k < 3; ++k) {
    const auto r = std::from_chars(p, end, v[k]);
    if (r.ec != std::errc() || (k < 2 && (r.ptr == end || *r.ptr != ','))) throw cli::UsageError("--" + name + " expects X,Y,Z, got '" + text + "'");
    p = r.ptr + (k < 2 ? 1 : 0);
  }
  if (p != end) throw cli::UsageError("--" + name + " expects X,Y,Z, got '" + text + "'");
  return v;
}
}  // namespace

Options parse_options(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) {
    if (i + 1 >= argc) throw cli::UsageError(std::string(argv[i]) + " needs a value");
    return std::string(argv[++i]);
  };
  auto integer = [&](const std::string& name, const std::string& text, long lo, long hi) {
    long v = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || v < lo || v > hi)
      throw cli::UsageError("--" + name + " expects an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + text + "'");
    return v;
  };
  bool have_input = false, camera_file = false;
  int camera_options = 0;  // --eye, --look, --look-at, --up
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") o.help = true;
    else if (a == "--pose") o.start.pose = int(integer("pose", value(i), 0, 1000));
    else if (a == "--eye") o.start.eye = parse_vec3("eye", value(i)), ++camera_options;
    else if (a == "--look") o.start.look = parse_vec3("look", value(i)), ++camera_options;
    else if (a == "--look-at") o.start.look_at = parse_vec3("look-at", value(i)), ++camera_options;
    else if (a == "--up") o.start.up = parse_vec3("up", value(i)), ++camera_options;
    else if (a == "--camera") {
      if (camera_file) throw cli::UsageError("--camera is given twice");
      const Camera c = read_camera_json(value(i));
      camera_file = true;
      o.start.eye = c.eye, o.start.look = c.direction, o.start.up = c.up;
      // the file's lens first: a --set given as well wins
      o.overrides.insert(o.overrides.begin(), {std::string("fisheye=") + (c.model == Camera::Model::Fisheye ? "1" : "0"),
                                               "fov_degrees=" + detail::format_double(c.fov_degrees)});
    } else if (a == "--save-camera") o.save_camera = value(i);
    else if (a == "--size") {
      const std::string t = value(i);
      const auto x = t.find('x');
      if (x == std::string::npos) throw cli::UsageError("--size expects the window's WxH, got '" + t + "' (the phantom's size is --phantom-size)");
      o.width = std::uint32_t(integer("size", t.substr(0, x), 16, 8192));
      o.height = std::uint32_t(integer("size", t.substr(x + 1), 16, 8192));
    } else if (a == "--settings") o.settings_file = value(i);
    else if (a == "--no-settings") o.no_settings = true;
    else if (a == "--set") o.overrides.push_back(value(i));
    else if (a == "--screenshot") o.screenshot = value(i);
    else if (a == "--frames") o.frames = int(integer("frames", value(i), 1, 100000));
    else if (a == "--headless") o.headless = true;
    else if (a == "--with-gui") o.with_gui = true;
    else if (a == "--fly") o.fly = true;
    else if (a == "--coverage") o.coverage = true;
    else if (a == "--visit-unseen") o.visit_unseen = int(integer("visit-unseen", value(i), 0, 10000)), o.coverage = true;
    else if (a == "--buffers") o.buffers_dir = value(i);
    else if (a == "--polyps") o.polyps = true;
    else if (a == "--visit-polyp") o.visit_polyp = int(integer("visit-polyp", value(i), 1, 100000)), o.polyps = true;
    else if (a == "--accept" || a == "--reject")
      o.verdicts.emplace_back(int(integer(a.substr(2), value(i), 1, 100000)), a == "--accept"), o.polyps = true;
    else if (a == "--findings") o.findings = value(i);
    else if (a.rfind("--", 0) == 0 && (cli::input_options().count(a.substr(2)) || cli::gravity_option_names().count(a.substr(2)))) {
      o.input_args.insert(o.input_args.end(), {a, value(i)});
    } else if (a.rfind("--", 0) == 0 && !cli::input_flags().count(a.substr(2))) {
      throw cli::UsageError("unknown option " + a);
    } else {
      if (a.rfind("--", 0) != 0 || a == "--phantom") have_input = true;
      o.input_args.push_back(a);
    }
  }
  if (!have_input) o.input_args.insert(o.input_args.begin(), "--phantom");
  if (o.headless && o.screenshot.empty()) throw cli::UsageError("--headless needs --screenshot FILE.png (there is no window to look at)");
  if (o.visit_unseen > 0 && o.screenshot.empty()) throw cli::UsageError("--visit-unseen needs --screenshot");
  if ((o.visit_polyp > 0 || !o.verdicts.empty()) && o.screenshot.empty())
    throw cli::UsageError("--visit-polyp, --accept and --reject need --screenshot");
  if ((o.visit_polyp > 0 || !o.verdicts.empty()) && !o.headless)
    throw cli::UsageError("--visit-polyp, --accept and --reject are scripted: they need --headless (in a window, the GUI's list does it)");
  if (!o.buffers_dir.empty() && o.screenshot.empty()) throw cli::UsageError("--buffers needs --screenshot");
  if (o.with_gui && (o.screenshot.empty() || o.headless)) throw cli::UsageError("--with-gui needs --screenshot and a window");
  if (o.start.look && o.start.look_at) throw cli::UsageError("give either --look (a direction) or --look-at (a point)");
  if (o.start.eye.has_value() != (o.start.look.has_value() || o.start.look_at.has_value()))
    throw cli::UsageError("--eye and --look (or --look-at) go together");
  if (o.start.eye && o.start.pose) throw cli::UsageError("give either --pose or --eye/--look");
  if (camera_file && (o.start.pose || camera_options > 0))
    throw cli::UsageError("--camera gives the eye, look and up: not with --pose, --eye, --look, --look-at or --up");
  if (!o.save_camera.empty() && o.screenshot.empty()) throw cli::UsageError("--save-camera needs --screenshot (P in a window writes one beside each screenshot)");
  return o;
}

}  // namespace endocast::viewer
