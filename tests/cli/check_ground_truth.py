"""Checks a phantom's ground-truth JSON as another program would read it."""
import json
import sys

truth = json.load(open(sys.argv[1]))
expected_polyps = int(sys.argv[2])
assert truth["format"] == "endocast-phantom-ground-truth", truth["format"]
assert truth["params"]["seed"] == 1
assert len(truth["polyps"]) == expected_polyps, len(truth["polyps"])
assert sum(p["location"] == "level" for p in truth["polyps"]) >= 2
size = truth["params"]["size"]
spacing = truth["params"]["spacing"]
extent = [(n - 1) * s for n, s in zip(size, spacing)]
for point in truth["centreline"] + [p["position"] for p in truth["poses"]]:
    assert all(0 <= c <= e for c, e in zip(point, extent)), point
assert truth["fluid_level_mm"] is not None
print("ok")
