"""Files written by endocast are read by the tools that define the formats (teem's unu for NRRD,
VTK's readers for NRRD and MetaImage), and files those tools write are read by endocast, voxel
for voxel. Exits 77 (skipped) when a tool is missing.

usage: reference_tools.py ENDOCAST_TOOL OUT_DIR
"""
import array
import os
import shutil
import subprocess
import sys

tool, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
unu = shutil.which("teem-unu") or shutil.which("unu")
try:
    sys.path.append("/usr/lib/python3/dist-packages")
    import vtk  # noqa: E402
except ImportError:
    vtk = None
if unu is None or vtk is None:
    print("skipped: needs teem-unu (teem-apps) and VTK's python module (python3-vtk9)")
    sys.exit(77)


def run(*args):
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"failed: {' '.join(args)}\n{result.stdout}{result.stderr}")
    return result.stdout


def path(name):
    return os.path.join(out, name)


run(tool, "phantom", "--phantom-size", "96x96x128", "--spacing", "1.5,1.5,1.5", "--out", path("ref.nhdr"))
reference = open(path("ref.raw"), "rb").read()
values = array.array("h")
values.frombytes(reference)
failures = []
# the phantom is written as int16 HU with the standard fields only: air near -1000 as any tool reads it
header = open(path("ref.nhdr")).read()
if "type: int16" not in header or "endocast_rescale" in header or not -1024 <= min(values) <= -950:
    failures.append(f"the phantom is not written as plain int16 HU (min {min(values)}):\n{header}")

variants = {
    "a.nrrd": [], "b.nrrd": ["--compress"], "c.nhdr": ["--compress", "--big-endian"],
    "d.nrrd": ["--big-endian"], "e.mha": [], "f.mha": ["--compress"], "g.mhd": ["--big-endian"],
    "h.mhd": ["--compress"],
}
for name, flags in variants.items():
    run(tool, "convert", path("ref.nhdr"), path(name), *flags)

# teem's unu reads each NRRD variant and rewrites it as little-endian raw
for name in [n for n in variants if n.endswith((".nrrd", ".nhdr"))]:
    run(unu, "save", "-f", "nrrd", "-e", "raw", "-en", "little", "-i", path(name), "-o", path("unu_" + name + ".nhdr"))
    if open(path("unu_" + name + ".raw"), "rb").read() != reference:
        failures.append(f"unu reads {name} differently")

# VTK reads every variant with the right geometry and voxels (Debian's VTK substitutes an MPI
# reader for vtkNrrdReader unless the factory override is switched off)
vtk.vtkObjectFactory.SetAllEnableFlags(False, "vtkNrrdReader")
# VTK 9.1 does not swap the bytes of gzip big-endian NRRD data, unu's own files included, so
# that one variant is left to unu.
for name in [n for n in variants if n != "c.nhdr"]:
    reader = vtk.vtkNrrdReader() if name.endswith((".nrrd", ".nhdr")) else vtk.vtkMetaImageReader()
    reader.SetFileName(path(name))
    reader.Update()
    image = reader.GetOutput()
    if image.GetDimensions() != (96, 96, 128):
        failures.append(f"VTK reads {name} as {image.GetDimensions()}")
        continue
    if any(abs(s - 1.5) > 1e-9 for s in image.GetSpacing()):
        failures.append(f"VTK reads {name} with spacing {image.GetSpacing()}")
    scalars = image.GetPointData().GetScalars()
    step = 997
    if any(scalars.GetValue(i) != values[i] for i in range(0, len(values), step)):
        failures.append(f"VTK reads other voxels from {name}")

# files that unu writes (gzip, big endian, detached) read back in endocast voxel for voxel
ref_hash = None
for line in run(tool, "info", path("ref.nhdr")).splitlines():
    if line.startswith("hash"):
        ref_hash = line.split()[1]
for encoding, endian, ext in [("gzip", "big", ".nrrd"), ("raw", "big", ".nhdr"), ("ascii", "little", ".nrrd"),
                              ("bzip2", "little", ".nrrd"), ("bzip2", "big", ".nhdr")]:
    name = f"from_unu_{encoding}_{endian}{ext}"
    run(unu, "save", "-f", "nrrd", "-e", encoding, "-en", endian, "-i", path("ref.nhdr"), "-o", path(name))
    info = run(tool, "info", path(name))
    if f"hash       {ref_hash}" not in info:
        failures.append(f"endocast reads unu's {name} differently:\n{info}")

# the types endocast converts on read: unu writes them, endocast reads them (as float) and
# writes float, unu turns that back into the phantom's int16, byte for byte
for unu_type in ["int", "double"]:  # (uint32 cannot hold HU below 0; the C++ tests read it)
    name = f"from_unu_{unu_type}.nrrd"
    run(unu, "convert", "-t", unu_type, "-i", path("ref.nhdr"), "-o", path(name))
    run(tool, "convert", path(name), path(f"back_{unu_type}.nrrd"))
    run(unu, "convert", "-t", "short", "-i", path(f"back_{unu_type}.nrrd"), "-o", path(f"back_{unu_type}_u16.nhdr"))
    run(unu, "save", "-f", "nrrd", "-e", "raw", "-en", "little", "-i", path(f"back_{unu_type}_u16.nhdr"),
        "-o", path(f"back_{unu_type}_raw.nhdr"))
    if open(path(f"back_{unu_type}_raw.raw"), "rb").read() != reference:
        failures.append(f"endocast reads unu's {unu_type} volume with other values")

if failures:
    sys.exit("\n".join(failures))
print("ok: unu and VTK agree with endocast on", len(variants), "variants; endocast reads unu's 5 encodings and 2 converted types")
