// The Python module `endocast._endocast` (pybind11): volumes as NumPy views without a copy, the
// phantom with its ground truth, the CPU renderer's buffers as named NumPy arrays, the
// centreline; endocast::Error raised as endocast.Error. The GIL is released while C++ works.
// docs/python.md is the guide; python/endocast/__init__.py the Python side.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/analysis/intensity_check.hpp>
#include <endocast/analysis/tagging.hpp>
#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/mesh/polyp_candidates.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/mesh/wall_coverage.hpp>
#if ENDOCAST_PYTHON_WITH_OPENMESH
#include <endocast/mesh/mesh_export.hpp>
#endif
#if ENDOCAST_PYTHON_WITH_DICOM
#include <endocast/io/dicom.hpp>
#endif
#include <endocast/io/volume_file.hpp>
#include <endocast/patient_frame.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/camera.hpp>
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/render/simple_shading.hpp>
#if ENDOCAST_PYTHON_WITH_GL
#include <endocast/render/gl/gpu_renderer.hpp>
#include <endocast/render/gl/headless_context.hpp>
#endif
#include <endocast/io/png.hpp>

namespace py = pybind11;
using namespace endocast;

namespace {

using Vec3 = std::array<double, 3>;
glm::dvec3 vec(const Vec3& v) { return {v[0], v[1], v[2]}; }
Vec3 arr(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// A volume shared between C++ and the NumPy arrays that view it.
struct PyVolume {
  std::shared_ptr<AnyVolume> v;
  const Geometry& geometry() const { return endocast::geometry(*v); }
};

py::dtype dtype_of(const AnyVolume& v) {
  return std::visit([](const auto& vol) { return py::dtype::of<typename std::decay_t<decltype(vol)>::value_type>(); }, v);
}

// The voxels as an array (z, y, x) over the volume's own memory, alive as long as `owner`.
py::array voxel_view(const PyVolume& self, py::handle owner) {
  return std::visit(
      [&](auto& vol) {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        const glm::u64vec3 n = vol.geometry().size;
        const std::vector<py::ssize_t> shape{py::ssize_t(n.z), py::ssize_t(n.y), py::ssize_t(n.x)};
        const std::vector<py::ssize_t> strides{py::ssize_t(n.x * n.y * sizeof(T)), py::ssize_t(n.x * sizeof(T)),
                                               py::ssize_t(sizeof(T))};
        return py::array(py::dtype::of<T>(), shape, strides, vol.data(), owner);
      },
      *self.v);
}

template <class T>
AnyVolume volume_from(const py::array& a, const Geometry& g, Rescale r) {
  const auto c = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!c) throw Error("from_array", "the array cannot be read as " + std::string(py::str(py::dtype::of<T>())));
  Volume<T> v(g, r);
  std::memcpy(v.data(), c.data(), std::size_t(v.voxel_count()) * sizeof(T));
  return AnyVolume(std::move(v));
}

PyVolume from_array(const py::array& a, const Vec3& spacing, const Vec3& origin, const std::optional<py::array_t<double>>& direction,
                    double slope, double intercept, const std::optional<std::string>& patient_position) {
  if (a.ndim() != 3) throw Error("from_array", "the array must be 3D (z, y, x), not " + std::to_string(a.ndim()) + "D");
  Geometry g;
  g.size = {std::uint64_t(a.shape(2)), std::uint64_t(a.shape(1)), std::uint64_t(a.shape(0))};
  if (g.size.x == 0 || g.size.y == 0 || g.size.z == 0) throw Error("from_array", "the array is empty");
  g.spacing = vec(spacing);
  for (int k = 0; k < 3; ++k)
    if (!(g.spacing[k] > 0) || !std::isfinite(g.spacing[k])) throw Error("from_array", "the spacing must be positive and finite");
  g.origin = vec(origin);
  if (direction) {
    const auto d = direction->unchecked<2>();
    if (direction->ndim() != 2 || d.shape(0) != 3 || d.shape(1) != 3) throw Error("from_array", "direction must be 3 x 3");
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row) g.direction[col][row] = d(row, col);  // columns: the index axes
  }
  g.space = lps_space;
  if (patient_position) g.patient_position = patient_position_or_throw(*patient_position, "from_array");
  if (!(slope != 0) || !std::isfinite(slope) || !std::isfinite(intercept)) throw Error("from_array", "the rescale must be finite, its slope non-zero");
  const Rescale r{slope, intercept};
  const py::dtype t = a.dtype();
  PyVolume out;
  if (t.is(py::dtype::of<std::uint8_t>())) out.v = std::make_shared<AnyVolume>(volume_from<std::uint8_t>(a, g, r));
  else if (t.is(py::dtype::of<std::int16_t>())) out.v = std::make_shared<AnyVolume>(volume_from<std::int16_t>(a, g, r));
  else if (t.is(py::dtype::of<std::uint16_t>())) out.v = std::make_shared<AnyVolume>(volume_from<std::uint16_t>(a, g, r));
  else out.v = std::make_shared<AnyVolume>(volume_from<float>(a, g, r));  // anything else as float32
  return out;
}

