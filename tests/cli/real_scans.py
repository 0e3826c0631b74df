"""The path of a CT colonography user with DICOM series, supine and prone, through the command
line: list the series, convert them, find the centreline, render on it, export the wall, with
gravity from the Patient Position the series state. And the HU check on a scan stored without
a rescale. Exits 77 (skipped) without pydicom or VTK's python module.

usage: real_scans.py ENDOCAST_TOOL SOURCE_DIR SHARED_DATA OUT_DIR [VIEWER]
"""
import array
import json
import math
import os
import re
import shutil
import subprocess
import sys

from cli_test_support import import_or_skip

tool, source, shared, out = sys.argv[1:5]
viewer = sys.argv[5] if len(sys.argv) > 5 else None
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
pydicom, vtk = import_or_skip(("pydicom", "python3-pydicom"), ("vtk", "python3-vtk9"))
failures = []


def run(*args, status=0):
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != status:
        sys.exit(f"exit {result.returncode} (wanted {status}): {' '.join(args)}\n{result.stdout}{result.stderr}")
    return result.stdout + result.stderr


def path(name):
    return os.path.join(out, name)


def expect(text, pattern, what):
    if not re.search(pattern, text, re.S):
        failures.append(f"{what}: no match for {pattern!r} in:\n{text}")


