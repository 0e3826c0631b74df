find_package(GTest REQUIRED)
include(GoogleTest)

set(ENDOCAST_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared real CT files (vtk-headsq, threejs-stent)")

function(endocast_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE endocast::zlib endocast_dev_flags GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    ENDOCAST_TEST_DATA="${ENDOCAST_SHARED_DATA}"
    ENDOCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1")
endfunction()

endocast_test(test_volume volume_test.cpp)
endocast_test(test_io io/nrrd_test.cpp io/metaimage_test.cpp io/raw_test.cpp io/bad_input_test.cpp
              io/real_files_test.cpp io/png_test.cpp)
endocast_test(test_phantom phantom_test.cpp)

# The same reader built without zlib must refuse compressed data with a clear error.
add_executable(test_io_without_zlib io/without_zlib_test.cpp)
target_link_libraries(test_io_without_zlib PRIVATE endocast::endocast endocast_dev_flags GTest::gtest_main)
target_compile_definitions(test_io_without_zlib PRIVATE ENDOCAST_TEST_DATA="${ENDOCAST_SHARED_DATA}"
  ENDOCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(test_io_without_zlib)

# The generated single header, with nothing from include/ on the path.
add_executable(test_single_header single_header_test.cpp)
target_include_directories(test_single_header PRIVATE ${PROJECT_SOURCE_DIR}/single_include)
target_compile_features(test_single_header PRIVATE cxx_std_17)
target_compile_definitions(test_single_header PRIVATE ENDOCAST_WITH_ZLIB=1
  ENDOCAST_TEST_DATA="${ENDOCAST_SHARED_DATA}" ENDOCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
target_link_libraries(test_single_header PRIVATE glm::glm ZLIB::ZLIB endocast_dev_flags GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_single_header)

if(ENDOCAST_BUILD_DEMO)
  add_subdirectory(cli)
endif()
