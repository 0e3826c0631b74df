find_package(benchmark REQUIRED)

add_executable(bench_phantom phantom_benchmark.cpp)
target_link_libraries(bench_phantom PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)

add_executable(bench_kernels kernels_benchmark.cpp)
target_link_libraries(bench_kernels PRIVATE endocast::endocast endocast_dev_flags benchmark::benchmark Threads::Threads)
