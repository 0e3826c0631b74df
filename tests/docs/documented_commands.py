#!/usr/bin/env python3
"""Runs every command line the README and docs/ show, as a reader would type it.

usage: documented_commands.py SOURCE_DIR WORK_DIR TOOL [VIEWER]

Each documentation file is read top to bottom; its command lines (fenced shell blocks, with or
without `$ ` prompts, and inline `endocast ...` spans) are sorted into three kinds:

- the concrete lines of fenced blocks run as written, in that file's own scratch folder and in
  the order shown, and must exit 0 (a line that needs a file an earlier line of the same page
  wrote finds it there);
- synopses (placeholders such as FILE, [optional], a|b, ...) and inline spans, which name a
  command or an option in prose, are not run: every --option they name must be one the
  command's --help lists;
- build lines (cmake, tools/install-deps) are left to CI and the packaging tests, and the few
  measurements that take minutes (report cleansing, report cleanse, report polyps, report mesh) to their own runs; each of
  these is printed as skipped, with the reason.

The viewer has no window here: a viewer line without --screenshot gets --headless --no-settings
--screenshot and, unless it names a --size, a small one; its own options are all kept.
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

source, work, tool = (os.path.abspath(a) for a in sys.argv[1:4])
viewer = os.path.abspath(sys.argv[4]) if len(sys.argv) > 4 and sys.argv[4] else None
python = "/usr/bin/python3"  # the Debian interpreter, which has pydicom and vtk

LONG = {
    ("report", "cleansing"): "about 8 minutes of measurement (docs/cleansing.md's figures)",
    ("report", "mesh"): "minutes of measurement (docs/mesh.md's figures)",
    ("report", "cleanse"): "minutes of measurement (docs/volume-cleansing-report.md's figures)",
    ("report", "polyps"): "a minute of measurement (docs/polyp-report.md's figures)",
}
PROGRAMS = {"endocast", "build/release/demo/endocast", "endocast-viewer", "build/release/demo/endocast-viewer"}
PLACEHOLDER = re.compile(r"\.\.\.|[|\[\]{}]|\b(?:FILE|FOLDER|OUT|DIR|NAME|COMMAND|WHAT|LIST|PATH|UID|[A-Z])\b|\bWxH\b|\bX,Y,Z\b")


def strip_comment(line):
    return re.split(r"\s+#\s", line, maxsplit=1)[0].strip()


def command_lines(path):
    """(line number, text, inline) of each command line in the file, in order."""
    text = open(path, encoding="utf-8").read()
    out = []
    fence = re.compile(r"^```([a-z]*)\n(.*?)^```", re.S | re.M)
    spans = []
    for m in fence.finditer(text):
        lang, body = m.group(1), m.group(2)
        first = text.count("\n", 0, m.start(2)) + 1
        spans.append((m.start(), m.end()))
        if lang not in ("", "sh", "bash", "console", "shell"):
            continue
        lines = body.splitlines()
        prompted = any(l.startswith("$ ") for l in lines)
        for k, line in enumerate(lines):
            if prompted:
                if not line.startswith("$ "):
                    continue  # the output shown after a prompt
                line = line[2:]
            line = strip_comment(line)
            if line and line.split()[0] in PROGRAMS | {"python3", "cmake", "tools/install-deps"}:
                out.append((first + k, line, False))
    for m in re.finditer(r"`((?:build/release/demo/)?endocast(?:-viewer)? [^`]+|(?:build/release/demo/)?endocast(?:-viewer)?)`", text):
        if any(a <= m.start() < b for a, b in spans):
            continue
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1).replace("\\|", "|"), True))
    return sorted(out)


def program_of(word):
    return viewer if word.endswith("endocast-viewer") else tool


help_cache = {}


def help_text(words):
    """The --help of the program and command a line names."""
    program = program_of(words[0])
    command = words[1] if program == tool and len(words) > 1 and not words[1].startswith("-") else None
    key = (program, command)
    if key not in help_cache:
        args = [program] + ([command] if command else []) + ["--help"]
        r = subprocess.run(args, capture_output=True, text=True, timeout=60)
        help_cache[key] = (r.returncode, r.stdout + r.stderr)
    return help_cache[key]


failures, ran, checked, skipped = [], 0, 0, []


def fail(where, why):
    failures.append(f"{where}: {why}")
    print(f"FAIL {where}: {why}", flush=True)


def check_synopsis(where, line, words):
    global checked
    if words[0].endswith("endocast") and len(words) > 1 and "|" in line and not line.split()[1].startswith("-") \
            and all(w == "|" or re.fullmatch(r"[a-z-]+", w) for w in words[1:]):
        names = [w for w in words[1:] if w != "|"]  # "endocast phantom | info | slice": the commands
        for name in names:
            status, text = help_text([words[0], name])
            if status != 0:
                fail(where, f"'{words[0]} {name} --help' exits {status}")
        checked += 1
        return
    if words[0].endswith("endocast") and len(words) > 1 and words[1] in ("COMMAND", "WHAT"):
        words = words[:1]
    status, text = help_text(words)
    if status != 0:
        fail(where, f"'{' '.join(words[:2])} --help' exits {status}: {text.strip()[:200]}")
        return
    for option in sorted(set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", line))):
        if not re.search(re.escape(option) + r"(?![a-z0-9-])", text):
            fail(where, f"{option} is not an option of '{' '.join(words[:2])}' (its --help does not list it)")
    checked += 1


def run_line(where, words, cwd):
    global ran
    args = list(words)
    args[0] = program_of(args[0])
    if args[0] is None:
        skipped.append(f"{where}: no viewer in this build")
        return
    if args[0] == viewer and "--screenshot" not in args and "--help" not in args:
        args += ["--headless", "--no-settings", "--screenshot", os.path.join(cwd, "viewer-line.png")]
        if "--size" not in args:
            args += ["--size", "160x120"]
    if words[0] == "python3":
        args[0] = python
        args[1] = os.path.join(source, args[1])
    start = time.time()
    try:
        r = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600)
    except subprocess.TimeoutExpired:
        fail(where, "did not finish in 600 s")
        return
    print(f"ran  {where} in {time.time() - start:.1f} s (exit {r.returncode}): {' '.join(words)}", flush=True)
    if r.returncode != 0:
        fail(where, f"exit status {r.returncode}:\n{(r.stdout + r.stderr).strip()[-1500:]}")
    ran += 1


shutil.rmtree(work, ignore_errors=True)  # nothing left from an earlier run may stand in for a step
pages = [os.path.join(source, "README.md")] + sorted(glob.glob(os.path.join(source, "docs", "*.md")))
for page in pages:
    name = os.path.relpath(page, source)
    cwd = os.path.join(work, name.replace("/", "_").replace(".md", ""))
    os.makedirs(os.path.join(cwd, "build"), exist_ok=True)  # the docs' paths are from the repository root
    for number, line, inline in command_lines(page):
        where = f"{name}:{number}"
        words = shlex.split(line.replace("|", " | ")) if PLACEHOLDER.search(line) else shlex.split(line)
        if words[0] in ("cmake", "tools/install-deps"):
            skipped.append(f"{where}: a build line, run by CI and the packaging tests: {line}")
        elif words[0] == "python3" and not words[1].startswith("tools/"):
            skipped.append(f"{where}: not one of ours: {line}")
        elif tuple(words[1:3]) in LONG:
            skipped.append(f"{where}: {LONG[tuple(words[1:3])]}: {line}")
            check_synopsis(where, line, words)
        elif inline or PLACEHOLDER.search(line):
            check_synopsis(where, line, words)
        else:
            run_line(where, words, cwd)

for s in skipped:
    print(f"skip {s}")
print(f"{ran} command lines ran, {checked} synopses checked against --help, {len(skipped)} skipped, "
      f"{len(failures)} failed")
if ran == 0 or checked == 0:
    print("FAIL: found no documented command lines (is SOURCE_DIR right?)")
    sys.exit(1)
sys.exit(1 if failures else 0)
