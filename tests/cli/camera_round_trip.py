#!/usr/bin/env python3
"""camera_round_trip.py ENDOCAST OUT_DIR [VIEWER]: a view comes back from its camera file
(issue 29). `render` writes DIR/camera.json (and --save-camera FILE); `render --camera` of it
draws the same picture byte for byte; the viewer's --save-camera is read by `render --camera` and
by the viewer's --camera, which draws its own screenshot again byte for byte."""
import json
import pathlib
import subprocess
import sys

SMALL = ["--phantom", "--phantom-size", "96x96x128", "--spacing", "1.5"]


def run(args, failures, what):
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    print(" ".join(args[1:4]), "...", r.returncode, r.stdout[-400:], r.stderr[-400:])
    if r.returncode != 0:
        failures.append("%s failed (exit %d)" % (what, r.returncode))
    return r


def main(tool, out, viewer=None):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    failures = []
    run([tool, "render", *SMALL, "--pose", "1", "--size-px", "48x48", "--out-dir", str(out / "a"),
         "--save-camera", str(out / "saved.json")], failures, "render --pose 1")
    camera = json.loads((out / "a" / "camera.json").read_text())
    if camera.get("frame") != "LPS" or camera.get("lens") != "fisheye" or len(camera.get("eye_mm", [])) != 3:
        failures.append("camera.json is not the LPS fisheye camera: %s" % camera)
    if (out / "saved.json").read_text() != (out / "a" / "camera.json").read_text():
        failures.append("--save-camera differs from DIR/camera.json")
    run([tool, "render", *SMALL, "--camera", str(out / "a" / "camera.json"), "--size-px", "48x48", "--out-dir", str(out / "b")],
        failures, "render --camera")
    if (out / "a" / "shaded.png").read_bytes() != (out / "b" / "shaded.png").read_bytes():
        failures.append("render --camera does not draw the picture its camera file came from")
    both = subprocess.run([tool, "render", *SMALL, "--camera", str(out / "saved.json"), "--pose", "0", "--out-dir", str(out / "c")],
                          capture_output=True, text=True, timeout=60)
    if both.returncode != 2 or "give one of --camera" not in both.stderr:
        failures.append("--camera with --pose is not a usage error")
    if viewer:
        v = ["--no-settings", "--phantom-size", "96x96x128", "--spacing", "1.5", "--size", "64x64", "--headless"]
        run([viewer, *v, "--pose", "2", "--screenshot", str(out / "v1.png"), "--save-camera", str(out / "v.json")], failures,
            "viewer --save-camera")
        run([viewer, *v, "--camera", str(out / "v.json"), "--screenshot", str(out / "v2.png")], failures, "viewer --camera")
        if (out / "v1.png").read_bytes() != (out / "v2.png").read_bytes():
            failures.append("the viewer's --camera does not draw the view its --save-camera wrote")
        run([tool, "render", *SMALL, "--camera", str(out / "v.json"), "--size-px", "32x32", "--out-dir", str(out / "d")],
            failures, "render --camera of the viewer's camera")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