PyVolume read_path(const std::string& path) {
  PyVolume out;
  py::gil_scoped_release release;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
#if ENDOCAST_PYTHON_WITH_DICOM
    out.v = std::make_shared<AnyVolume>(read_dicom_series(path));
#else
    throw Error(path, "a DICOM folder, but this endocast was built without GDCM (install libgdcm-dev and rebuild)");
#endif
  } else {
    out.v = std::make_shared<AnyVolume>(read_volume(path));
  }
  return out;
}

void write_path(const PyVolume& v, const std::string& path, bool compress) {
  py::gil_scoped_release release;
  write_volume(path, *v.v, WriteOptions{compress});
}

glm::dvec3 gravity_of(const PyVolume& v, const std::optional<Vec3>& gravity) {
  return gravity_for(gravity ? std::optional<glm::dvec3>(vec(*gravity)) : std::nullopt, v.geometry().patient_position);
}

// A frame's buffers as named arrays over one C++ object, freed with the last array.
py::dict buffers_dict(RenderBuffers&& b, const Camera& camera) {
  auto* held = new RenderBuffers(std::move(b));
  const py::capsule owner(held, [](void* p) { delete static_cast<RenderBuffers*>(p); });
  const auto h = py::ssize_t(held->height), w = py::ssize_t(held->width);
  py::dict d;
  auto plane = [&](const char* name, std::vector<float>& v) {
    d[name] = py::array(py::dtype::of<float>(), {h, w}, {w * py::ssize_t(sizeof(float)), py::ssize_t(sizeof(float))}, v.data(), owner);
  };
  plane("depth", held->depth), plane("initial_depth", held->initial_depth), plane("fluid_depth", held->fluid_depth);
  plane("p", held->p), plane("high_intensity", held->high_intensity), plane("reconstructed", held->reconstructed);
  plane("k1", held->k1), plane("k2", held->k2);
  auto vectors = [&](const char* name, std::vector<glm::vec3>& v) {
    d[name] = py::array(py::dtype::of<float>(), {h, w, py::ssize_t(3)},
                        {w * py::ssize_t(sizeof(glm::vec3)), py::ssize_t(sizeof(glm::vec3)), py::ssize_t(sizeof(float))},
                        reinterpret_cast<float*>(v.data()), owner);
  };
  vectors("normal", held->normal), vectors("position", held->position);
  d["transition"] = py::array(py::dtype::of<std::uint8_t>(), {h, w}, {w, py::ssize_t(1)}, held->transition.data(), owner);
  Image8 shaded;
  {
    py::gil_scoped_release release;
    shaded = shade(*held, camera);
  }
  auto* pixels = new std::vector<std::uint8_t>(std::move(shaded.pixels));
  const py::capsule pixels_owner(pixels, [](void* p) { delete static_cast<std::vector<std::uint8_t>*>(p); });
  d["shaded"] = py::array(py::dtype::of<std::uint8_t>(), {h, w, py::ssize_t(3)}, {w * 3, py::ssize_t(3), py::ssize_t(1)},
                          pixels->data(), pixels_owner);
  return d;
}

// The camera of a frame (up against gravity unless given) and the parameters with that gravity.
Camera camera_for(const PyVolume& v, const Vec3& eye, const Vec3& look, const std::optional<Vec3>& up, int width, int height,
                  double fov, const std::string& lens, const std::optional<Vec3>& gravity, RenderParams& q) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) throw Error("render", "the image size must be 1..16384 pixels each way");
  if (lens != "fisheye" && lens != "pinhole") throw Error("render", "lens must be 'fisheye' or 'pinhole', not '" + lens + "'");
  const glm::dvec3 g = gravity_of(v, gravity);
  Camera cam;
  cam.eye = vec(eye);
  cam.direction = vec(look);
  cam.up = up ? vec(*up) : -g;  // against gravity: the fluid at the bottom of the picture
  cam.model = lens == "fisheye" ? Camera::Model::Fisheye : Camera::Model::Pinhole;
  cam.fov_degrees = fov;
  cam.validate();
  q.gravity = g;
  return cam;
}

