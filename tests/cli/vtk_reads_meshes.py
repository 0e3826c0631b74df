"""VTK (what ParaView and 3D Slicer use) reads the exported wall mesh as .vtp with every point
array, and the same numbers as the tool printed. Exits 77 (skipped) without VTK's python module.

usage: vtk_reads_meshes.py ENDOCAST_TOOL OUT_DIR
"""
import os
import re
import subprocess
import sys

from cli_test_support import import_or_skip

tool, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
(vtk,) = import_or_skip(("vtk", "python3-vtk9"))

failures = []
mesh = os.path.join(out, "wall.vtp")
result = subprocess.run([tool, "export-mesh", "--phantom", "--phantom-size", "96x96x128", "--spacing", "1.5", mesh],
                        capture_output=True, text=True)
if result.returncode != 0:
    sys.exit(f"export-mesh failed:\n{result.stdout}{result.stderr}")
m = re.search(r"(\d+) vertices \((\d+) under fluid\), (\d+) faces", result.stdout)
if not m:
    sys.exit(f"export-mesh printed no counts:\n{result.stdout}")
vertices, under_fluid, faces = (int(g) for g in m.groups())
reader = vtk.vtkXMLPolyDataReader()
reader.SetFileName(mesh)
reader.Update()
poly = reader.GetOutput()
if poly.GetNumberOfPoints() != vertices or poly.GetNumberOfPolys() != faces:
    failures.append(f"VTK reads {poly.GetNumberOfPoints()} points, {poly.GetNumberOfPolys()} polys; "
                    f"the tool wrote {vertices}, {faces}")
data = poly.GetPointData()
for name, components in [("Normals", 3), ("k1", 1), ("k2", 1), ("p", 1), ("wall", 1), ("reconstructed", 1)]:
    array = data.GetArray(name)
    if array is None or array.GetNumberOfComponents() != components or array.GetNumberOfTuples() != vertices:
        failures.append(f"point array {name}: {array and (array.GetNumberOfComponents(), array.GetNumberOfTuples())}")
if data.GetNormals() is None:
    failures.append("Normals is not marked as the normals")
else:
    n = data.GetNormals().GetTuple3(vertices // 2)
    if abs(sum(c * c for c in n) - 1) > 1e-4:
        failures.append(f"normal {n} is not unit")
reconstructed = data.GetArray("reconstructed")
if reconstructed is not None and sum(reconstructed.GetValue(i) for i in range(vertices)) != under_fluid:
    failures.append("reconstructed does not count the vertices under fluid the tool printed")
k1 = data.GetArray("k1")
if k1 is not None and k1.GetRange()[0] >= k1.GetRange()[1]:
    failures.append(f"k1 is constant: {k1.GetRange()}")
# a VTK mapper colours the masks through its lookup table (unsigned char scalars would be taken
# as colours themselves: 0 and 1 both black)
if reconstructed is not None:
    if reconstructed.GetDataType() == vtk.VTK_UNSIGNED_CHAR:
        failures.append("reconstructed is unsigned char: a mapper shows it black")
    lut = vtk.vtkLookupTable()
    lut.SetRange(0, 1)
    lut.Build()
    colours = lut.MapScalars(reconstructed, vtk.VTK_COLOR_MODE_DEFAULT, -1)
    one = next((i for i in range(vertices) if reconstructed.GetValue(i) == 1), None)
    if one is None or max(colours.GetTuple4(one)[:3]) < 100:
        failures.append("a vertex under fluid is not coloured by a plain lookup table")
# the same mesh as text (--ascii): the same arrays, the binary file far smaller
text_mesh = os.path.join(out, "wall_ascii.vtp")
result = subprocess.run([tool, "export-mesh", "--phantom", "--phantom-size", "96x96x128", "--spacing", "1.5", text_mesh, "--ascii"],
                        capture_output=True, text=True)
if result.returncode != 0:
    sys.exit(f"export-mesh --ascii failed:\n{result.stdout}{result.stderr}")
with open(text_mesh, "rb") as f:
    if b'format="ascii"' not in f.read(4096):
        failures.append("--ascii did not write text")
with open(mesh, "rb") as f:
    if b'compressor="vtkZLibDataCompressor"' not in f.read(512):
        failures.append("the default .vtp is not the compressed binary one")
reader2 = vtk.vtkXMLPolyDataReader()
reader2.SetFileName(text_mesh)
reader2.Update()
poly2 = reader2.GetOutput()
for name in ("k1", "p", "wall", "reconstructed"):
    a, b = data.GetArray(name), poly2.GetPointData().GetArray(name)
    if a is None or b is None or any(abs(a.GetValue(i) - b.GetValue(i)) > 1e-6 * max(1.0, abs(a.GetValue(i)))
                                     for i in range(0, vertices, 97)):
        failures.append(f"{name} differs between the binary and the text .vtp")
if any(abs(poly.GetPoint(i)[k] - poly2.GetPoint(i)[k]) > 1e-6 for i in range(0, vertices, 97) for k in range(3)):
    failures.append("the points differ between the binary and the text .vtp")
binary_bytes, text_bytes = os.path.getsize(mesh), os.path.getsize(text_mesh)
if binary_bytes * 3 > text_bytes:
    failures.append(f"the binary .vtp ({binary_bytes} bytes) is not a third of the text one ({text_bytes})")
if failures:
    sys.exit("\n".join(failures))
print(f"ok: VTK reads {vertices} points, {faces} triangles and all six point arrays; "
      f"{binary_bytes} bytes binary, {text_bytes} as text")
