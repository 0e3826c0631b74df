#!/usr/bin/env python3
"""Runs docs/python.md as a reader would: its python cells in order in one namespace, then its
cohort line, in a scratch folder that stands for the checkout's root (tools/ linked there).

usage: walkthrough.py SOURCE_DIR MODULE_DIR WORK_DIR
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

source, module_dir, work = (os.path.abspath(a) for a in sys.argv[1:4])
text = open(os.path.join(source, "docs", "python.md"), encoding="utf-8").read()
blocks = re.findall(r"^```([a-z]*)\n(.*?)^```", text, re.S | re.M)
cells = [body for lang, body in blocks if lang == "python"]
cohort = [body for lang, body in blocks if lang == "" and "endocast.cohort" in body]
if len(cells) < 5 or len(cohort) != 1:
    sys.exit(f"walkthrough: found {len(cells)} python cells and {len(cohort)} cohort blocks in docs/python.md")

shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
os.symlink(os.path.join(source, "tools"), os.path.join(work, "tools"))
os.chdir(work)
sys.path.insert(0, module_dir)
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")
namespace = {"__name__": "__walkthrough__"}
for k, cell in enumerate(cells, 1):
    print(f"--- cell {k}", flush=True)
    exec(compile(cell, f"docs/python.md cell {k}", "exec"), namespace)
for name in ["clinical-dicom", "frame.png", "wall.vtp", "cleansed.nii.gz"]:
    if not os.path.exists(name):
        sys.exit(f"walkthrough: the cells did not write {name}")

line = cohort[0].strip()
words = shlex.split(line)
env = dict(os.environ)
while "=" in words[0]:
    key, value = words.pop(0).split("=", 1)
    env[key] = module_dir if key == "PYTHONPATH" else value
words[0] = sys.executable if words[0] == "python3" else words[0]
print("--- " + line, flush=True)
r = subprocess.run(words, env=env)
if r.returncode != 0 or not os.path.isfile(os.path.join("cohort", "summary.csv")):
    sys.exit(f"walkthrough: the cohort line exited {r.returncode}")
print(f"walkthrough: {len(cells)} cells and the cohort line ran")