// The CPU renderer over one volume, built once (its bricks; the tagging on the first frame
// with fluid) and kept for every frame, as the viewer and the CLI keep theirs.
class PyRenderer {
public:
  PyRenderer(PyVolume v, unsigned threads) : v_(std::move(v)), threads_(threads) {
    py::gil_scoped_release release;
    std::visit(
        [&](const auto& vol) {
          using T = typename std::decay_t<decltype(vol)>::value_type;
          r_ = std::make_shared<const CleansingRenderer<T>>(vol, threads_);
          plan_ = plan_from_histogram(vol);
        },
        *v_.v);
  }

  py::dict render(const Vec3& eye, const Vec3& look, const std::optional<Vec3>& up, int width, int height, double fov,
                  const std::string& lens, bool baseline, const std::optional<Vec3>& gravity) const {
    RenderParams q;
    const Camera cam = camera_for(v_, eye, look, up, width, height, fov, lens, gravity, q);
    RenderBuffers b;
    {
      py::gil_scoped_release release;
      b = std::visit([&](const auto& r) { return r->render(cam, std::uint32_t(width), std::uint32_t(height), q, plan_, baseline, threads_); },
                     r_);
    }
    return buffers_dict(std::move(b), cam);
  }
  const PyVolume& volume() const { return v_; }

private:
  PyVolume v_;  // kept alive: the renderer views its voxels
  unsigned threads_;
  std::variant<std::shared_ptr<const CleansingRenderer<std::uint8_t>>, std::shared_ptr<const CleansingRenderer<std::int16_t>>,
               std::shared_ptr<const CleansingRenderer<std::uint16_t>>, std::shared_ptr<const CleansingRenderer<float>>>
      r_;
  RenderPlan plan_;
};

#if ENDOCAST_PYTHON_WITH_GL
// The GPU path (render/gl/gpu_renderer.hpp) in a headless EGL context of its own; GL contexts
// belong to a thread, so every call must come from the thread that made it.
class PyGpuRenderer {
public:
  explicit PyGpuRenderer(PyVolume v) : v_(std::move(v)), owner_(std::this_thread::get_id()) {
    context_ = std::make_unique<gl::HeadlessContext>();
    std::visit(
        [&](const auto& vol) {
          using T = typename std::decay_t<decltype(vol)>::value_type;
          r_ = std::make_shared<gl::GpuRenderer<T>>(vol);
          plan_ = plan_from_histogram(vol);
        },
        *v_.v);
  }
  py::dict render(const Vec3& eye, const Vec3& look, const std::optional<Vec3>& up, int width, int height, double fov,
                  const std::string& lens, bool baseline, const std::optional<Vec3>& gravity) {
    if (std::this_thread::get_id() != owner_)
      throw Error("GpuRenderer", "called from another thread than the one that made it (an OpenGL context belongs to one thread)");
    RenderParams q;
    const Camera cam = camera_for(v_, eye, look, up, width, height, fov, lens, gravity, q);
    RenderBuffers b = std::visit([&](auto& r) { return r->render(cam, std::uint32_t(width), std::uint32_t(height), q, plan_, baseline); }, r_);
    return buffers_dict(std::move(b), cam);
  }
  std::string device() const { return context_->renderer(); }

private:
  PyVolume v_;
  std::thread::id owner_;
  std::unique_ptr<gl::HeadlessContext> context_;  // made before, destroyed after the renderer
  std::variant<std::shared_ptr<gl::GpuRenderer<std::uint8_t>>, std::shared_ptr<gl::GpuRenderer<std::int16_t>>,
               std::shared_ptr<gl::GpuRenderer<std::uint16_t>>, std::shared_ptr<gl::GpuRenderer<float>>>
      r_;
  RenderPlan plan_;
};
#endif

py::dict render(const PyVolume& v, const Vec3& eye, const Vec3& look, const std::optional<Vec3>& up, int width, int height,
                double fov, const std::string& lens, bool baseline, const std::optional<Vec3>& gravity, unsigned threads) {
  return PyRenderer(v, threads).render(eye, look, up, width, height, fov, lens, baseline, gravity);
}

