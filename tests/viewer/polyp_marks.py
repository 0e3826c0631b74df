"""polyp_marks.py VIEWER OUT_DIR: the viewer finds the polyp candidates of the phantom, flies to
the best one, marks it in the picture (a ring: green once accepted, red once rejected, yellow
while open) and records the reader's verdicts in the findings file, as `endocast polyps` lists
the candidates."""
import importlib.machinery
import importlib.util
import json
import os
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
loader = importlib.machinery.SourceFileLoader("compare_png", os.path.join(here, "..", "..", "tools", "compare-png"))
spec = importlib.util.spec_from_loader("compare_png", loader)
compare_png = importlib.util.module_from_spec(spec)
loader.exec_module(compare_png)

viewer, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
findings = os.path.join(out, "findings.json")
if os.path.exists(findings):
    os.remove(findings)


def run(*extra):
    picture = os.path.join(out, "polyps.png")
    r = subprocess.run([viewer, "--no-settings", "--size", "200x200", "--headless", "--screenshot", picture, *extra],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"the viewer failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    width, height, channels, rows = compare_png.read_png(picture)
    count = {}
    for colour, name in (((40, 220, 40), "accepted"), ((230, 40, 40), "rejected"), ((255, 220, 40), "open")):
        count[name] = sum(1 for row in rows for x in range(width) if tuple(row[x * channels:x * channels + 3]) == colour)
    return r.stdout, count


failures = []
stdout, plain = run("--visit-polyp", "1")
if "polyps: at candidate 1 in" not in stdout:
    failures.append("no flight to candidate 1:\n" + stdout)
if plain["open"] < 40:
    failures.append(f"candidate 1 is not marked in the picture after flying to it ({plain})")
stdout, judged = run("--visit-polyp", "1", "--accept", "1", "--reject", "2", "--findings", findings)
if judged["accepted"] < 40 or judged["open"] >= plain["open"]:
    failures.append(f"the accepted candidate's ring is not green ({judged}, before {plain})")
doc = json.load(open(findings))
verdicts = [c["verdict"] for c in doc["candidates"]]
if doc["frame"] != "LPS" or verdicts[:2] != ["accepted", "rejected"] or any(v != "open" for v in verdicts[2:]):
    failures.append(f"findings: {doc['frame']}, {verdicts}")
listed = [line for line in stdout.splitlines() if line.strip().startswith("1  score")]
if not listed:
    failures.append("the candidates were not listed:\n" + stdout)
for f in failures:
    print("FAIL", f)
print(f"marks: {plain['open']} ring pixels of candidate 1 open, {judged['accepted']} once accepted; verdicts {verdicts}")
sys.exit(1 if failures else 0)
