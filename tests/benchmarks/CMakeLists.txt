find_package(benchmark QUIET)

if(benchmark_FOUND)
  add_executable(bench_phantom phantom_benchmark.cpp)
  target_link_libraries(bench_phantom PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)

  add_executable(bench_kernels kernels_benchmark.cpp)
  target_link_libraries(bench_kernels PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)
else()
  message(STATUS "endocast: Google Benchmark not found: bench_phantom and bench_kernels are left out")
endif()

# the centreline on 512 x 512 x 400 (docs/centreline.md); prints a table
add_executable(bench_centreline centreline_benchmark.cpp)
target_link_libraries(bench_centreline PRIVATE endocast::endocast endocast_dev_flags Threads::Threads)

# what an automatic examination sees of the whole colon (docs/coverage.md); prints tables
add_executable(bench_coverage coverage_benchmark.cpp)
target_link_libraries(bench_coverage PRIVATE endocast::endocast endocast_dev_flags Threads::Threads)

if(ENDOCAST_HAVE_GL)
  add_executable(bench_gpu gpu_benchmark.cpp)
  target_link_libraries(bench_gpu PRIVATE endocast::gl endocast_dev_flags Threads::Threads)
endif()

# side by side with VTK's flying edges (Debian's libvtk9-dev; optional)
find_package(VTK QUIET COMPONENTS FiltersCore CommonCore CommonDataModel CommonExecutionModel)
if(VTK_FOUND)
  add_executable(bench_mesh mesh_benchmark.cpp)
  target_link_libraries(bench_mesh PRIVATE endocast::endocast ${VTK_LIBRARIES} Threads::Threads)
else()
  message(STATUS "endocast: VTK not found: bench_mesh (against vtkFlyingEdges3D) is left out")
endif()

# CPU frames per pose, baseline and cleansing (docs/performance.md); with VTK's rendering
# modules, side by side with vtkFixedPointVolumeRayCastMapper on the same views
add_executable(bench_cleansing cleansing_benchmark.cpp)
target_link_libraries(bench_cleansing PRIVATE endocast::endocast endocast_dev_flags Threads::Threads)
find_package(VTK QUIET COMPONENTS RenderingVolume RenderingVolumeOpenGL2 RenderingOpenGL2 RenderingCore CommonCore CommonDataModel)
if(VTK_FOUND)
  target_link_libraries(bench_cleansing PRIVATE ${VTK_LIBRARIES})
  target_compile_definitions(bench_cleansing PRIVATE ENDOCAST_BENCH_WITH_VTK=1)
  vtk_module_autoinit(TARGETS bench_cleansing MODULES ${VTK_LIBRARIES})
else()
  target_compile_definitions(bench_cleansing PRIVATE ENDOCAST_BENCH_WITH_VTK=0)
  message(STATUS "endocast: VTK's rendering modules not found: bench_cleansing runs without vtkFixedPointVolumeRayCastMapper")
endif()

# the viewer's polyp lookup against the phantom's polyps (docs/viewer.md)
if(TARGET endocast_viewer_core)
  add_executable(polyp_enhancement_report polyp_enhancement_report.cpp)
  target_link_libraries(polyp_enhancement_report PRIVATE endocast_viewer_core endocast_dev_flags Threads::Threads)
endif()

# the point kernels against Teem's gage (Debian's libteem-dev; optional)
find_path(ENDOCAST_TEEM_INCLUDE teem/gage.h)
find_library(ENDOCAST_TEEM_LIBRARY teem)
if(ENDOCAST_TEEM_INCLUDE AND ENDOCAST_TEEM_LIBRARY)
  add_executable(bench_kernel_peers kernel_peers_benchmark.cpp)
  target_include_directories(bench_kernel_peers SYSTEM PRIVATE ${ENDOCAST_TEEM_INCLUDE})
  target_link_libraries(bench_kernel_peers PRIVATE endocast::endocast endocast_dev_flags ${ENDOCAST_TEEM_LIBRARY})
else()
  message(STATUS "endocast: Teem not found: bench_kernel_peers (against gage) is left out")
endif()