std::string centreline(const PyVolume& v, unsigned threads) {
  py::gil_scoped_release release;
  CentrelineParams q;
  q.threads = threads;
  return std::visit([&](const auto& vol) { return centreline_json(find_centreline(vol, q)); }, *v.v);
}

// A C++ progress callback that calls a Python one (with the GIL), or nothing.
std::function<void(double)> progress_of(const py::object& callback) {
  if (callback.is_none()) return {};
  return [callback](double f) {
    py::gil_scoped_acquire acquire;
    try {
      callback(f);
    } catch (py::error_already_set& e) {
      e.discard_as_unraisable("endocast progress callback");  // the C++ side must not throw from here
    }
  };
}

// An array over a vector held by `owner` (no copy): rows of `width` elements of type E.
template <class E, class V>
py::array rows_of(V& data, py::ssize_t width, const py::capsule& owner) {
  const py::ssize_t n = py::ssize_t(data.size() * sizeof(typename V::value_type) / (sizeof(E) * std::size_t(width)));
  std::vector<py::ssize_t> shape{n}, strides{py::ssize_t(sizeof(E)) * width};
  if (width > 1) shape.push_back(width), strides.push_back(py::ssize_t(sizeof(E)));
  return py::array(py::dtype::of<E>(), shape, strides, reinterpret_cast<E*>(data.data()), owner);
}

Centreline centreline_of(const AnyVolume& v, unsigned threads) {
  CentrelineParams q;
  q.threads = threads;
  return std::visit([&](const auto& vol) { return find_centreline(vol, q); }, v);
}

// The cleansed wall as the CLI's export-mesh and polyps extract it (the lumen from the centreline).
WallMesh wall_of(const PyVolume& v, const glm::dvec3& gravity, const Centreline& line, unsigned threads,
                 std::function<void(double)> progress) {
  if (line.segments.empty()) throw Error("wall", "no colon lumen found (" + line.note + ")");
  RenderParams r;
  r.gravity = gravity;
  ExtractionParams q = ExtractionParams::like(r);
  q.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  q.extra_seeds = line.points();
  q.threads = threads;
  q.progress = std::move(progress);
  return std::visit([&](const auto& vol) { return extract_wall(vol, q); }, *v.v);
}

py::dict wall_mesh(const PyVolume& v, const std::optional<Vec3>& gravity, unsigned threads, const py::object& progress) {
  auto* held = new WallMesh;
  const py::capsule owner(held, [](void* p) { delete static_cast<WallMesh*>(p); });
  {
    py::gil_scoped_release release;
    *held = wall_of(v, gravity_of(v, gravity), centreline_of(*v.v, threads), threads, progress_of(progress));
  }
  py::dict d;
  d["vertices"] = rows_of<float>(held->positions, 3, owner);
  d["normals"] = rows_of<float>(held->normals, 3, owner);
  d["faces"] = rows_of<std::uint32_t>(held->triangles, 3, owner);
  d["k1"] = rows_of<float>(held->k1, 1, owner);
  d["k2"] = rows_of<float>(held->k2, 1, owner);
  d["p"] = rows_of<float>(held->p, 1, owner);
  d["wall"] = rows_of<std::uint8_t>(held->wall, 1, owner);
  d["reconstructed"] = rows_of<std::uint8_t>(held->reconstructed, 1, owner);
  return d;
}

std::string polyp_candidates(const PyVolume& v, const std::optional<Vec3>& gravity, double threshold, bool all, unsigned threads,
                             const py::object& progress) {
  PolypCandidateParams pp;
  pp.threshold = threshold;
  pp.all = all;
  pp.threads = threads;
  if (!(threshold >= 0 && threshold <= 1)) throw Error("polyp candidates", "the threshold must be 0..1");
  py::gil_scoped_release release;
  const Centreline line = centreline_of(*v.v, threads);
  const WallMesh mesh = wall_of(v, gravity_of(v, gravity), line, threads, progress_of(progress));
  const auto found = std::visit([&](const auto& vol) { return find_polyp_candidates(mesh, vol, line, pp); }, *v.v);
  return polyp_candidates_json(found, all ? 0.0 : threshold);
}

