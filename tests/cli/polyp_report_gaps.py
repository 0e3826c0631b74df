"""polyp_report_gaps.py TOOL OUT_DIR: `endocast report polyps` on a preset with missed polyps
gives each missed one a cause in its JSON and its page, and its goals table says met or not
met as the figures say."""
import json
import os
import re
import subprocess
import sys

tool, out = sys.argv[1], sys.argv[2]
subprocess.run([tool, "report", "polyps", "--presets", "anisotropic", "--threads", "2", "--out-dir", out],
               check=True, stdout=subprocess.DEVNULL)
doc = json.load(open(os.path.join(out, "polyp-report.json")))
page = open(os.path.join(out, "polyp-report.md")).read()
(scan,) = doc["presets"]
missed = [p for p in scan["polyps"] if not p["found"]]
assert missed, "anisotropic's small polyps are all found: this test needs a preset with a miss"
gaps = page[page.index("## Polyps not found at the default threshold, and why"):]
for p in missed:
    why = p["why_missed"]
    assert why.startswith("candidate scored ") or why.startswith("no candidate: "), why
    assert f"| {p['diameter_mm']:.1f} | {p['location']} | {why} |" in gaps, (p, "not in the page")
    m = re.match(r"candidate scored ([0-9.]+), limited by (\w+)", why)
    if m:
        assert float(m.group(1)) < doc["default_threshold"], why
        assert m.group(2) in ("cap", "size", "raised", "round", "bends", "solid", "tagged"), why
for p in scan["polyps"]:
    assert p["found"] or "why_missed" in p, p
    assert not p["found"] or "why_missed" not in p, p
small = [p for p in scan["polyps"] if p["diameter_mm"] < 6.0]  # the report's 3-5 mm class
share = 100.0 * sum(p["found"] for p in small) / len(small)
row = next(line for line in page.splitlines() if line.startswith("| >= 90 % of the polyps of 3-5 mm found |"))
assert row.endswith("| met |") == (share >= 90.0), (row, share)
print(f"{len(missed)} missed, each with its cause; 3-5 mm {share:.0f} %: {row.split('|')[-2].strip()}")
