// CPU frames of the cleansing renderer on the 512 x 512 x 400 phantom, per evaluation pose: the
// baseline (first iso-surface) without and with curvature, and the cleansing; median ms of three
// frames and rays per second. Built with VTK (Debian's libvtk9-dev), the same run renders each
// view with vtkFixedPointVolumeRayCastMapper (trilinear, precomputed normals, an opacity step at
// the iso value so rays stop at the first hit) for comparison; that part needs an X display
// (xvfb-run -a).
// Run: build/release/tests/benchmarks/bench_cleansing [threads] [image px] [poses]
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/phantom/phantom.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#if ENDOCAST_BENCH_WITH_VTK
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkUnsignedShortArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#endif

using namespace endocast;

namespace {

template <class F>
double median_ms(F&& frame, int runs = 3) {
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    frame();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const unsigned threads = argc > 1 ? unsigned(std::atoi(argv[1])) : 2u;
  const auto px = std::uint32_t(argc > 2 ? std::atoi(argv[2]) : 512);
  const std::size_t pose_count = argc > 3 ? std::size_t(std::atoi(argv[3])) : 5u;
  PhantomParams p;
  p.size = {512, 512, 400};
  const Phantom phantom(p);
  const Volume<std::uint16_t> ct = phantom.generate();
  const CleansingRenderer<std::uint16_t> renderer(ct);
  const RenderPlan plan = plan_from_histogram(ct);
  RenderPlan flat = plan;
  flat.curvature = false;
  RenderParams q;
  q.gravity = phantom.gravity();
  const double rays = double(px) * px;

#if ENDOCAST_BENCH_WITH_VTK
  const Geometry& g = ct.geometry();
  vtkNew<vtkImageData> image;  // VTK's image frame: index times spacing (the phantom's y mirrored)
  image->SetDimensions(int(g.size.x), int(g.size.y), int(g.size.z));
  image->SetSpacing(g.spacing.x, g.spacing.y, g.spacing.z);
  vtkNew<vtkUnsignedShortArray> scalars;
  scalars->SetArray(const_cast<std::uint16_t*>(ct.data()), vtkIdType(ct.voxel_count()), 1);
  image->GetPointData()->SetScalars(scalars);
  const double iso = Phantom::rescale().from_hu(-500.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(iso - 1.0, 0.0);
  opacity->AddPoint(iso, 1.0);
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(0.0, 0.9, 0.6, 0.5);
  vtkNew<vtkVolumeProperty> property;
  property->SetScalarOpacity(opacity);
  property->SetColor(colour);
  property->SetInterpolationTypeToLinear();
  property->ShadeOn();
  vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetNumberOfThreads(int(threads));
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetSampleDistance(float(q.step_voxels * (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0));
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->AddRenderer(ren);
  window->SetSize(int(px), int(px));
  auto to_vtk = [&](const glm::dvec3& world) { return g.world_to_index(world) * g.spacing; };
#endif

  std::printf("CPU frames, %u x %u pinhole 90 deg, %u thread(s), 512 x 512 x 400 uint16 phantom (step %.2g voxels)\n", px,
              px, threads, q.step_voxels);
  std::printf("| pose | baseline ms | baseline + curvature ms | cleansing ms | baseline Mrays/s | cleansing Mrays/s |%s\n",
              ENDOCAST_BENCH_WITH_VTK ? " VTK fixed-point ms | baseline / VTK time |" : "");
  std::printf("| --- | --- | --- | --- | --- | --- |%s\n", ENDOCAST_BENCH_WITH_VTK ? " --- | --- |" : "");
  std::vector<double> base_ms, curv_ms, clean_ms, vtk_ms;
  const auto& poses = phantom.poses();
  for (std::size_t k = 0; k < std::min(pose_count, poses.size()); ++k) {
    Camera cam;
    cam.eye = poses[k].position, cam.direction = poses[k].direction, cam.up = poses[k].up;
    cam.model = Camera::Model::Pinhole, cam.fov_degrees = 90.0;
    (void)renderer.render(cam, px, px, q, plan, false, threads);  // the tagging measured once, caches warm
    base_ms.push_back(median_ms([&] { (void)renderer.render(cam, px, px, q, flat, true, threads); }));
    curv_ms.push_back(median_ms([&] { (void)renderer.render(cam, px, px, q, plan, true, threads); }));
    clean_ms.push_back(median_ms([&] { (void)renderer.render(cam, px, px, q, plan, false, threads); }));
    std::printf("| %s | %.0f | %.0f | %.0f | %.2f | %.2f |", poses[k].name.c_str(), base_ms.back(), curv_ms.back(),
                clean_ms.back(), rays / base_ms.back() / 1e3, rays / clean_ms.back() / 1e3);
#if ENDOCAST_BENCH_WITH_VTK
    vtkCamera* c = ren->GetActiveCamera();
    const glm::dvec3 e = to_vtk(cam.eye), f = to_vtk(cam.eye + cam.direction), u = to_vtk(cam.eye + cam.up) - e;
    c->SetPosition(e.x, e.y, e.z);
    c->SetFocalPoint(f.x, f.y, f.z);
    c->SetViewUp(u.x, u.y, u.z);
    c->SetViewAngle(90.0);
    c->SetClippingRange(0.1, 2000.0);
    window->Render();  // the gradient normals are computed once, on the first frame
    vtk_ms.push_back(median_ms([&] { window->Render(); }));
    std::printf(" %.0f | %.2f |", vtk_ms.back(), base_ms.back() / vtk_ms.back());
#endif
    std::printf("\n");
  }
  std::printf("| median | %.0f | %.0f | %.0f | %.2f | %.2f |", median(base_ms), median(curv_ms), median(clean_ms),
              rays / median(base_ms) / 1e3, rays / median(clean_ms) / 1e3);
  if (!vtk_ms.empty()) std::printf(" %.0f | %.2f |", median(vtk_ms), median(base_ms) / median(vtk_ms));
  std::printf("\ngoals: baseline faster than VTK's fixed-point ray caster; cleansing median under 150 ms\n");
  return 0;
}
