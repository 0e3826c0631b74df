# The documentation's examples: compiled and run by the tests, and their output must be the one
# the docs show (tools/check-doc-examples compares).
set(_doc_examples first_sample first_render phantom_truth)
foreach(e IN LISTS _doc_examples)
  add_executable(example_${e} ${e}.cpp)
  target_link_libraries(example_${e} PRIVATE endocast::zlib endocast_dev_flags Threads::Threads)
endforeach()
if(ENDOCAST_HAVE_OPENMESH)
  add_executable(example_first_mesh first_mesh.cpp)
  target_link_libraries(example_first_mesh PRIVATE endocast::openmesh endocast::zlib endocast_dev_flags Threads::Threads)
  list(APPEND _doc_examples first_mesh)
endif()
if(ENDOCAST_HAVE_GL)
  add_executable(example_gpu_render gpu_render.cpp)
  target_link_libraries(example_gpu_render PRIVATE endocast::gl endocast_dev_flags Threads::Threads)
  list(APPEND _doc_examples gpu_render)
endif()
set(_out ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${_out})
set(_args_first_sample ${PROJECT_SOURCE_DIR}/docs/examples/data/colon-small.nrrd)
set(_args_first_render ${_out}/first_render.png)
set(_args_first_mesh ${_out}/first_mesh.ply)
set(_args_gpu_render "")
set(_args_phantom_truth "")
foreach(e IN LISTS _doc_examples)
  add_test(NAME docs.example_${e}
           COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/check-doc-examples ${PROJECT_SOURCE_DIR}/docs ${e}
                   $<TARGET_FILE:example_${e}> ${_args_${e}})
  set_tests_properties(docs.example_${e} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endforeach()

# The docs' picture of the first render is what the example draws now (within 2 grey levels on
# average; a mirrored or stale picture is 17 to 20 away).
add_test(NAME docs.first_render_picture
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/compare-png ${PROJECT_SOURCE_DIR}/docs/images/first_render.png
                 ${_out}/first_render.png)
set_tests_properties(docs.example_first_render PROPERTIES FIXTURES_SETUP first_render_picture)
set_tests_properties(docs.first_render_picture PROPERTIES FIXTURES_REQUIRED first_render_picture)

# The same examples built against the single header alone (single_include/, whose forwarding
# headers carry each header's own name), with a bare compiler command line: they print what
# the docs show too. In the build that tests the single header (the `single` preset).
if(ENDOCAST_TEST_SINGLE_HEADER)
  get_target_property(_glm_dirs glm::glm INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _glm_dirs)
    set(_glm_dirs /usr/include)
  endif()
  list(GET _glm_dirs 0 _glm_dir)
  file(MAKE_DIRECTORY ${_out}/single)
  foreach(e first_sample first_render phantom_truth)
    string(REPLACE "${_out}/" "${_out}/single/" _single_args "${_args_${e}}")  # its own files: the tests run at once
    add_test(NAME docs.example_${e}_single_header
             COMMAND sh -c "${CMAKE_CXX_COMPILER} -std=c++17 -O1 -DENDOCAST_WITH_ZLIB=1 -I'${PROJECT_SOURCE_DIR}/single_include' -I'${_glm_dir}' '${CMAKE_CURRENT_SOURCE_DIR}/${e}.cpp' -o '${_out}/single/${e}' -lz -pthread && python3 '${PROJECT_SOURCE_DIR}/tools/check-doc-examples' '${PROJECT_SOURCE_DIR}/docs' ${e} '${_out}/single/${e}' ${_single_args}")
  endforeach()
endif()