std::string coverage(const PyVolume& v, const std::optional<Vec3>& gravity, double step_mm, int size, bool visits,
                     unsigned threads, const py::object& progress) {
  CoverageParams q;
  q.step_mm = step_mm;
  if (size < 8 || size > 4096) throw Error("coverage", "frames must be 8..4096 pixels each way");
  q.width = q.height = std::uint32_t(size);
  if (!visits) q.visit_rounds = 0;
  q.gravity = gravity_of(v, gravity);
  q.validate();
  q.progress = progress_of(progress);
  py::gil_scoped_release release;
  const Centreline line = centreline_of(*v.v, threads);
  if (line.segments.empty()) throw Error("coverage", "no colon lumen found to examine (" + line.note + ")");
  const WallMesh mesh = wall_of(v, q.gravity, line, threads, {});
  WallCoverage cov(mesh);
  RenderParams params;
  params.gravity = q.gravity;
  const CoverageResult r = std::visit(
      [&](const auto& vol) {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        const CleansingRenderer<T> renderer(vol, threads);
        const RenderPlan plan = plan_from_histogram(vol, params.classifier, true);
        return examine(cov, line.segments.front(), q, [&](const Camera& c, std::uint32_t w, std::uint32_t h) {
          return renderer.render(c, w, h, params, plan, false, threads);
        });
      },
      *v.v);
  return coverage_json(r, q, 10.0);
}

py::dict tagging(const PyVolume& v, const std::optional<Vec3>& gravity, unsigned threads) {
  TaggingMeasurement t;
  {
    py::gil_scoped_release release;
    const std::optional<glm::dvec3> g = gravity ? std::optional<glm::dvec3>(vec(*gravity))
                                        : v.geometry().patient_position ? std::optional<glm::dvec3>(gravity_lps(*v.geometry().patient_position))
                                                                        : std::nullopt;
    t = std::visit([&](const auto& vol) { return measure_tagging(vol, g, threads); }, *v.v);
  }
  py::dict d;
  d["gravity"] = arr(t.gravity), d["gravity_found"] = t.gravity_found, d["note"] = t.note;
  d["air_hu"] = t.air_hu, d["tissue_hu"] = t.tissue_hu, d["air_noise_sd_hu"] = t.air_noise_sd_hu;
  d["edge_width_mm"] = t.edge_width_mm, d["edge_width_voxels"] = t.edge_width_voxels;
  d["fluid_hu"] = t.fluid_hu, d["fluid_hu_p10"] = t.fluid_hu_p10, d["fluid_hu_p90"] = t.fluid_hu_p90;
  d["fluid_voxels"] = t.fluid_voxels, d["pool_depth_mm"] = t.pool_depth_mm, d["pool_depth_mm_max"] = t.pool_depth_mm_max;
  d["level_area_mm2"] = t.level_area_mm2;
  py::list levels;
  for (const FluidLevel& l : t.levels) {
    py::dict e;
    e["height_mm"] = l.height_mm, e["area_mm2"] = l.area_mm2, e["columns"] = l.columns, e["flat_share"] = l.flat_share;
    e["cut_by_border"] = l.cut_by_border;
    levels.append(e);
  }
  d["levels"] = levels;
  return d;
}

py::dict intensity_check(const PyVolume& v) {
  IntensityCheck c;
  {
    py::gil_scoped_release release;
    c = std::visit([&](const auto& vol) { return check_ct_intensities(vol); }, *v.v);
  }
  py::dict d;
  d["air_peak_hu"] = c.air_peak_hu, d["air_share"] = c.air_share, d["bright_share"] = c.bright_share;
  d["dark_p5_hu"] = c.dark_p5_hu, d["bright_p95_hu"] = c.bright_p95_hu;
  d["suggested_intercept_shift"] = c.suggested_intercept_shift, d["warnings"] = c.warnings;
  d["looks_like_ct"] = c.looks_like_ct();
  return d;
}

py::tuple cleanse(const PyVolume& v, const std::optional<Vec3>& gravity, unsigned threads, const py::object& progress) {
  PyVolume cleansed, changes;
  std::string note;
  {
    py::gil_scoped_release release;
    const Centreline line = centreline_of(*v.v, threads);
    if (line.segments.empty()) throw Error("cleanse", "no colon lumen found to cleanse (" + line.note + ")");
    RenderParams r;
    r.gravity = gravity_of(v, gravity);
    CleanseParams q = CleanseParams::like(r);
    q.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    q.extra_seeds = line.points();
    q.threads = threads;
    q.progress = progress_of(progress);
    std::visit(
        [&](const auto& vol) {
          auto c = cleanse_volume(vol, q);
          note = c.note;
          cleansed.v = std::make_shared<AnyVolume>(std::move(c.volume));
          changes.v = std::make_shared<AnyVolume>(std::move(c.changes));
        },
        *v.v);
  }
  return py::make_tuple(cleansed, changes, note);
}

