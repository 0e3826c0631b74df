"""VTK (what ParaView and 3D Slicer use) reads the exported wall mesh as .vtp with every point
array, and the same numbers as the tool printed. Exits 77 (skipped) without VTK's python module.

usage: vtk_reads_meshes.py ENDOCAST_TOOL OUT_DIR
"""
import os
import re
import subprocess
import sys

tool, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
try:
    sys.path.append("/usr/lib/python3/dist-packages")
    import vtk  # noqa: E402
except ImportError:
    print("skipped: needs VTK's python module (python3-vtk9)")
    sys.exit(77)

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
if failures:
    sys.exit("\n".join(failures))
print(f"ok: VTK reads {vertices} points, {faces} triangles and all six point arrays")
