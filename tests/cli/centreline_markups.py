#!/usr/bin/env python3
"""centreline_markups.py ENDOCAST OUT_DIR: `centreline --markups` writes the path as a 3D Slicer
Markups curve (issue 29): Slicer's schema identifier, an open "Curve" in LPS, control points
that start and end where the JSON path does, lie on it, and are --markups-spacing apart along
it (the last one may be nearer)."""
import json
import math
import pathlib
import subprocess
import sys


def main(tool, out):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    failures = []
    run = subprocess.run([tool, "centreline", "--phantom", "--phantom-size", "96x96x128", "--spacing", "1.5",
                          "--out", str(out / "cl.json"), "--markups", str(out / "cl.mrk.json"), "--markups-spacing", "4"],
                         capture_output=True, text=True, timeout=300)
    print(run.stdout, run.stderr)
    if run.returncode != 0 or "cl.mrk.json" not in run.stdout:
        print("FAIL: centreline --markups did not run")
        return 1
    path = json.loads((out / "cl.json").read_text())["segments"][0]["points_mm"]
    doc = json.loads((out / "cl.mrk.json").read_text())
    if "markups-schema-v1." not in doc.get("@schema", ""):
        failures.append("no Slicer Markups schema identifier")
    curve = doc["markups"][0]
    if curve["type"] != "Curve" or curve["coordinateSystem"] != "LPS" or curve["name"] != "centreline":
        failures.append("the first markup is not the LPS curve 'centreline': %s" % {k: curve.get(k) for k in ("type", "coordinateSystem", "name")})
    points = [p["position"] for p in curve["controlPoints"]]
    if points[0] != path[0] or points[-1] != path[-1]:
        failures.append("the curve does not start and end where the path does")
    on_path = set(map(tuple, path))
    if any(tuple(p) not in on_path for p in points):
        failures.append("a control point is not a point of the path")
    arc = {tuple(path[0]): 0.0}
    s = 0.0
    for a, b in zip(path, path[1:]):
        s += math.dist(a, b)
        arc[tuple(b)] = s
    gaps = [arc[tuple(b)] - arc[tuple(a)] for a, b in zip(points, points[1:])]
    if not all(4.0 <= g <= 5.0 for g in gaps[:-1]) or not 0 < gaps[-1] <= 5.0:
        failures.append("control points not 4 mm apart along the path (4 to 5 with the 1 mm points): %s" % gaps[:8])
    labels = [p["label"] for p in curve["controlPoints"]]
    if labels[:2] != ["CL-1", "CL-2"]:
        failures.append("labels %s" % labels[:2])
    bad = subprocess.run([tool, "centreline", "--phantom", "--out", str(out / "x.json"), "--markups-spacing", "0"],
                         capture_output=True, text=True, timeout=60)
    if bad.returncode != 2 or "--markups-spacing must be 0.5..100 mm" not in bad.stderr:
        failures.append("--markups-spacing 0 is not a usage error")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