template <class E, class V>
void take_rows(const py::dict& mesh, const char* key, py::ssize_t width, V& out) {
  if (!mesh.contains(key)) throw Error("write_mesh", std::string("the mesh has no '") + key + "'");
  const auto a = py::array_t<E, py::array::c_style | py::array::forcecast>::ensure(mesh[key]);
  if (!a || (width > 1 && (a.ndim() != 2 || a.shape(1) != width)) || (width == 1 && a.ndim() != 1))
    throw Error("write_mesh", std::string("'") + key + "' has the wrong shape");
  out.resize(std::size_t(a.shape(0)));
  std::memcpy(out.data(), a.data(), std::size_t(a.size()) * sizeof(E));
}

py::dict write_mesh_file(const py::dict& mesh, const std::string& path, bool binary) {
#if ENDOCAST_PYTHON_WITH_OPENMESH
  WallMesh w;
  take_rows<float>(mesh, "vertices", 3, w.positions), take_rows<float>(mesh, "normals", 3, w.normals);
  take_rows<std::uint32_t>(mesh, "faces", 3, w.triangles);
  take_rows<float>(mesh, "k1", 1, w.k1), take_rows<float>(mesh, "k2", 1, w.k2), take_rows<float>(mesh, "p", 1, w.p);
  take_rows<std::uint8_t>(mesh, "wall", 1, w.wall), take_rows<std::uint8_t>(mesh, "reconstructed", 1, w.reconstructed);
  const std::size_t n = w.positions.size();
  for (std::size_t size : {w.normals.size(), w.k1.size(), w.k2.size(), w.p.size(), w.wall.size(), w.reconstructed.size()})
    if (size != n) throw Error("write_mesh", "the per-vertex arrays must all have one row per vertex");
  for (const glm::uvec3& t : w.triangles)
    if (t.x >= n || t.y >= n || t.z >= n) throw Error("write_mesh", "a face names a vertex that does not exist");
  MeshStatistics st;
  {
    py::gil_scoped_release release;
    MeshWriteOptions o;
    o.binary = binary, o.ascii_vtp = !binary;
    st = write_mesh(path, w, o);
  }
  py::dict d;
  d["vertices"] = st.vertices, d["faces"] = st.faces, d["boundary_edges"] = st.boundary_edges;
  return d;
#else
  (void)mesh, (void)path, (void)binary;
  throw Error("write_mesh", "this endocast was built without OpenMesh (install libopenmesh-dev and rebuild)");
#endif
}

}  // namespace

