find_package(GTest REQUIRED)
include(GoogleTest)

# The shared real CT files sit beside the checkout (../shared/data); a clone elsewhere on this
# workplace finds them at /work/shared/data. Set ENDOCAST_SHARED_DATA to point anywhere else.
set(_shared_data "${PROJECT_SOURCE_DIR}/../shared/data")
if(NOT EXISTS "${_shared_data}/vtk-headsq/quarter.nhdr" AND EXISTS "/work/shared/data/vtk-headsq/quarter.nhdr")
  set(_shared_data "/work/shared/data")
endif()
set(ENDOCAST_SHARED_DATA "${_shared_data}" CACHE PATH
    "Folder of the shared real CT files (vtk-headsq, threejs-stent)")
if(NOT EXISTS "${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr")
  message(WARNING "shared CT files not found in ${ENDOCAST_SHARED_DATA}: the real-file tests will "
                  "fail; set ENDOCAST_SHARED_DATA to the folder holding vtk-headsq/ and threejs-stent/")
endif()

# endocast_test(NAME [MESA] SOURCES...): MESA for a test that opens a GL context. Mesa's DRI
# driver is unloaded at eglTerminate, and now and then (under load, on CI) it leaves an allocation
# of its own behind that LeakSanitizer can then name only as "<unknown module>": such tests run
# with ASan's other checks but without the leak check, as the CLI's GL tests do.
function(endocast_test name)
  cmake_parse_arguments(TEST "MESA" "" "" ${ARGN})
  add_executable(${name} ${TEST_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ENDOCAST_CODECS} endocast_dev_flags GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    ENDOCAST_TEST_DATA="${ENDOCAST_SHARED_DATA}"
    ENDOCAST_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  if(TEST_MESA)
    set(leaks 0)
  else()
    set(leaks 1)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=${leaks}")
endfunction()

endocast_test(test_volume volume_test.cpp)
endocast_test(test_io io/nrrd_test.cpp io/metaimage_test.cpp io/round_trip_test.cpp io/raw_test.cpp io/bad_input_test.cpp
              io/real_files_test.cpp io/png_test.cpp io/read_progress_test.cpp io/nifti_test.cpp)
target_compile_definitions(test_io PRIVATE ENDOCAST_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# The tests mirror include/endocast/: one folder per stage (docs/architecture.md).
endocast_test(test_phantom phantom/phantom_test.cpp phantom/whole_colon_test.cpp analysis/tagging_test.cpp
              analysis/centreline_test.cpp)
endocast_test(test_cleansing render/cleansing_renderer_test.cpp render/junction_normal_test.cpp)
endocast_test(test_pictures render/camera_file_test.cpp render/slice_test.cpp)
endocast_test(test_kernels sampling/cubic_bspline_test.cpp sampling/cubic_bspline_batch_test.cpp sampling/curvature_test.cpp
              ray/hit_search_test.cpp ray/bisect_crossings_test.cpp ray/transition_classifier_test.cpp kernels/glsl_emitter_test.cpp)

if(ENDOCAST_HAVE_GL)
  endocast_test(test_gl_kernels MESA kernels/gl_kernels_test.cpp)
  target_link_libraries(test_gl_kernels PRIVATE endocast::gl)
  endocast_test(test_gpu MESA render/gl/gpu_ray_program_test.cpp)
  target_link_libraries(test_gpu PRIVATE endocast::gl)
  find_package(glfw3 QUIET)
  find_program(ENDOCAST_XVFB_RUN xvfb-run)
  if(glfw3_FOUND AND ENDOCAST_XVFB_RUN)
    add_executable(test_gpu_window render/gl/window_context_test.cpp)
    target_link_libraries(test_gpu_window PRIVATE endocast::gl glfw endocast_dev_flags GTest::gtest_main Threads::Threads)
    add_test(NAME gpu.window_context COMMAND ${ENDOCAST_XVFB_RUN} -a -s "-screen 0 640x480x24" $<TARGET_FILE:test_gpu_window>)
    # Mesa's GLX driver keeps strdup'ed strings until exit: not our leak
    # xvfb-run -a picks a free display by a lock file: two starting at once can race for it
    set_tests_properties(gpu.window_context PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0" RESOURCE_LOCK xvfb)
  endif()
endif()

endocast_test(test_coverage mesh/wall_coverage_test.cpp)
endocast_test(test_polyps mesh/polyp_candidates_test.cpp)
endocast_test(test_cleanse cleanse/cleansed_volume_test.cpp cleanse/cleansed_frame_test.cpp)

if(ENDOCAST_HAVE_OPENMESH)
  endocast_test(test_mesh mesh/mesh_export_test.cpp)
  target_link_libraries(test_mesh PRIVATE endocast::openmesh)
endif()

# DICOM series through GDCM, written by pydicom (tools/write-dicom-series) from the phantom.
if(ENDOCAST_HAVE_DICOM)
  set(ENDOCAST_TEST_PYTHON "")
  foreach(_python /usr/bin/python3 python3)
    execute_process(COMMAND ${_python} -c "import pydicom" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
    if(_rc EQUAL 0)
      set(ENDOCAST_TEST_PYTHON ${_python})
      break()
    endif()
  endforeach()
  if(ENDOCAST_TEST_PYTHON)
    endocast_test(test_dicom io/dicom_test.cpp)
    target_link_libraries(test_dicom PRIVATE endocast::dicom)
    target_compile_definitions(test_dicom PRIVATE ENDOCAST_TEST_PYTHON="${ENDOCAST_TEST_PYTHON}"
                                                  ENDOCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  else()
    message(WARNING "no python3 with pydicom (python3-pydicom): the DICOM tests are left out")
  endif()
endif()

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
  if(TARGET endocast_viewer)
    add_subdirectory(viewer)
  endif()
endif()

# Packaging: a new project uses endocast by add_subdirectory, find_package against an installed
# tree (with the pkg-config file), FetchContent from a local path, and the single header alone.
foreach(mode add_subdirectory find_package fetchcontent single_header)
  add_test(NAME packaging.${mode}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/packaging/run.sh ${mode} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/packaging/${mode})
  set_tests_properties(packaging.${mode} PROPERTIES PASS_REGULAR_EXPRESSION "consumer ok" TIMEOUT 600)
endforeach()

# Getting started, step 1, exactly as written: the headers-only install into a scratch $HOME and
# a project of one's own built against it (in the plain build only: it configures afresh).
if(NOT ENDOCAST_SANITIZE AND NOT ENDOCAST_SANITIZE_THREAD AND NOT ENDOCAST_TEST_SINGLE_HEADER)
  add_test(NAME docs.getting_started COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/getting_started.py
           ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/getting_started)
  set_tests_properties(docs.getting_started PROPERTIES PASS_REGULAR_EXPRESSION "^ok|\nok" TIMEOUT 900)
endif()

# The API reference: Doxygen over the public headers, without a single warning.
find_program(ENDOCAST_DOXYGEN doxygen)
if(ENDOCAST_DOXYGEN)
  add_test(NAME docs.api_reference
           COMMAND sh -c "mkdir -p '${CMAKE_CURRENT_BINARY_DIR}/api' && (cat docs/Doxyfile; echo 'OUTPUT_DIRECTORY = ${CMAKE_CURRENT_BINARY_DIR}/api'; echo 'WARN_LOGFILE = ${CMAKE_CURRENT_BINARY_DIR}/api/warnings.log') | '${ENDOCAST_DOXYGEN}' - && test -f '${CMAKE_CURRENT_BINARY_DIR}/api/html/index.html' && ! test -s '${CMAKE_CURRENT_BINARY_DIR}/api/warnings.log' || { cat '${CMAKE_CURRENT_BINARY_DIR}/api/warnings.log'; exit 1; }"
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# A class that keeps a view of a volume refuses a temporary one at compile time.
get_target_property(_glm_include glm::glm INTERFACE_INCLUDE_DIRECTORIES)
if(NOT _glm_include)
  set(_glm_include /usr/include)
endif()
list(GET _glm_include 0 _glm_include)
add_test(NAME packaging.temporaries_refused
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/packaging/temporaries_refused.sh ${CMAKE_CXX_COMPILER}
                 ${PROJECT_SOURCE_DIR}/include ${_glm_include})
set_tests_properties(packaging.temporaries_refused PROPERTIES PASS_REGULAR_EXPRESSION "^ok")

# A Debug consumer: the renderer compiled at -O0 (g++ 12 once stopped there on the SIMD kernels).
add_test(NAME packaging.debug_build
         COMMAND sh -c "${CMAKE_CXX_COMPILER} -std=c++17 -O0 -I${PROJECT_SOURCE_DIR}/include -I${_glm_include} ${CMAKE_CURRENT_SOURCE_DIR}/packaging/debug_render.cpp -o ${CMAKE_CURRENT_BINARY_DIR}/debug_render -pthread && ${CMAKE_CURRENT_BINARY_DIR}/debug_render")
set_tests_properties(packaging.debug_build PROPERTIES PASS_REGULAR_EXPRESSION "^ok")

# The core must not pull in OpenMesh, zlib or GL headers (tools/compile-time also times it).
add_test(NAME packaging.core_is_light
         COMMAND sh -c "printf '#include <endocast/volume.hpp>\\n#include <endocast/sampling/cubic_bspline.hpp>\\n#include <endocast/io/volume_file.hpp>\\n' | ${CMAKE_CXX_COMPILER} -std=c++17 -E -I${PROJECT_SOURCE_DIR}/include -x c++ - | grep -E '^# [0-9]+ \"[^\"]*(OpenMesh|zlib\\.h|glad|/GL/|EGL/)'; test $? -eq 1")

# The include graph: no cycles, no include from a lower layer into a higher one, the CPU
# renderer included by nothing but the umbrella header (docs/architecture.md).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME packaging.layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check-layers)
endif()

# the Python module's tests (python/tests), with the interpreter it was built for
if(ENDOCAST_HAVE_PYTHON)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE _endocast_pytest_missing
                  OUTPUT_QUIET ERROR_QUIET)
  if(_endocast_pytest_missing)
    message(STATUS "endocast: ${Python3_EXECUTABLE} lacks numpy or pytest (python3-numpy, python3-pytest): the Python tests are left out")
  else()
    add_test(NAME python.pytest
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
    set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endif()
endif()
# pip install . into a fresh virtual environment, offline, and the module imported from there
if(ENDOCAST_HAVE_PYTHON AND NOT _endocast_pytest_missing)
  add_test(NAME python.pip_install
           COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/venv' && '${Python3_EXECUTABLE}' -m venv --system-site-packages '${CMAKE_CURRENT_BINARY_DIR}/venv' && '${CMAKE_CURRENT_BINARY_DIR}/venv/bin/pip' install --no-deps --no-index -q '${PROJECT_SOURCE_DIR}' && cd / && '${CMAKE_CURRENT_BINARY_DIR}/venv/bin/python' -c 'import endocast, numpy; v = endocast.from_array(numpy.full((8, 8, 8), -1000, numpy.int16)); assert endocast.__file__.startswith(\"${CMAKE_CURRENT_BINARY_DIR}/venv\"), endocast.__file__; print(v)'")
  set_tests_properties(python.pip_install PROPERTIES TIMEOUT 900)
endif()
if(ENDOCAST_HAVE_PYTHON AND NOT _endocast_pytest_missing)
  add_test(NAME python.walkthrough
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/python/tests/walkthrough.py ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}/python ${CMAKE_CURRENT_BINARY_DIR}/python_walkthrough)
  set_tests_properties(python.walkthrough PROPERTIES TIMEOUT 900)
endif()
