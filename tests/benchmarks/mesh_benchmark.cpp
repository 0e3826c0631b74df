// endocast's wall extraction against VTK's vtkFlyingEdges3D on the same 512 x 512 x 400 phantom
// (uint16), side by side. Run: build/release/tests/benchmarks/bench_mesh [threads]
#include <endocast/phantom/phantom.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>
#include <vtkUnsignedShortArray.h>
#include <vtkPointData.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

using namespace endocast;

namespace {

// The process's peak resident memory (VmHWM, MiB); reset_peak() makes it the current size
// (Linux: 5 written to /proc/self/clear_refs). -1 where /proc has neither.
double peak_mib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1.0;
}
bool reset_peak() { return bool(std::ofstream("/proc/self/clear_refs") << "5"); }

}  // namespace

int main(int argc, char** argv) {
  const unsigned threads = argc > 1 ? unsigned(std::atoi(argv[1])) : 1u;
  PhantomParams p;
  p.size = {512, 512, 400};
  const Phantom phantom(p);
  const Volume<std::uint16_t> ct = phantom.generate();
  ExtractionParams q;
  q.seed = phantom.poses().front().position;
  q.gravity = phantom.gravity();
  q.threads = threads;
  const bool peak_reset = reset_peak();
  const double resident_before = peak_mib();
  auto t0 = std::chrono::steady_clock::now();
  const WallMesh wall = extract_wall(ct, q);
  const double ours = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double extra = peak_mib() - resident_before, volume_mib = double(ct.voxel_count() * sizeof(std::uint16_t)) / 1048576.0;

  vtkSMPTools::Initialize(int(threads));
  vtkNew<vtkImageData> image;
  image->SetDimensions(512, 512, 400);
  image->SetSpacing(0.7, 0.7, 1.0);
  vtkNew<vtkUnsignedShortArray> scalars;
  scalars->SetArray(const_cast<std::uint16_t*>(ct.data()), vtkIdType(ct.voxel_count()), 1);
  image->GetPointData()->SetScalars(scalars);
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputData(image);
  fe->SetValue(0, Phantom::rescale().from_hu(-500.0));
  fe->ComputeNormalsOn();
  t0 = std::chrono::steady_clock::now();
  fe->Update();
  const double vtk = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("512x512x400 uint16, %u thread(s):\n", threads);
  std::printf("  vtkFlyingEdges3D at -500 HU: %.3f s, %lld triangles (every surface: body, bone, the air-fluid layer)\n", vtk,
              (long long)fe->GetOutput()->GetNumberOfCells());
  std::printf("  endocast extract_wall:       %.3f s, %zu triangles (the colon wall only, refined, cleansed)\n", ours,
              wall.triangles.size());
  std::printf("  ratio %.2f (goal <= 2)\n", ours / vtk);
  if (peak_reset && resident_before > 0)
    std::printf("  extract_wall's memory: %.0f MiB at its peak beyond the %.0f MiB already resident (the %.0f MiB volume "
                "among it): %.2fx the volume (goal <= 3)\n", extra, resident_before, volume_mib, extra / volume_mib);
  return 0;
}