size = ["--phantom-size", "128x128x120", "--spacing", "1.0,1.0,1.2"]
for preset, position, want_gravity in [("clinical", "HFS", "(0, 1, 0)"), ("prone", "HFP", "(0, -1, 0)")]:
    run(tool, "phantom", "--preset", preset, *size, "--out", path(f"{preset}.nrrd"))
    series = path(f"{preset}_dicom")
    run(sys.executable, os.path.join(source, "tools", "write-dicom-series"), "--position", position, "--shuffle", "3",
        path(f"{preset}.nrrd"), series)
    info = run(tool, "info", series)
    expect(info, r"series +1 in .*\n +[0-9.]+ +CT, 120 slices of 128 x 128, number 1, position " + position, "info lists")
    expect(info, "position +" + ("supine" if position == "HFS" else "prone"), "info position")
    expect(info, r"space +LPS", "info frame")
    expect(info, "looks like CT in HU", "info HU check")
    conv = path(f"{preset}_from_dicom.nrrd")
    run(tool, "convert", series, conv)
    header = open(conv, "rb").read(2000).decode("latin-1")
    expect(header, "space: left-posterior-superior", "converted frame")
    expect(header, "PatientPosition:=" + ("supine" if position == "HFS" else "prone"), "converted position")
    # the centreline: JSON and a VTK polyline that VTK reads
    text = run(tool, "centreline", series, "--out", path(f"{preset}.json"), "--vtp", path(f"{preset}.vtp"))
    expect(text, r"centreline 1 segment", "centreline")
    line = json.load(open(path(f"{preset}.json")))
    if line["frame"] != "LPS" or len(line["segments"]) != 1 or len(line["segments"][0]["points_mm"]) < 100:
        failures.append(f"{preset}: centreline JSON {str(line)[:200]}")
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path(f"{preset}.vtp"))
    reader.Update()
    polydata = reader.GetOutput()
    if polydata.GetNumberOfPoints() != len(line["segments"][0]["points_mm"]) or polydata.GetNumberOfLines() != 1:
        failures.append(f"{preset}: VTK reads {polydata.GetNumberOfPoints()} points, {polydata.GetNumberOfLines()} lines")
    # render on the centreline: gravity from the series' Patient Position, no warning about it
    text = run(tool, "render", series, "--on-centreline", "0.4", "--size-px", "48x48", "--out-dir", path(f"{preset}_render"))
    expect(text, r"camera: on the centreline at 0.40", "render camera")
    expect(text, r"gravity " + re.escape(want_gravity), "render gravity")
    if "states no patient position" in text:
        failures.append(f"{preset}: render warned about a position the series states:\n{text}")
    # the raw buffers: 2D images in pixels (no millimetres), vectors in one file, NaN off the surface
    for name, sizes, kinds in [("depth", "48 48", "domain domain"), ("normal", "3 48 48", "3-vector domain domain")]:
        raw = open(path(f"{preset}_render/{name}.nrrd"), "rb").read()
        head, data = raw.split(b"\n\n", 1)
        head = head.decode()
        if f"sizes: {sizes}" not in head or f"kinds: {kinds}" not in head or "space" in head or "spacing" in head:
            failures.append(f"{name}.nrrd header:\n{head}")
        values = array.array("f")
        values.frombytes(data)
        if not any(math.isnan(v) for v in values) or math.isnan(values[len(values) // 2]):
            failures.append(f"{name}.nrrd: NaN must mark the fisheye's corners and only them")
    # the position can be overridden
    text = run(tool, "render", series, "--on-centreline", "0.4", "--size-px", "16x16", "--patient-position", "left-decubitus",
               "--out-dir", path(f"{preset}_render_lld"))
    expect(text, r"gravity \(1, 0, 0\)", "render --patient-position")
    if "export-mesh" in run(tool, "--help"):
        p = line["segments"][0]["points_mm"][len(line["segments"][0]["points_mm"]) // 2]
        text = run(tool, "export-mesh", series, path(f"{preset}.ply"), "--seed", f"{p[0]},{p[1]},{p[2]}")
        expect(text, r"wrote .*\.ply", "export-mesh")

    # the viewer takes the folder, starts on its centreline and flies along it
    if viewer:
        text = run(viewer, series, "--headless", "--no-settings", "--fly", "--frames", "3", "--size", "96x72",
                   "--screenshot", path(f"{preset}_viewer.png"))
        expect(text, r"wrote .*_viewer.png \(96 x 72\)", "viewer on a DICOM folder")

# a file that states no position: the gravity its fluid levels show (the supine series'), said
# on stderr; without fluid, supine with a warning naming it
run(tool, "convert", path("clinical.nrrd"), path("plain.mha"))
text = run(tool, "render", path("plain.mha"), "--on-centreline", "0.5", "--size-px", "16x16", "--out-dir", path("plain_render"))
expect(text, r"plain.mha states no patient position; gravity \(-?0, 1, -?0\) LPS is taken from its fluid levels",
       "no-position gravity from the fluid")
# a volume without tagged fluid: render says nothing is cleansed
run(tool, "phantom", *size, "--fluid-depth", "0", "--stool", "0", "--no-vertebra", "--out", path("dry.nrrd"))
text = run(tool, "render", path("dry.nrrd"), "--on-centreline", "0.5", "--size-px", "16x16", "--out-dir", path("dry_render"))
expect(text, r"no tagged fluid found: nothing is cleansed", "render without fluid")
run(tool, "convert", path("dry.nrrd"), path("dry.mha"))
text = run(tool, "render", path("dry.mha"), "--on-centreline", "0.5", "--size-px", "16x16", "--out-dir", path("dry_mha_render"))
expect(text, r"dry.mha states no patient position and its fluid levels do not show gravity .*gravity is taken as supine",
       "no-position warning without fluid")
# a head CT stored as HU + 1024 without a rescale: the warning names the fix, which silences it
head = os.path.join(shared, "vtk-headsq", "quarter.nhdr")
expect(run(tool, "info", head), r"not near -1000 HU.*--rescale-intercept -1024", "HU check on an offset scan")
if "not near -1000" in run(tool, "info", head, "--rescale-intercept", "-1024"):
    failures.append("--rescale-intercept -1024 did not put the head CT's air at -1000")

if failures:
    sys.exit("\n".join(failures))
print("ok: DICOM supine and prone in, listed, converted, centreline (JSON, VTP read by VTK), rendered on it, meshed")
