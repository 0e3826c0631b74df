#!/usr/bin/env python3
"""up_against_gravity.py ENDOCAST OUT_DIR: `render --eye --look` without --up (as the docs'
commands give it) puts the fluid at the bottom of the picture, supine and prone: looking level
with the fluid from above the deepest pool, the pixels whose wall lies under tagged material
(reconstructed.nrrd) sit lower in the frame than with --up along gravity."""
import json
import pathlib
import struct
import subprocess
import sys


def read_nrrd_floats(path):
    data = pathlib.Path(path).read_bytes()
    header, _, body = data.partition(b"\n\n")
    fields = dict(line.split(": ", 1) for line in header.decode().splitlines()[1:] if ": " in line and not line.startswith("#"))
    sizes = [int(v) for v in fields["sizes"].split()]
    assert fields["type"] == "float" and fields["encoding"] == "raw", fields
    count = 1
    for v in sizes:
        count *= v
    return sizes, struct.unpack("<%df" % count, body[: 4 * count])


def main(tool, out):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    failures = 0
    for preset in ("clinical", "prone"):
        small = ["--preset", preset, "--phantom-size", "128x128x160", "--spacing", "1.2"]
        subprocess.run([tool, "phantom", *small, "--out", str(out / (preset + ".nrrd"))], check=True, capture_output=True)
        truth = json.loads((out / (preset + ".json")).read_text())
        # from above the deepest pool, looking along the lumen level with the fluid
        pose = next(p for p in truth["poses"] if p["name"] == "fluid_pool")
        g, d = truth["gravity"], pose["direction"]
        along = sum(a * b for a, b in zip(d, g))
        level = [a - along * b for a, b in zip(d, g)]
        eye = ",".join("%.3f" % v for v in pose["position"])
        look = ",".join("%.4f" % v for v in level)
        centres = []
        for name, up in (("default", []), ("upside_down", ["--up", ",".join("%g" % v for v in g)])):
            frame = out / ("frame_%s_%s" % (preset, name))
            subprocess.run([tool, "render", "--phantom", *small, "--eye", eye, "--look", look, *up, "--size-px", "96x96",
                            "--out-dir", str(frame)], check=True, capture_output=True)
            (w, h), values = read_nrrd_floats(frame / "reconstructed.nrrd")
            rows = [i // w for i, v in enumerate(values) if v == v and v > 0.5]
            centres.append(sum(rows) / len(rows) / h if rows else float("nan"))
            print(f"{preset}, {name} up: {len(rows)} pixels under tagged material, their mean row at "
                  f"{centres[-1]:.2f} of the height (0: top)")
        # the pool is the most of it; tagged stool on the upper wall is cleansed too
        if not centres[0] > centres[1] + 0.05:
            print(f"{preset}: without --up the fluid is not lower in the picture than with up along gravity")
            failures += 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
