// endocast's wall extraction against VTK's vtkFlyingEdges3D on the same 512 x 512 x 400 phantom
// (uint16), side by side. Run: build/release/tests/benchmarks/bench_mesh [threads]
#include <endocast/phantom.hpp>
#include <endocast/surface_extraction.hpp>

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

using namespace endocast;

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
  auto t0 = std::chrono::steady_clock::now();
  const WallMesh wall = extract_wall(ct, q);
  const double ours = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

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
  return 0;
}