PYBIND11_MODULE(_endocast, m) {
  m.doc() = "endocast: CT colonography surface analysis and tagged-material cleansing (C++ core)";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::class_<PyVolume>(m, "Volume", "A CT volume: voxels (z, y, x) and its geometry in LPS mm")
      .def_property_readonly("array", [](py::object self) { return voxel_view(self.cast<const PyVolume&>(), self); },
                             "the voxels as a NumPy array (z, y, x) over the volume's memory: no copy; writing to it changes the volume")
      .def_property_readonly("shape", [](const PyVolume& s) {
        const auto n = s.geometry().size;
        return py::make_tuple(n.z, n.y, n.x);
      }, "(z, y, x), as SimpleITK's GetArrayFromImage orders it")
      .def_property_readonly("dtype", [](const PyVolume& s) { return dtype_of(*s.v); })
      .def_property_readonly("spacing", [](const PyVolume& s) { return arr(s.geometry().spacing); }, "mm along the index axes x, y, z")
      .def_property_readonly("origin", [](const PyVolume& s) { return arr(s.geometry().origin); }, "LPS mm of voxel (0, 0, 0)")
      .def_property_readonly("direction", [](const PyVolume& s) {
        py::array_t<double> d({3, 3});
        auto u = d.mutable_unchecked<2>();
        for (int col = 0; col < 3; ++col)
          for (int row = 0; row < 3; ++row) u(row, col) = s.geometry().direction[col][row];
        return d;
      }, "3 x 3, column a the LPS unit direction of index axis a (as SimpleITK's GetDirection)")
      .def_property_readonly("patient_position", [](const PyVolume& s) -> std::optional<std::string> {
        const auto p = s.geometry().patient_position;
        if (!p) return std::nullopt;
        return std::string(patient_position_name(*p));
      })
      .def_property_readonly("rescale", [](const PyVolume& s) {
        const Rescale r = endocast::rescale(*s.v);
        return py::make_tuple(r.slope, r.intercept);
      }, "(slope, intercept): HU = slope * stored + intercept")
      .def("index_to_world", [](const PyVolume& s, const Vec3& i) { return arr(s.geometry().index_to_world(vec(i))); },
           "continuous index (x, y, z) -> LPS mm")
      .def("world_to_index", [](const PyVolume& s, const Vec3& w) { return arr(s.geometry().world_to_index(vec(w))); },
           "LPS mm -> continuous index (x, y, z)")
      .def("__repr__", [](const PyVolume& s) {
        const auto n = s.geometry().size;
        const auto sp = s.geometry().spacing;
        return "<endocast.Volume " + std::to_string(n.x) + " x " + std::to_string(n.y) + " x " + std::to_string(n.z) + " " +
               std::string(voxel_type_name(voxel_type(*s.v))) + ", spacing " + std::to_string(sp.x) + ", " +
               std::to_string(sp.y) + ", " + std::to_string(sp.z) + " mm>";
      });

  m.def("read", &read_path, py::arg("path"), "Reads a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, raw) or a DICOM folder.");
  m.def("write", &write_path, py::arg("volume"), py::arg("path"), py::arg("compress") = false,
        "Writes a volume (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz), in LPS; the file is complete or not there.");
  m.def("from_array", &from_array, py::arg("array"), py::arg("spacing") = Vec3{1, 1, 1}, py::arg("origin") = Vec3{0, 0, 0},
        py::arg("direction") = std::nullopt, py::arg("slope") = 1.0, py::arg("intercept") = 0.0,
        py::arg("patient_position") = std::nullopt,
        "A volume from a (z, y, x) array (uint8, int16, uint16; anything else as float32) and its LPS geometry; copies the voxels once.");
  py::class_<PyRenderer>(m, "Renderer", "The CPU cleansing renderer over one volume, built once and kept for every frame")
      .def(py::init<PyVolume, unsigned>(), py::arg("volume"), py::arg("threads") = 0u)
      .def("render", &PyRenderer::render, py::arg("eye"), py::arg("look"), py::arg("up") = std::nullopt, py::arg("width") = 256,
           py::arg("height") = 256, py::arg("fov") = 120.0, py::arg("lens") = "fisheye", py::arg("baseline") = false,
           py::arg("gravity") = std::nullopt,
           "One frame: a dict of the G-buffers as arrays (h, w[, 3]) over the C++ buffers and 'shaded' (h, w, 3) uint8.")
      .def_property_readonly("volume", &PyRenderer::volume);
#if ENDOCAST_PYTHON_WITH_GL
  py::class_<PyGpuRenderer>(m, "GpuRenderer",
                            "The GPU ray program over one volume in a headless EGL context (Mesa's llvmpipe where there is no GPU); "
                            "use it from the thread that made it")
      .def(py::init<PyVolume>(), py::arg("volume"))
      .def("render", &PyGpuRenderer::render, py::arg("eye"), py::arg("look"), py::arg("up") = std::nullopt, py::arg("width") = 256,
           py::arg("height") = 256, py::arg("fov") = 120.0, py::arg("lens") = "fisheye", py::arg("baseline") = false,
           py::arg("gravity") = std::nullopt, "One frame on the GPU: the same dict as Renderer.render.")
      .def_property_readonly("device", &PyGpuRenderer::device, "GL_RENDERER of the context");
  m.attr("has_gpu_path") = true;
#else
  m.attr("has_gpu_path") = false;
#endif
  m.def("render", &render, py::arg("volume"), py::arg("eye"), py::arg("look"), py::arg("up") = std::nullopt,
        py::arg("width") = 256, py::arg("height") = 256, py::arg("fov") = 120.0, py::arg("lens") = "fisheye",
        py::arg("baseline") = false, py::arg("gravity") = std::nullopt, py::arg("threads") = 0u,
        "One frame of the CPU cleansing renderer: a dict of the G-buffers as arrays (h, w[, 3]) and 'shaded' (h, w, 3) uint8.");
  m.def("write_png", [](const std::string& path, const py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>& image) {
    if (image.ndim() != 2 && !(image.ndim() == 3 && (image.shape(2) == 1 || image.shape(2) == 3 || image.shape(2) == 4)))
      throw Error("write_png", "the image must be (h, w) or (h, w, 1, 3 or 4) uint8");
    const int channels = image.ndim() == 2 ? 1 : int(image.shape(2));
    py::gil_scoped_release release;
    write_png(path, std::uint32_t(image.shape(1)), std::uint32_t(image.shape(0)), channels, image.data());
  }, py::arg("path"), py::arg("image"), "Writes an (h, w[, channels]) uint8 image as PNG, row 0 at the top.");
  m.def("_centreline_json", &centreline, py::arg("volume"), py::arg("threads") = 0u);
  m.def("wall_mesh", &wall_mesh, py::arg("volume"), py::arg("gravity") = std::nullopt, py::arg("threads") = 0u,
        py::arg("progress") = py::none(),
        "The cleansed colon wall (as export-mesh makes it): a dict of arrays over the C++ mesh: vertices (N, 3) LPS mm, "
        "normals (N, 3) into the lumen, faces (M, 3) uint32, k1, k2 (1/mm), p, wall (0 air, 1 fluid), reconstructed.");
  m.def("_polyp_candidates_json", &polyp_candidates, py::arg("volume"), py::arg("gravity") = std::nullopt,
        py::arg("threshold") = PolypCandidateParams{}.threshold, py::arg("all") = false, py::arg("threads") = 0u,
        py::arg("progress") = py::none());
  m.def("write_mesh", &write_mesh_file, py::arg("mesh"), py::arg("path"), py::arg("binary") = true,
        "Writes a wall_mesh dict through OpenMesh (.ply, .obj, .off, .stl, .vtp, as export-mesh); returns its counts.");
  m.def("_coverage_json", &coverage, py::arg("volume"), py::arg("gravity") = std::nullopt, py::arg("step_mm") = 2.5,
        py::arg("size") = 96, py::arg("visits") = true, py::arg("threads") = 0u, py::arg("progress") = py::none());
  m.def("tagging", &tagging, py::arg("volume"), py::arg("gravity") = std::nullopt, py::arg("threads") = 0u,
        "How the volume is tagged (analysis/tagging.hpp): air and tissue peaks, noise, edge width, the fluid, the levels.");
  m.def("intensity_check", &intensity_check, py::arg("volume"),
        "Whether the HU look like CT (analysis/intensity_check.hpp): peaks, shares, warnings, a suggested intercept shift.");
  m.def("cleanse", &cleanse, py::arg("volume"), py::arg("gravity") = std::nullopt, py::arg("threads") = 0u,
        py::arg("progress") = py::none(),
        "The cleansed CT volume (as endocast cleanse writes it): (cleansed, changes, note); changes per voxel 0 unchanged, "
        "1 tagged material, 2 the air-fluid layer, 3 the wall under tagged material.");

  py::class_<Phantom>(m, "Phantom", "The synthetic CT colonography phantom with its exact ground truth (world LPS mm)")
      .def(py::init([](const std::string& preset, const std::optional<std::array<std::uint64_t, 3>>& size,
                       const std::optional<Vec3>& spacing, const std::optional<std::uint64_t>& seed) {
             PhantomParams p = phantom_preset(preset);
             if (size) p.size = {(*size)[0], (*size)[1], (*size)[2]};
             if (spacing) p.spacing = vec(*spacing);
             if (seed) p.seed = *seed;
             py::gil_scoped_release release;
             return std::make_unique<Phantom>(p);
           }),
           py::arg("preset") = "paper", py::arg("size") = std::nullopt, py::arg("spacing") = std::nullopt,
           py::arg("seed") = std::nullopt, "A preset (docs/phantom.md), optionally at another size (x, y, z voxels), spacing (mm) or seed.")
      .def("generate", [](const Phantom& ph, unsigned threads) {
        PyVolume out;
        py::gil_scoped_release release;
        out.v = std::make_shared<AnyVolume>(ph.generate(threads));
        return out;
      }, py::arg("threads") = 0u, "The CT volume (uint16, HU + 1024 stored with rescale intercept -1024).")
      .def("_ground_truth_json", &Phantom::ground_truth_json)
      .def("signed_distance_to_mucosa", [](const Phantom& ph, const Vec3& x) { return ph.signed_distance_to_mucosa(vec(x)); },
           "mm from the true mucosa, negative in the lumen")
      .def("material", [](const Phantom& ph, const Vec3& x) { return std::string(material_name(ph.material(vec(x)))); })
      .def_property_readonly("gravity", [](const Phantom& ph) { return arr(ph.gravity()); })
      .def_property_readonly("fluid_level", &Phantom::fluid_level, "mm along -gravity");
}
