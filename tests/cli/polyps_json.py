"""polyps_json.py CANDIDATES.json CANDIDATES.vtp: what `endocast polyps` wrote is the documented
JSON (LPS, sorted by score, every key typed) and a VTK PolyData with one line per candidate."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_test_support import import_or_skip  # noqa: E402

doc = json.load(open(sys.argv[1]))
assert doc["frame"] == "LPS", doc["frame"]
cands = doc["candidates"]
assert cands, "no candidates on the phantom"
scores = [c["score"] for c in cands]
assert scores == sorted(scores, reverse=True), f"not sorted by score: {scores}"
assert all(s >= doc["threshold"] for s in scores), (scores, doc["threshold"])
for c in cands:
    assert len(c["centre_mm"]) == 3 and all(isinstance(x, float) for x in c["centre_mm"]), c
    for key in ("diameter_mm", "height_mm", "score", "arc_mm", "width_mm", "area_mm2", "interior_hu"):
        assert isinstance(c[key], (int, float)), (key, c)
    assert 0 <= c["score"] <= 1 and 0 < c["diameter_mm"] <= 30 and c["height_mm"] >= 0, c
    assert isinstance(c["under_fluid"], bool) and isinstance(c["at_fluid_line"], bool), c
    assert c["ileocaecal_valve"] is False, c  # the valve is listed only with --all
    assert isinstance(c["near_resolution"], bool), c
    assert not c["near_resolution"] or c["diameter_mm"] < 3.0, c  # a head narrower than the least diameter
    terms = c["score_terms"]
    product = 1.0
    for key in ("cap", "size", "raised", "round", "bends", "solid"):
        assert 0 <= terms[key] <= 1, (key, c)
        product *= terms[key]
    assert terms["tagged"] is False, c  # tagged stool scores 0, below any threshold
    assert abs(product - c["score"]) < 1e-9, (product, c)
    least = min(("cap", "size", "raised", "round", "bends", "solid"), key=lambda k: terms[k])
    assert terms[terms["limiting"]] == terms[least], (terms, least)
    ends = c["diameter_ends_mm"]
    span = sum((a - b) ** 2 for a, b in zip(ends[0], ends[1])) ** 0.5
    assert span >= c["diameter_mm"] - 1e-6, (span, c["diameter_mm"])
(vtk,) = import_or_skip(("vtk", "python3-vtk9"))
reader = vtk.vtkXMLPolyDataReader()
reader.SetFileName(sys.argv[2])
reader.Update()
poly = reader.GetOutput()
assert poly.GetNumberOfPoints() == 2 * len(cands), poly.GetNumberOfPoints()
assert poly.GetNumberOfLines() == len(cands), poly.GetNumberOfLines()
names = {poly.GetPointData().GetArrayName(i) for i in range(poly.GetPointData().GetNumberOfArrays())}
assert {"score", "diameter_mm", "height_mm", "under_fluid", "ileocaecal_valve"} <= names, names
first = poly.GetPointData().GetArray("score").GetValue(0)
assert abs(first - cands[0]["score"]) < 1e-9, (first, cands[0]["score"])
print(f"{len(cands)} candidates, scores {scores[0]:.2f}..{scores[-1]:.2f}, LPS, and {len(cands)} lines in the .vtp")
