# The viewer: its window-free parts, then the program itself (under Xvfb, and headless).
add_executable(test_viewer_core viewer_core_test.cpp)
target_link_libraries(test_viewer_core PRIVATE endocast_viewer_core GTest::gtest_main)
target_compile_definitions(test_viewer_core PRIVATE ENDOCAST_TEST_TMP="${CMAKE_BINARY_DIR}/tests/tmp")
gtest_discover_tests(test_viewer_core)

set(viewer $<TARGET_FILE:endocast_viewer>)
set(expect ${PROJECT_SOURCE_DIR}/tests/cli/expect.sh)
set(out ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${out})
set(small --no-settings --phantom-size 96 --spacing 1.8 --size 128x128)
function(viewer_test name status pattern)
  add_test(NAME viewer.${name} COMMAND ${expect} ${status} ${pattern} ${ARGN})
  # Mesa keeps some allocations until exit: not ours
  set_tests_properties(viewer.${name} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endfunction()
viewer_test(help 0 "Usage: endocast-viewer" ${viewer} --help)
viewer_test(no_display 1 "no display [(]DISPLAY is not set" env -u DISPLAY ${viewer} ${small})
# issue 29: the viewer's own words first, GLFW's after them as the detail
add_test(NAME viewer.no_display_says_why_first
         COMMAND sh -c "env -u DISPLAY '${viewer}' --no-settings 2>&1 | head -n 1 | grep -q '^endocast-viewer: no display'")
viewer_test(headless 0 "llvmpipe|rays .* ms.*wrote .*headless.png" ${viewer} ${small} --headless --screenshot ${out}/headless.png)
# issue 23: what the reader saw, tinted, and the visit of the next unseen patch
viewer_test(coverage 0 "coverage: seen [0-9.]+ % of [0-9]+ mm.2 of wall"
            ${viewer} ${small} --headless --screenshot ${out}/coverage.png --fly --frames 10 --coverage)
viewer_test(coverage_visit 0 "visiting an unseen patch of [0-9]+ mm.2 at [0-9]+ mm along the centreline"
            ${viewer} ${small} --headless --screenshot ${out}/coverage_visit.png --fly --frames 10 --visit-unseen 1)
# issue 25: the polyp candidates marked, visited and judged
add_test(NAME viewer.polyp_marks COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/polyp_marks.py ${viewer} ${out}/polyps)
set_tests_properties(viewer.polyp_marks PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0" TIMEOUT 600)
viewer_test(polyp_verdict_needs_screenshot 2 "--visit-polyp, --accept and --reject need --screenshot" ${viewer} ${small} --accept 1)
viewer_test(visit_needs_screenshot 2 "--visit-unseen needs --screenshot" ${viewer} ${small} --visit-unseen 1)
viewer_test(headless_needs_screenshot 2 "--headless needs --screenshot" ${viewer} --headless)
viewer_test(eye_outside 1 "eye lies outside the volume" ${viewer} ${small} --headless --screenshot ${out}/x.png --eye 1e4,0,0 --look 0,0,1)
# issue 28: a black picture says why (the eye in the phantom's tissue, as cli.render_eye_in_tissue)
viewer_test(eye_in_tissue 0 "warning: the eye lies in tissue [(][0-9-]+ HU there, at or above the wall's threshold -?[0-9]+ HU[)]"
            ${viewer} ${small} --headless --screenshot ${out}/eye_in_tissue.png --eye 72,110,96 --look 0,0,1)
# issue 29: the MPR plane of the cleansed volume, or why there is none (the head has no colon)
viewer_test(mpr_cleansed 0 "MPR plane: the cleansed volume [(][1-9][0-9]* tagged voxels"
            ${viewer} ${small} --headless --screenshot ${out}/mpr_cleansed.png --set mpr_plane=1 --set mpr_cleansed=1)
viewer_test(mpr_cleansed_no_lumen 0 "warning: MPR plane: no cleansed volume: cleanse: "
            ${viewer} ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --no-settings --size 96x96 --headless
            --screenshot ${out}/head_mpr.png --set mpr_plane=1 --set mpr_cleansed=1)
viewer_test(bad_pose 1 "there is no pose 99" ${viewer} ${small} --headless --screenshot ${out}/x.png --pose 99)
viewer_test(bad_set 2 "--set k: 1e\\+09 is outside" ${viewer} ${small} --headless --screenshot ${out}/x.png --set k=1e9)
viewer_test(missing_file 1 "nowhere.nrrd" ${viewer} nowhere.nrrd --no-settings --headless --screenshot ${out}/x.png)
viewer_test(size_conflict 2 "--phantom-size" ${viewer} --phantom --size 64 --headless --screenshot ${out}/x.png)
add_test(NAME viewer.bad_settings_file
         COMMAND sh -c "printf 'fov_degrees = 100\\nk = lots\\nao_radius_mm = -3\\n' > ${out}/bad.conf && ${expect} 0 'bad.conf:3: -3 is outside \\[0.5, 30\\]: ignored' ${viewer} --settings ${out}/bad.conf --phantom-size 96 --spacing 1.8 --size 128x128 --headless --screenshot ${out}/bad.png")
set_tests_properties(viewer.bad_settings_file PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

if(ENDOCAST_XVFB_RUN)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
  add_executable(test_viewer_effects viewer_effects_test.cpp)
  target_link_libraries(test_viewer_effects PRIVATE PkgConfig::STB GTest::gtest_main)
  target_compile_features(test_viewer_effects PRIVATE cxx_std_17)
  target_compile_definitions(test_viewer_effects PRIVATE ENDOCAST_VIEWER="$<TARGET_FILE:endocast_viewer>"
                             ENDOCAST_TEST_TMP="${CMAKE_BINARY_DIR}/tests/tmp")
  add_dependencies(test_viewer_effects endocast_viewer)
  add_test(NAME viewer.effects_in_a_window
           COMMAND ${ENDOCAST_XVFB_RUN} -a -s "-screen 0 640x480x24" $<TARGET_FILE:test_viewer_effects>)
  set_tests_properties(viewer.effects_in_a_window PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0" TIMEOUT 600
                       RESOURCE_LOCK xvfb)
endif()
# real CT that is no colon (the head), and a tiny volume of NaN voxels: defined pictures, exit 0
viewer_test(real_file 0 "wrote .*head.png" ${viewer} ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --no-settings --size 96x96
            --headless --screenshot ${out}/head.png)
add_test(NAME viewer.nan_volume
         COMMAND sh -c "printf 'NRRD0004\\ntype: float\\ndimension: 3\\nsizes: 2 2 2\\nencoding: raw\\nendian: little\\n\\n' > ${out}/nan.nrrd && for i in 1 2 3 4 5 6 7 8; do printf '\\000\\000\\300\\177' >> ${out}/nan.nrrd; done && ${expect} 0 'wrote .*nan.png' ${viewer} ${out}/nan.nrrd --no-settings --size 64x64 --headless --screenshot ${out}/nan.png")
set_tests_properties(viewer.real_file viewer.nan_volume PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

# issue 29: the docs' gallery is what the viewer draws now: three of its pictures drawn again by
# tools/make-gallery and compared (a mirrored or stale picture is 4 to 21 grey levels away on
# average; the plain build only, a sanitizer's would only be slower)
if(NOT ENDOCAST_SANITIZE AND NOT ENDOCAST_SANITIZE_THREAD AND NOT ENDOCAST_TEST_SINGLE_HEADER)
  add_test(NAME docs.gallery_pictures
           COMMAND sh -c "'${PROJECT_SOURCE_DIR}/tools/make-gallery' '${CMAKE_BINARY_DIR}' '${out}/gallery' phong fluid polyps && for n in phong fluid polyps; do python3 '${PROJECT_SOURCE_DIR}/tools/compare-png' '${PROJECT_SOURCE_DIR}/docs/images/viewer/'$n.png '${out}/gallery/'$n.png || exit 1; done")
endif()
