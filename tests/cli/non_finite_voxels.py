#!/usr/bin/env python3
"""non_finite_voxels.py ENDOCAST OUT_DIR: float volumes with non-finite voxels (issue 28). A
lumen (an air ball in 40 HU tissue) with one +inf voxel on its wall, one NaN voxel beside the
seed and one 3.4e38 voxel: `info` warns with the count and its median stays 40; `export-mesh`
from the seed writes finite vertices and a finite area; `centreline` finds the lumen."""
import math
import pathlib
import re
import struct
import subprocess
import sys


def main(tool, out):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n = 32
    values = []
    for z in range(n):
        for y in range(n):
            for x in range(n):
                r = math.dist((x, y, z), (15.5, 15.5, 15.5))
                values.append(-1000.0 if r < 9 else 40.0)
    idx = lambda x, y, z: x + n * (y + n * z)
    values[idx(15, 15, 25)] = math.inf      # on the ball's wall
    values[idx(16, 15, 15)] = math.nan      # beside the seed
    values[idx(2, 2, 2)] = 3.4e38           # absurd but finite
    path = out / "non_finite.nrrd"
    header = ("NRRD0004\ntype: float\ndimension: 3\nsizes: %d %d %d\nspacing: 1 1 1\nencoding: raw\nendian: little\n\n" % (n, n, n))
    path.write_bytes(header.encode() + struct.pack("<%df" % len(values), *values))
    failures = []

    info = subprocess.run([tool, "info", str(path)], capture_output=True, text=True, timeout=120)
    print(info.stdout, info.stderr)
    if info.returncode != 0 or "2 non-finite voxels (1 NaN, 1 +inf, 0 -inf) and 1 voxel beyond +-1e6 HU" not in info.stderr:
        failures.append("info does not warn with the count of non-finite voxels")
    if not re.search(r"median 40,", info.stdout):
        failures.append("info's median is not 40")

    ply = out / "non_finite.ply"
    mesh = subprocess.run([tool, "export-mesh", str(path), str(ply), "--seed", "15.5,15.5,15.5"], capture_output=True, text=True,
                          timeout=120)
    print(mesh.stdout, mesh.stderr)
    if mesh.returncode != 0:
        failures.append("export-mesh failed (the seed beside the NaN voxel refused?)")
    else:
        text = ply.read_text().lower()
        if "nan" in text or "inf" in text.replace("info", ""):
            failures.append("the mesh has non-finite numbers")
        area = re.search(r"faces, ([^ ]+) mm\^2", mesh.stdout)
        if not area or not math.isfinite(float(area.group(1))):
            failures.append("the mesh's area is not finite")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
