find_package(benchmark QUIET)

if(benchmark_FOUND)
  add_executable(bench_phantom phantom_benchmark.cpp)
  target_link_libraries(bench_phantom PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)

  add_executable(bench_kernels kernels_benchmark.cpp)
  target_link_libraries(bench_kernels PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)
else()
  message(STATUS "endocast: Google Benchmark not found: bench_phantom and bench_kernels are left out")
endif()

if(ENDOCAST_HAVE_GL)
  add_executable(bench_gpu gpu_benchmark.cpp)
  target_link_libraries(bench_gpu PRIVATE endocast::gl endocast_dev_flags Threads::Threads)
endif()
