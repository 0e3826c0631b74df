add_executable(endocast_cli
  cli/main.cpp
  cli/arguments.cpp
  cli/input.cpp
  cli/phantom_command.cpp
  cli/info_command.cpp
  cli/slice_command.cpp
  cli/convert_command.cpp
  cli/report.cpp
  cli/render_command.cpp
  cli/render_options.cpp
  cli/report_kernels.cpp
  cli/report_cleansing.cpp)
set_target_properties(endocast_cli PROPERTIES OUTPUT_NAME endocast)
if(ENDOCAST_HAVE_OPENMESH)
  target_sources(endocast_cli PRIVATE cli/export_mesh_command.cpp cli/report_mesh.cpp)
  target_link_libraries(endocast_cli PRIVATE endocast::openmesh)
  target_compile_definitions(endocast_cli PRIVATE ENDOCAST_CLI_WITH_OPENMESH=1)
endif()
target_compile_definitions(endocast_cli PRIVATE ENDOCAST_VERSION="${PROJECT_VERSION}")
target_link_libraries(endocast_cli PRIVATE endocast::zlib endocast_dev_flags Threads::Threads)
install(TARGETS endocast_cli RUNTIME DESTINATION bin)
