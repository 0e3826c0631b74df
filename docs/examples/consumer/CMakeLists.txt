# A project of your own that uses an installed endocast (docs/getting-started.md, step 1):
#   cmake -S docs/examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=$HOME/.local
cmake_minimum_required(VERSION 3.16)
project(endocast_consumer LANGUAGES CXX)
find_package(endocast 0.1 REQUIRED)
find_package(Threads REQUIRED)
add_executable(first_sample ../first_sample.cpp)
target_link_libraries(first_sample PRIVATE endocast::zlib Threads::Threads)
