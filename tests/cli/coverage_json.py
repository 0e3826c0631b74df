#!/usr/bin/env python3
"""coverage_json.py ENDOCAST OUT_DIR: `endocast coverage` writes the JSON the issue asks for
(frame, seen shares, unseen patches with centroid, area, arc length and fluid) and a .vtp wall
(as text: --ascii) whose `seen` array agrees with the shares; both ways see more than either, the visits more
still; the patches are ordered largest first and none of the listed ones is below --list-area."""
import json
import pathlib
import re
import subprocess
import sys


def main(tool, out):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    js, vtp = out / "coverage.json", out / "coverage.vtp"
    run = subprocess.run([tool, "coverage", "--phantom", "--phantom-size", "96x96x128", "--spacing", "1.5", "--size-px", "48x48",
                          "--step", "5", "--list-area", "5", "--out", str(js), "--vtp", str(vtp), "--ascii"],
                         capture_output=True, text=True, timeout=600)
    print(run.stdout)
    if run.returncode != 0:
        print(run.stderr)
        return 1
    d = json.loads(js.read_text())
    failures = []
    share = d["seen_share"]
    if d["frame"] != "LPS":
        failures.append("frame is not LPS")
    if not (0 < share["antegrade"] < share["both"] and 0 < share["retrograde"] < share["both"] <= share["after_visits"] <= 1):
        failures.append("shares out of order: %s" % share)
    for key in ("unseen_patches", "unseen_after_visits"):
        areas = [p["area_mm2"] for p in d[key]]
        if areas != sorted(areas, reverse=True) or any(a < 5 for a in areas):
            failures.append(key + " not largest first, or below --list-area")
        for p in d[key]:
            if len(p["centroid_mm"]) != 3 or not isinstance(p["under_fluid"], bool) or not p["arc_mm"] >= 0:
                failures.append("a patch lacks its centroid, fluid or arc: %s" % p)
                break
    listed = sum(p["area_mm2"] for p in d["unseen_after_visits"]) + d["smaller_after_visits"]["area_mm2"]
    if abs(listed / d["wall_area_mm2"] - (1 - share["after_visits"])) > 1e-6:
        failures.append("the unseen patches do not add up to the unseen share")
    text = vtp.read_text()
    def array(name):
        m = re.search(r'Name="%s"[^>]*>\n(.*?)</DataArray>' % name, text, re.S)
        return [float(v) for v in m.group(1).split()]
    seen, area = array("seen"), array("area_mm2")
    both = sum(a for s, a in zip(seen, area) if int(s) & 3) / sum(area)
    if abs(both - share["both"]) > 1e-4:
        failures.append("the .vtp's seen array gives %.5f seen both ways, the JSON %.5f" % (both, share["both"]))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
