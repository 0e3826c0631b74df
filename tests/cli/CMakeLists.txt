# The command-line tool: exit statuses, messages, and its files.
set(expect ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
set(tool $<TARGET_FILE:endocast_cli>)
set(out ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${out})

function(cli_test name status pattern)
  add_test(NAME cli.${name} COMMAND ${expect} ${status} ${pattern} ${ARGN})
endfunction()
# NAME.py TOOL OUT_DIR [VIEWER]: a script that tries the viewer as well where this build has one
function(cli_script_with_viewer name dir)
  set(command /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py ${tool} ${out}/${dir})
  if(TARGET endocast_viewer)
    add_test(NAME cli.${name} COMMAND ${command} $<TARGET_FILE:endocast_viewer>)
    set_tests_properties(cli.${name} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")  # Mesa's allocations
  else()
    add_test(NAME cli.${name} COMMAND ${command})
  endif()
endfunction()

cli_test(version 0 "^endocast [0-9]+\\.[0-9]+\\.[0-9]+" ${tool} --version)
cli_test(help 0 "Commands:" ${tool} --help)
foreach(cmd phantom info slice cleanse polyps)
  cli_test(help_${cmd} 0 "Usage: endocast ${cmd}" ${tool} ${cmd} --help)
endforeach()
cli_test(no_arguments 2 "Usage: endocast COMMAND" ${tool})
cli_test(unknown_command 2 "unknown command 'frobnicate'" ${tool} frobnicate)
cli_test(unknown_option 2 "unknown option --colour" ${tool} info --phantom --colour red)
cli_test(bad_size 2 "--phantom-size expects N or XxYxZ" ${tool} phantom --phantom-size 12x12)
cli_test(small_phantom 2 "too small|16..2048" ${tool} phantom --phantom-size 8)
cli_test(missing_value 2 "--out needs a value" ${tool} slice --phantom --out)
cli_test(missing_file 1 "nowhere.nrrd: file does not exist" ${tool} info nowhere.nrrd)
cli_test(raw_needs_type 2 "--raw-type is required" ${tool} info ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.1 --raw-size 64x64x1)
cli_test(raw_wrong_size 1 "has 8192 bytes, but the stated layout needs 16384"
         ${tool} info ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.1 --raw-size 64x64x2 --raw-type int16)
cli_test(raw_slice 0 "64 x 64 x 1 voxels"
         ${tool} info ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.1 --raw-size 64x64x1 --raw-type int16)
cli_test(info_real 0 "64 x 64 x 93 voxels.*" ${tool} info ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr)

cli_test(phantom_write 0 "wrote +.*p.nhdr"
         ${tool} phantom --phantom-size 96x96x128 --spacing 1.5 --out ${out}/p.nhdr --compress --slice ${out}/p.png)
cli_test(phantom_info 0 "96 x 96 x 128 voxels.*" ${tool} info ${out}/p.nhdr)
cli_test(phantom_json 0 "^ok" python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_ground_truth.py ${out}/p.json 8)
cli_test(slice_file 0 "wrote .*s.png: y slice" ${tool} slice ${out}/p.nhdr --axis y --at 70,60,90 --out ${out}/s.png)
cli_test(slice_outside 2 "--at lies outside" ${tool} slice ${out}/p.nhdr --axis y --at 70,-60,90 --out ${out}/t.png)
# issue 29: NIfTI out, read back in the same LPS frame (the info line with the extent matches)
cli_test(convert_nifti 0 "wrote .*p.nii.gz from .*p.nhdr [(]int16 HU[)]" ${tool} convert ${out}/p.nhdr ${out}/p.nii.gz)
cli_test(convert_nifti_info 0 "direction +[(]1, 0, 0[)] [(]0, -1, 0[)] [(]0, 0, 1[)]" ${tool} info ${out}/p.nii.gz)
cli_test(convert_nifti_compress 1 "a compressed NIfTI file is named .nii.gz" ${tool} convert ${out}/p.nhdr ${out}/p.nii --compress)
# issue 29: export-mesh finds the lumen of a file itself (no --seed), or says there is none
if(ENDOCAST_HAVE_OPENMESH)
  cli_test(export_mesh_finds_lumen 0 "lumen: 1 centreline segment, [0-9]+ mm, as seeds"
           ${tool} export-mesh ${out}/p.nhdr ${out}/p_wall.ply)
  cli_test(export_mesh_no_lumen 1 "no colon lumen found to mesh .*give a point in the lumen with --seed"
           ${tool} export-mesh ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr ${out}/head_wall.ply)
  set_tests_properties(cli.export_mesh_finds_lumen PROPERTIES FIXTURES_REQUIRED phantom_files)
endif()
set_tests_properties(cli.phantom_write PROPERTIES FIXTURES_SETUP phantom_files)
set_tests_properties(cli.convert_nifti PROPERTIES FIXTURES_REQUIRED phantom_files FIXTURES_SETUP nifti_file)
set_tests_properties(cli.convert_nifti_info PROPERTIES FIXTURES_REQUIRED nifti_file)
# issue 29: slices in patient planes, the radiological convention, whatever the storage order
cli_test(slice_plane 0 "sagittal slice of .*p.nhdr through [(].*[)] mm LPS, .* A on the left, P on the right, S up"
         ${tool} slice ${out}/p.nhdr --plane sagittal --out ${out}/sagittal.png)
cli_test(slice_plane_axial 0 "axial slice .* R on the left, L on the right, A up" ${tool} slice ${out}/p.nhdr --plane axial --out ${out}/axial.png)
cli_test(slice_plane_and_axis 2 "--plane is a patient plane: not with --axis or --index"
         ${tool} slice ${out}/p.nhdr --plane axial --axis z --out ${out}/x.png)
cli_test(slice_plane_outside 2 "--at: the slice's point lies outside the volume"
         ${tool} slice ${out}/p.nhdr --plane axial --at 0,0,5000 --out ${out}/x.png)
set_tests_properties(cli.phantom_info cli.phantom_json cli.slice_file cli.slice_outside cli.convert_nifti_compress
                     cli.slice_plane cli.slice_plane_axial cli.slice_plane_and_axis cli.slice_plane_outside
                     PROPERTIES FIXTURES_REQUIRED phantom_files)

# the tools that define the formats read what endocast writes, and endocast reads what they write
add_test(NAME io.reference_tools COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/io/reference_tools.py
         ${tool} ${CMAKE_CURRENT_BINARY_DIR}/reference)
set_tests_properties(io.reference_tools PROPERTIES SKIP_RETURN_CODE 77)

# rendering
cli_test(render_phantom 0 "rendered 64 x 48 \\(cleansing, fisheye\\)"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 3 --size-px 64x48 --out-dir ${out}/render)
cli_test(render_baseline 0 "rendered 32 x 32 \\(baseline, pinhole\\)"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --baseline --pinhole --fov 90 --size-px 32x32 --out-dir ${out}/render_base)
cli_test(render_baseline_plans_no_curvature 0 "curvature no"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --baseline --size-px 16x16 --out-dir ${out}/render_base_flat)
cli_test(render_baseline_curvature_asked 0 "curvature yes"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --baseline --curvature --size-px 16x16 --out-dir ${out}/render_base_curv)
cli_test(render_cleansed 0 "rendered 64 x 48 \\(the cleansed volume, fisheye\\) in [0-9.]+ ms: [0-9]+ surface pixels, [1-9][0-9]* reconstructed"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 3 --size-px 64x48 --cleansed --out-dir ${out}/render_cleansed)
cli_test(render_cleansed_not_baseline 2 "--cleansed and --baseline contradict"
         ${tool} render --phantom --phantom-size 96x96x128 --cleansed --baseline --out-dir ${out}/render_bad)
cli_test(render_band_needs_cleansed 2 "give --cleansed too"
         ${tool} render --phantom --phantom-size 96x96x128 --band 2 --out-dir ${out}/render_bad)
cli_test(render_curvature_contradiction 2 "contradict"
         ${tool} render --phantom --phantom-size 96x96x128 --curvature --no-curvature --out-dir ${out}/render_bad)
cli_test(render_eye_outside 1 "lies outside the volume"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye -50,0,0 --look 1,0,0 --out-dir ${out}/render_bad)
cli_test(render_needs_camera 2 "give the camera" ${tool} render ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --out-dir ${out}/render_bad)
cli_test(render_bad_pose 2 "--pose must be in" ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 99 --out-dir ${out}/render_bad)
cli_test(render_parallel_up 2 "parallel" ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye 70,60,90 --look 0,1,0 --up 0,2,0 --out-dir ${out}/render_bad)
add_test(NAME cli.render_files COMMAND ${CMAKE_COMMAND} -E cat ${out}/render/shaded.png ${out}/render/depth.nrrd ${out}/render/normal.nrrd)
set_tests_properties(cli.render_phantom PROPERTIES FIXTURES_SETUP render_files)
set_tests_properties(cli.render_files PROPERTIES FIXTURES_REQUIRED render_files)

# mesh export
if(ENDOCAST_HAVE_OPENMESH)
  cli_test(export_mesh 0 "wrote .*wall.ply"
           ${tool} export-mesh --phantom --phantom-size 96x96x128 --spacing 1.5 ${out}/wall.ply --binary)
  cli_test(export_mesh_obj 0 "wrote .*wall.obj" ${tool} export-mesh --phantom --phantom-size 96x96x128 --spacing 1.5 ${out}/wall.obj)
  cli_test(export_mesh_bad_format 1 "unknown mesh format" ${tool} export-mesh --phantom --phantom-size 96x96x128 --spacing 1.5 ${out}/wall.vtk)
  cli_test(export_mesh_seed_in_tissue 1 "seed point lies in tissue"
           ${tool} export-mesh ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr ${out}/h.ply --seed 100,100,70 --iso 500 --second-iso 3000)
  add_test(NAME cli.vtk_reads_meshes COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vtk_reads_meshes.py
           ${tool} ${CMAKE_CURRENT_BINARY_DIR}/vtk_meshes)
  set_tests_properties(cli.vtk_reads_meshes PROPERTIES SKIP_RETURN_CODE 77)
  cli_test(render_view_mesh 0 "wrote .*view.ply: [0-9]+ vertices"
           ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 3 --size-px 48x48 --out-dir ${out}/render_mesh --mesh ${out}/view.ply)
endif()

# issue 12: presets, the tagging measurement, the derived parameters
cli_test(phantom_preset 0 "spacing 1.5 x 1.5 x 1.5 mm" ${tool} phantom --preset clinical --phantom-size 96x96x128 --spacing 1.5)
cli_test(phantom_bad_preset 2 "unknown preset 'banana'" ${tool} phantom --preset banana)
cli_test(info_tagging 0 "air noise +SD [0-9.]+ HU.*" ${tool} info --phantom --preset clinical --tagging)
cli_test(render_prints_parameters 0 "parameters: classifier levels. iso -?[0-9]+ HU, second iso [0-9]+ HU"
         ${tool} render --phantom --preset clinical --pose 3 --size-px 32x32 --out-dir ${out}/render_preset)
cli_test(render_paper_classifier 0 "parameters: classifier paper. iso -500 HU, second iso 300 HU"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 3 --size-px 32x32 --classifier paper --out-dir ${out}/render_paper)
cli_test(render_bad_classifier 2 "--classifier must be levels or paper" ${tool} render --phantom --classifier banana --out-dir ${out}/render_bad)
# issue 15: a command never writes over a file it reads
cli_test(convert_input_kept 1 "which this command reads"
         ${tool} convert ${out}/p.nhdr ${out}/p.nhdr)
set_tests_properties(cli.convert_input_kept PROPERTIES FIXTURES_REQUIRED phantom_files)
cli_test(render_out_dir_is_a_file 1 "--out-dir names a file, not a folder"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 3 --size-px 16x16 --out-dir ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
cli_test(render_failure_leaves_no_folder 0 "^none"
         sh -c "${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye -50,0,0 --look 1,0,0 --out-dir ${out}/render_never >/dev/null 2>&1 || (test -e ${out}/render_never && echo exists || echo none)")

# issue 13: real scans in (DICOM series supine and prone, frames, gravity, centreline, HU check)
if(ENDOCAST_HAVE_DICOM)
  add_test(NAME cli.real_scans COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/real_scans.py
           ${tool} ${PROJECT_SOURCE_DIR} ${ENDOCAST_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/real_scans
           $<$<TARGET_EXISTS:endocast_viewer>:$<TARGET_FILE:endocast_viewer>>)
  # the viewer step runs Mesa's EGL, which keeps a few allocations until exit: not our leak
  set_tests_properties(cli.real_scans PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
cli_test(centreline_phantom 0 "wrote .*cl.json and .*cl.vtp"
         ${tool} centreline --phantom --phantom-size 96x96x128 --spacing 1.5 --out ${out}/cl.json --vtp ${out}/cl.vtp)
cli_test(centreline_no_lumen 1 "no colon lumen found" ${tool} centreline --phantom --phantom-size 96x96x128 --spacing 1.5
         --air -2000 --fluid 5000 --out ${out}/none.json)
cli_test(bad_patient_position 2 "--patient-position must be supine, prone" ${tool} render --phantom --phantom-size 96x96x128
         --spacing 1.5 --patient-position upside-down --out-dir ${out}/render_bad)
# issue 29: a view comes back from its camera file
cli_script_with_viewer(camera_round_trip camera)
# issue 29: the centreline as a Slicer Markups curve
add_test(NAME cli.centreline_markups COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/centreline_markups.py ${tool} ${out}/markups)
cli_test(help_centreline 0 "Usage: endocast centreline" ${tool} centreline --help)
# issue 29: without --up the camera's up is against gravity: fluid at the bottom of the picture
add_test(NAME cli.up_against_gravity COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/up_against_gravity.py ${tool} ${out}/up)
# issue 23: the fly-through both ways along the whole centreline
cli_test(flythrough_phantom 0 "retrograde: [0-9]+ frames of 48 x 48"
         ${tool} flythrough --phantom --phantom-size 96x96x128 --spacing 1.5 --step 25 --size-px 48x48 --no-mp4 --out-dir ${out}/fly)
add_test(NAME cli.flythrough_files COMMAND ${CMAKE_COMMAND} -E cat ${out}/fly/antegrade/frame_00000.png ${out}/fly/retrograde/frame_00001.png)
set_tests_properties(cli.flythrough_phantom PROPERTIES FIXTURES_SETUP flythrough_files)
set_tests_properties(cli.flythrough_files PROPERTIES FIXTURES_REQUIRED flythrough_files)
cli_test(flythrough_bad_direction 2 "--direction must be antegrade, retrograde or both"
         ${tool} flythrough --phantom --phantom-size 96x96x128 --direction sideways --out-dir ${out}/fly_bad)
cli_test(help_flythrough 0 "Usage: endocast flythrough" ${tool} flythrough --help)
# issue 28: a render that shows nothing says why
cli_test(render_eye_in_tissue 0 "the eye lies in tissue .*: 208 of the pixels show no lumen"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye 72,110,96 --look 0,0,1 --size-px 16x16 --out-dir ${out}/render_in_tissue)
cli_test(render_eye_in_tissue_counts 0 "rendered 16 x 16 .*: 0 surface pixels"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye 72,110,96 --look 0,0,1 --size-px 16x16 --out-dir ${out}/render_in_tissue_counts)
cli_test(render_no_surface 0 "no ray met a surface [(]first threshold 3000 HU, second 3100 HU[)]"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --pose 0 --iso 3000 --second-iso 3100 --size-px 16x16 --out-dir ${out}/render_no_surface)
# issue 28: numbers in messages as short as they read back (1e300 had 301 digits)
cli_test(render_eye_far_outside 1 "the eye [(]1e[+]300, 0, 0[)] mm lies outside the volume"
         ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5 --eye 1e300,0,0 --look 0,0,1 --size-px 8x8 --out-dir ${out}/render_far)
# issue 28: messages safe for the terminal and short, and a write cut by ulimit -f reported
cli_script_with_viewer(hostile_messages hostile)
# issue 28: non-finite voxels never reach a statistic, a decision or a mesh
if(ENDOCAST_HAVE_OPENMESH)
  add_test(NAME cli.non_finite_voxels COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/non_finite_voxels.py ${tool} ${out}/non_finite)
endif()
# issue 23: what the flights and visits see of the wall
add_test(NAME cli.coverage_json COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/coverage_json.py ${tool} ${out}/coverage)
cli_test(coverage_bad_incidence 2 "max incidence must be in [(]0, 90[)] degrees"
         ${tool} coverage --phantom --phantom-size 96x96x128 --spacing 1.5 --max-incidence 95 --out ${out}/coverage_bad.json)
cli_test(coverage_no_lumen 1 "no colon lumen found to examine: no air below"
         ${tool} coverage ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --out ${out}/coverage_head.json)
cli_test(coverage_needs_out 2 "--out" ${tool} coverage --phantom --phantom-size 96x96x128)
cli_test(help_coverage 0 "Usage: endocast coverage" ${tool} coverage --help)
find_program(ENDOCAST_FFMPEG ffmpeg)
if(ENDOCAST_FFMPEG)  # the MP4 only where the ffmpeg program is installed
  cli_test(flythrough_mp4 0 "wrote .*fly_mp4/retrograde.mp4"
           ${tool} flythrough --phantom --phantom-size 96x96x128 --spacing 1.5 --step 25 --size-px 48x48 --out-dir ${out}/fly_mp4)
endif()
# long work reports progress on stderr: plain lines when piped (after 0 s here, 2 s normally)
add_test(NAME cli.progress_when_piped COMMAND ${expect} 0 "generating the phantom: 100 % after" ${tool} phantom
         --phantom-size 96x96x128 --spacing 1.5)
set_tests_properties(cli.progress_when_piped PROPERTIES ENVIRONMENT "ENDOCAST_PROGRESS_AFTER_S=0")
if(ENDOCAST_HAVE_OPENMESH)
  add_test(NAME cli.progress_mesh COMMAND ${expect} 0 "extracting the wall: 100 % after" ${tool} export-mesh --phantom
           --phantom-size 96x96x128 --spacing 1.5 ${out}/progress.ply)
  set_tests_properties(cli.progress_mesh PROPERTIES ENVIRONMENT "ENDOCAST_PROGRESS_AFTER_S=0")
endif()
add_test(NAME cli.progress_centreline COMMAND ${expect} 0 "centreline: 100 % after" ${tool} centreline --phantom
         --phantom-size 96x96x128 --spacing 1.5 --out ${out}/progress-centreline.json)
set_tests_properties(cli.progress_centreline PROPERTIES ENVIRONMENT "ENDOCAST_PROGRESS_AFTER_S=0")
add_test(NAME cli.progress_reading COMMAND ${expect} 0 "reading .*quarter.nhdr: 100 % after" ${tool} info
         ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr)
set_tests_properties(cli.progress_reading PROPERTIES ENVIRONMENT "ENDOCAST_PROGRESS_AFTER_S=0")
# options: --opt=value, names of their own for the phantom's size and seed, --look-at
cli_test(option_equals_value 0 "phantom  96 x 96 x 128 voxels" ${tool} phantom --phantom-size=96x96x128 --spacing=1.5)
cli_test(flag_takes_no_value 2 "option --compress takes no value" ${tool} phantom --compress=yes)
cli_test(option_given_twice 2 "option --spacing is given twice" ${tool} phantom --spacing 1.5 --spacing 2)
cli_test(old_size_name 2 "the phantom's voxels are --phantom-size" ${tool} render --phantom --size 96 --out-dir ${out}/render_bad)
cli_test(old_seed_name 2 "the phantom's random seed is --phantom-seed" ${tool} info --phantom --seed 3)
cli_test(phantom_refuses_file_options 2 "unknown option --raw-size" ${tool} phantom --raw-size 4x4x4)
cli_test(render_look_at 0 "rendered 16 x 16" ${tool} render --phantom --phantom-size 96x96x128 --spacing 1.5
         --size-px 16x16 --out-dir ${out}/render_look_at --eye 60,60,60 --look-at 60,60,90)
cli_test(render_look_and_look_at 2 "--look \\(a direction\\) or --look-at \\(a point\\)" ${tool} render --phantom --phantom-size 96x96x128
         --spacing 1.5 --eye 60,60,60 --look 0,0,1 --look-at 60,60,90 --out-dir ${out}/render_bad)

# every command line the README and docs/ show runs as written (synopses: their options exist)
add_test(NAME docs.command_lines COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/docs/documented_commands.py
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/documented_commands ${tool}
         $<$<TARGET_EXISTS:endocast_viewer>:$<TARGET_FILE:endocast_viewer>>)
set_tests_properties(docs.command_lines PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0" TIMEOUT 1200)

# Gravity from the fluid levels (docs/real-scans.md "Gravity"): a prone phantom written as supine
# (a mislabelled scan) is rendered with the stated position and a warning naming both; written
# without orientation, with the gravity its levels show, said on stderr.
cli_test(gravity_prone_write 0 "wrote +.*prone.nhdr"
         ${tool} phantom --preset prone --phantom-size 96x96x128 --spacing 1.5 --out ${out}/prone.nhdr)
cli_test(gravity_prone_headers 0 "PatientPosition:=supine"
         sh -c "sed 's/PatientPosition:=prone/PatientPosition:=supine/' '${out}/prone.nhdr' > '${out}/mislabelled.nhdr' && grep -v 'PatientPosition\\|^space: ' '${out}/prone.nhdr' > '${out}/unoriented.nhdr' && cat '${out}/mislabelled.nhdr'")
cli_test(gravity_mislabelled 0 "states the patient lay supine \\(gravity \\(0, 1, 0\\) LPS\\), but its fluid levels show gravity \\(0, -1, 0\\) LPS.*mislabelled scan"
         ${tool} render ${out}/mislabelled.nhdr --on-centreline 0.5 --size-px 64x64 --out-dir ${out}/gravity_mislabelled)
cli_test(gravity_unoriented 0 "states no patient position. gravity \\(0, -1, 0\\) LPS is taken from its fluid levels"
         ${tool} render ${out}/unoriented.nhdr --on-centreline 0.5 --size-px 64x64 --out-dir ${out}/gravity_unoriented)
cli_test(gravity_info 0 "stated     supine: gravity \\(0, 1, 0\\), more than 45 degrees from what the fluid shows"
         ${tool} info ${out}/mislabelled.nhdr --tagging)
cli_test(gravity_no_fluid 0 "fluid levels do not show gravity \\(no fluid level found\\). gravity is taken as supine"
         ${tool} render ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --eye 100,100,50 --look 0,0,1 --size-px 32x32 --out-dir ${out}/gravity_no_fluid)
set_tests_properties(cli.gravity_prone_write PROPERTIES FIXTURES_SETUP prone_files)
set_tests_properties(cli.gravity_prone_headers PROPERTIES FIXTURES_SETUP prone_headers FIXTURES_REQUIRED prone_files)
set_tests_properties(cli.gravity_mislabelled cli.gravity_unoriented cli.gravity_info PROPERTIES FIXTURES_REQUIRED "prone_files;prone_headers")

# issue 29: the cleansed volume, written and shown
cli_test(cleanse 0 "cleansed in [0-9.]+ s: [1-9][0-9]* tagged voxels, [1-9][0-9]* of the air-fluid layer and [1-9][0-9]* of the wall"
         ${tool} cleanse --phantom --preset clinical --phantom-size 144x144x160 --out ${out}/cleansed.nii.gz --changes ${out}/changes.nrrd)
cli_test(cleanse_changes_read_back 0 "type +uint8" ${tool} info ${out}/changes.nrrd)
set_tests_properties(cli.cleanse PROPERTIES FIXTURES_SETUP cleansed_file)
set_tests_properties(cli.cleanse_changes_read_back PROPERTIES FIXTURES_REQUIRED cleansed_file)
cli_test(cleanse_needs_out 2 "option --out is required" ${tool} cleanse --phantom)
cli_test(cleanse_no_lumen 1 "no colon lumen found to cleanse" ${tool} cleanse ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --out ${out}/q.nrrd)
# issue 25: polyp candidates
cli_test(polyps 0 "^[1-9][0-9]* candidates at score >= 0.3 in [0-9.]+ s"
         ${tool} polyps --phantom --out ${out}/candidates.json --vtp ${out}/candidates.vtp)
add_test(NAME cli.polyps_json COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/polyps_json.py ${out}/candidates.json ${out}/candidates.vtp)
set_tests_properties(cli.polyps PROPERTIES FIXTURES_SETUP polyp_candidates)
set_tests_properties(cli.polyps_json PROPERTIES FIXTURES_REQUIRED polyp_candidates SKIP_RETURN_CODE 77)
cli_test(polyps_needs_out 2 "option --out is required" ${tool} polyps --phantom)
cli_test(polyps_bad_threshold 2 "--threshold must be 0..1" ${tool} polyps --phantom --threshold 2 --out ${out}/never.json)
cli_test(polyps_bad_diameters 2 "--min-diameter and --max-diameter" ${tool} polyps --phantom --min-diameter 9 --max-diameter 4 --out ${out}/never.json)
cli_test(polyps_no_lumen 1 "no colon lumen found to look for polyps in"
         ${tool} polyps ${ENDOCAST_SHARED_DATA}/vtk-headsq/quarter.nhdr --out ${out}/never.json)
cli_test(cleanse_bad_band 2 "--band must be in" ${tool} cleanse --phantom --phantom-size 96x96x128 --spacing 1.5 --band 0 --out ${out}/never.nrrd)
cli_test(cleanse_input_kept 1 "which this command reads" ${tool} cleanse ${out}/p.nhdr --out ${out}/p.nhdr)
set_tests_properties(cli.cleanse_input_kept PROPERTIES FIXTURES_REQUIRED phantom_files)
cli_test(slice_cleansed 0 "cleansed in [0-9.]+ s: [1-9][0-9]* tagged voxels"
         ${tool} slice --phantom --preset clinical --phantom-size 144x144x160 --cleansed --plane axial --out ${out}/cleansed.png)
cli_test(cleanse_changes_over_out 2 "--changes and --out name the same file"
         ${tool} cleanse --phantom --phantom-size 96x96x128 --spacing 1.5 --out ${out}/same.nrrd --changes ${out}/same.nrrd)
cli_test(report_cleanse 0 "wrote .*volume-cleansing-report.md and .*volume-cleansing-report.json"
         ${tool} report cleanse --presets paper --out-dir ${out}/report_cleanse)
cli_test(report_polyps 0 "over the 1 scans: 5/5 polyps >= 6 mm and 3/3 of 3-5 mm found. 0 false positives"
         ${tool} report polyps --presets paper --out-dir ${out}/report_polyps)
add_test(NAME cli.polyp_report_gaps COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/polyp_report_gaps.py ${tool} ${out}/report_gaps)
cli_test(report_bad_preset 2 "unknown preset .nowhere." ${tool} report polyps --presets nowhere --out-dir ${out}/never)
