cmake_minimum_required(VERSION 3.25)
project(endocast VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Real-time surface analysis and tagged-material cleansing for virtual colonoscopy")

option(ENDOCAST_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(ENDOCAST_BUILD_DEMO "Build the command-line tool and the viewer" ${PROJECT_IS_TOP_LEVEL})
option(ENDOCAST_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(ENDOCAST_SANITIZE "Build tests and tools with -fsanitize=address,undefined" OFF)
option(ENDOCAST_SANITIZE_THREAD "Build tests and tools with -fsanitize=thread" OFF)
# the Python module comes with the tools and tests (the presets), not with a headers-only install
if(PROJECT_IS_TOP_LEVEL AND (ENDOCAST_BUILD_TESTS OR ENDOCAST_BUILD_DEMO))
  set(_endocast_python_default ON)
else()
  set(_endocast_python_default OFF)
endif()
option(ENDOCAST_BUILD_PYTHON "Build the Python module where pybind11 is installed (docs/python.md)" ${_endocast_python_default})
option(ENDOCAST_TEST_SINGLE_HEADER "Build tests and tools against single_include/ alone" OFF)
option(ENDOCAST_WERROR "Warnings in the project's own code (tests, tools, demo) are errors" OFF)

include(GNUInstallDirs)
find_package(glm 0.9.9 REQUIRED)

# The core: headers, GLM and the standard library, nothing else.
add_library(endocast INTERFACE)
add_library(endocast::endocast ALIAS endocast)
if(ENDOCAST_TEST_SINGLE_HEADER)
  # every header becomes a shim that includes the generated single header, so the whole test
  # suite and the tools run once more against single_include/
  file(GLOB_RECURSE _endocast_headers RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/endocast/*.hpp)
  foreach(_h IN LISTS _endocast_headers)
    if(_h MATCHES "^endocast/(render/gl/|mesh/mesh_export\\.hpp|io/dicom\\.hpp)")
      # the optional parts (OpenGL, OpenMesh, GDCM) are not in the single header: copied as they are,
      # so their own includes reach the single header through the shims
      configure_file(${PROJECT_SOURCE_DIR}/include/${_h} ${CMAKE_CURRENT_BINARY_DIR}/single_shim/${_h} COPYONLY)
    else()
      file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/single_shim/${_h}
           "#include \"${PROJECT_SOURCE_DIR}/single_include/endocast/endocast.hpp\"\n")
    endif()
  endforeach()
  target_include_directories(endocast INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/single_shim>)
else()
  target_include_directories(endocast INTERFACE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endif()
target_compile_features(endocast INTERFACE cxx_std_17)
target_link_libraries(endocast INTERFACE glm::glm)

# An optional part of endocast: the interface target endocast::NAME on endocast, linking the
# LINKS; with WITH, the code that needs it is compiled in (ENDOCAST_WITH_<NAME>=1).
function(endocast_add_part name)
  cmake_parse_arguments(PART "WITH" "" "LINKS" ${ARGN})
  add_library(endocast_${name} INTERFACE)
  add_library(endocast::${name} ALIAS endocast_${name})
  target_link_libraries(endocast_${name} INTERFACE endocast ${PART_LINKS})
  if(PART_WITH)
    string(TOUPPER ${name} upper)
    target_compile_definitions(endocast_${name} INTERFACE ENDOCAST_WITH_${upper}=1)
  endif()
  set_target_properties(endocast_${name} PROPERTIES EXPORT_NAME ${name})
endfunction()

# gzip/zlib support in the readers and writers.
find_package(ZLIB)
if(ZLIB_FOUND)
  endocast_add_part(zlib WITH LINKS ZLIB::ZLIB)
endif()
set(ENDOCAST_CODECS endocast::zlib)  # what the tools and tests link for compressed files

# NRRD's bzip2 encoding on read (Debian's libbz2-dev).
find_package(BZip2)
if(BZIP2_FOUND)
  endocast_add_part(bzip2 WITH LINKS BZip2::BZip2)
  list(APPEND ENDOCAST_CODECS endocast::bzip2)
endif()

# DICOM series through GDCM (Debian's libgdcm-dev); the core never includes it.
find_package(GDCM QUIET)
if(GDCM_FOUND)
  endocast_add_part(dicom WITH LINKS gdcmMSFF)
  target_include_directories(endocast_dicom SYSTEM INTERFACE ${GDCM_INCLUDE_DIRS})
  set(ENDOCAST_HAVE_DICOM ON)
else()
  message(STATUS "endocast: GDCM not found (libgdcm-dev): DICOM series will not be read")
endif()

# Mesh export through OpenMesh (Debian's libopenmesh-dev; its config has no version file).
find_package(OpenMesh QUIET)
if(OpenMesh_FOUND OR TARGET OpenMeshCore)
  endocast_add_part(openmesh LINKS OpenMeshCore)
  set(ENDOCAST_HAVE_OPENMESH ON)
else()
  set(ENDOCAST_HAVE_OPENMESH OFF)
  message(STATUS "endocast: no OpenMesh: mesh export is left out")
endif()

# OpenGL through a function loader generated offline by glad (python3-glad), for the GPU path.
find_package(OpenGL COMPONENTS EGL)
find_program(ENDOCAST_GLAD_EXECUTABLE glad)
if(OpenGL_EGL_FOUND AND ENDOCAST_GLAD_EXECUTABLE)
  enable_language(C)
  set(_glad_dir ${CMAKE_CURRENT_BINARY_DIR}/glad)
  add_custom_command(
    OUTPUT ${_glad_dir}/src/gl.c ${_glad_dir}/include/glad/gl.h
    COMMAND ${ENDOCAST_GLAD_EXECUTABLE} --quiet --reproducible --api gl:core=4.5 --extensions= --out-path ${_glad_dir} c --loader
    COMMENT "Generating the OpenGL 4.5 core loader with glad")
  add_library(endocast_glad STATIC ${_glad_dir}/src/gl.c)
  # installed beside the headers, under endocast/third_party, so that it cannot shadow a
  # consumer's own glad
  target_include_directories(endocast_glad PUBLIC $<BUILD_INTERFACE:${_glad_dir}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/endocast/third_party>)
  target_link_libraries(endocast_glad PUBLIC OpenGL::EGL ${CMAKE_DL_LIBS})
  set_target_properties(endocast_glad PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME glad)
  # the GPU path: headers in include/endocast/gl/ and the emitted ray program
  endocast_add_part(gl LINKS endocast_glad)
  set(ENDOCAST_HAVE_GL ON)
else()
  set(ENDOCAST_HAVE_GL OFF)
  message(STATUS "endocast: no EGL or no glad: the GPU path and its tests are left out")
endif()

if(ENDOCAST_BUILD_TESTS OR ENDOCAST_BUILD_DEMO OR ENDOCAST_BUILD_BENCHMARKS)
  find_package(Threads REQUIRED)
  add_library(endocast_dev_flags INTERFACE)
  target_compile_options(endocast_dev_flags INTERFACE
    -Wall -Wextra -Wpedantic -Wconversion -Wshadow)
  if(ENDOCAST_WERROR)
    target_compile_options(endocast_dev_flags INTERFACE -Werror)
  endif()
  if(ENDOCAST_HAVE_OPENMESH AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # OpenMesh's VectorT leaves a default-constructed vector uninitialised on purpose, and g++ 12
    # then warns inside OpenMesh's PropertyT<Vec3f>::push_back in every translation unit that adds
    # mesh vertices. The clang build (the asan preset) keeps its uninitialised-value warnings.
    target_compile_options(endocast_dev_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
  if(ENDOCAST_SANITIZE)
    target_compile_options(endocast_dev_flags INTERFACE
      -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(endocast_dev_flags INTERFACE -fsanitize=address,undefined)
  endif()
  if(ENDOCAST_SANITIZE_THREAD)
    target_compile_options(endocast_dev_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(endocast_dev_flags INTERFACE -fsanitize=thread)
  endif()
endif()

# Installation: headers, the single header, CMake package and pkg-config file.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/endocast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES single_include/endocast/endocast.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/endocast/single)
set(_endocast_exported endocast)
foreach(_optional endocast_zlib endocast_bzip2 endocast_dicom)
  if(TARGET ${_optional})
    list(APPEND _endocast_exported ${_optional})
  endif()
endforeach()
if(TARGET endocast_openmesh)
  list(APPEND _endocast_exported endocast_openmesh)
endif()
if(TARGET endocast_gl)
  list(APPEND _endocast_exported endocast_gl endocast_glad)
  install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/glad/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/endocast/third_party)
endif()
install(TARGETS ${_endocast_exported} EXPORT endocastTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(_endocast_cmake_dir ${CMAKE_INSTALL_DATADIR}/endocast/cmake)
install(EXPORT endocastTargets NAMESPACE endocast:: DESTINATION ${_endocast_cmake_dir})
configure_package_config_file(tools/cmake/endocastConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/endocastConfig.cmake
                              INSTALL_DESTINATION ${_endocast_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/endocastConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/endocastConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/endocastConfigVersion.cmake
        DESTINATION ${_endocast_cmake_dir})
configure_file(tools/cmake/endocast.pc.in ${CMAKE_CURRENT_BINARY_DIR}/endocast.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/endocast.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)

if(ENDOCAST_BUILD_DEMO)
  add_subdirectory(demo)
endif()
# the Python module; not under the sanitizers (a Python interpreter would have to preload them)
set(ENDOCAST_HAVE_PYTHON OFF)
if(ENDOCAST_BUILD_PYTHON AND NOT ENDOCAST_SANITIZE AND NOT ENDOCAST_SANITIZE_THREAD)
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    find_package(Threads REQUIRED)
    add_subdirectory(python)
    set(ENDOCAST_HAVE_PYTHON ON)
  else()
    message(STATUS "endocast: no pybind11 (pybind11-dev) or no Python headers (python3-dev): the Python module is left out")
  endif()
endif()
if(ENDOCAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(docs/examples)
endif()
if(ENDOCAST_BUILD_BENCHMARKS)
  add_subdirectory(tests/benchmarks)
endif()
