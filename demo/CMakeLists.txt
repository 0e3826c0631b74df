# argument parsing on CLI11, for the tools only: the headers never include it
find_package(CLI11 2.1 CONFIG QUIET)
if(NOT CLI11_FOUND)
  message(FATAL_ERROR "The endocast tools parse their command lines with CLI11, which was not found. "
                      "Install it (Debian: apt-get install libcli11-dev, or run tools/install-deps), "
                      "or configure with -DENDOCAST_BUILD_DEMO=OFF for the headers, tests and benchmarks only.")
endif()
# What the command-line tool, the reports and the viewer share (demo/common/): argument
# parsing, input loading (a file, a DICOM folder or the phantom), progress lines, and the
# procedural textures (the viewer draws the polyp lookup that the cleansing report measures).
add_library(endocast_tool_common STATIC common/arguments.cpp common/input.cpp common/procedural_textures.cpp)
target_include_directories(endocast_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(endocast_tool_common PUBLIC ${ENDOCAST_CODECS} endocast_dev_flags Threads::Threads PRIVATE CLI11::CLI11)
if(ENDOCAST_HAVE_DICOM)
  target_link_libraries(endocast_tool_common PUBLIC endocast::dicom)
endif()

# The report generators of `endocast report` (demo/report/): a library beside the tool's core.
add_library(endocast_reports STATIC report/report.cpp report/report_kernels.cpp report/report_cleansing.cpp
            report/report_volume_cleansing.cpp report/report_polyps.cpp)
target_include_directories(endocast_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/report)
target_link_libraries(endocast_reports PUBLIC endocast_tool_common ${ENDOCAST_CODECS} endocast_dev_flags Threads::Threads)
if(ENDOCAST_HAVE_OPENMESH)
  target_sources(endocast_reports PRIVATE report/report_mesh.cpp)
  target_link_libraries(endocast_reports PUBLIC endocast::openmesh)
  target_compile_definitions(endocast_reports PUBLIC ENDOCAST_CLI_WITH_OPENMESH=1)
endif()

# The command-line tool (demo/cli/): one file per command, a table of them (commands.cpp).
add_executable(endocast_cli
  cli/main.cpp
  cli/commands.cpp
  cli/phantom_command.cpp
  cli/info_command.cpp
  cli/slice_command.cpp
  cli/convert_command.cpp
  cli/render_command.cpp
  cli/render_options.cpp
  cli/centreline_command.cpp
  cli/flythrough_command.cpp
  cli/coverage_command.cpp
  cli/cleanse_command.cpp
  cli/polyps_command.cpp
  cli/report_command.cpp)
set_target_properties(endocast_cli PROPERTIES OUTPUT_NAME endocast)
if(ENDOCAST_HAVE_OPENMESH)
  target_sources(endocast_cli PRIVATE cli/export_mesh_command.cpp)
  target_link_libraries(endocast_cli PRIVATE endocast::openmesh)
  target_compile_definitions(endocast_cli PRIVATE ENDOCAST_CLI_WITH_OPENMESH=1)
endif()
target_compile_definitions(endocast_cli PRIVATE ENDOCAST_VERSION="${PROJECT_VERSION}")
target_link_libraries(endocast_cli PRIVATE endocast_reports endocast_tool_common ${ENDOCAST_CODECS} endocast_dev_flags Threads::Threads)
install(TARGETS endocast_cli RUNTIME DESTINATION bin)

# The viewer: GLFW window, Dear ImGui (Debian's libimgui-dev, through pkg-config), the GPU path.
find_package(glfw3 QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
endif()
if(ENDOCAST_HAVE_GL AND glfw3_FOUND AND IMGUI_FOUND)
  # the viewer's GLSL (shaders/) becomes a header of string literals, rewritten when a file changes
  set(_shader_dir ${PROJECT_SOURCE_DIR}/shaders)
  set(_shader_header "#pragma once\n// Generated from shaders/ by demo/CMakeLists.txt: do not edit.\nnamespace endocast::viewer::shader_sources {\n")
  foreach(_pair fullscreen:fullscreen.vert gbuffer_access:gbuffer_access.glsl perlin_noise:perlin_noise.glsl
                ambient_occlusion:ambient_occlusion.frag deferred_shading:deferred_shading.frag)
    string(REPLACE ":" ";" _pair ${_pair})
    list(GET _pair 0 _name)
    list(GET _pair 1 _file)
    file(READ ${_shader_dir}/${_file} _text)
    string(APPEND _shader_header "inline const char* const ${_name} = R\"ENDOCAST_GLSL(${_text})ENDOCAST_GLSL\";\n")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_shader_dir}/${_file})
  endforeach()
  string(APPEND _shader_header "}  // namespace endocast::viewer::shader_sources\n")
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_shaders.hpp CONTENT "${_shader_header}" @ONLY)

  add_library(endocast_viewer_core STATIC
    viewer/viewer_settings.cpp
    viewer/fly_camera.cpp
    viewer/shading_source.cpp
    viewer/seen_wall.cpp)
  target_link_libraries(endocast_viewer_core PUBLIC endocast::endocast endocast_tool_common endocast_dev_flags)
  target_include_directories(endocast_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  target_include_directories(endocast_viewer_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

  add_executable(endocast_viewer
    viewer/main.cpp
    viewer/viewer_options.cpp
    viewer/viewer_window.cpp
    viewer/scene.cpp
    viewer/frame_renderer.cpp)
  set_target_properties(endocast_viewer PROPERTIES OUTPUT_NAME endocast-viewer)
  target_link_libraries(endocast_viewer PRIVATE endocast_viewer_core endocast_tool_common endocast::gl glfw PkgConfig::IMGUI
                        endocast_dev_flags Threads::Threads)
  install(TARGETS endocast_viewer RUNTIME DESTINATION bin)
  set(ENDOCAST_HAVE_VIEWER ON PARENT_SCOPE)
else()
  message(STATUS "endocast: no GLFW, Dear ImGui or GL path: the viewer is left out")
endif()
