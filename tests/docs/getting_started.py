#!/usr/bin/env python3
"""getting_started.py SOURCE WORK: runs the shell lines of docs/getting-started.md, step 1
("Install"), exactly as written: in WORK/tree, a copy of SOURCE's files (git's tracked and
untracked ones, not what it ignores), with HOME=WORK/home, so that `$HOME/.local` is a scratch
prefix. The consumer's first_sample must then print what the page shows."""
import os
import re
import shutil
import subprocess
import sys


def main(source, work):
    shutil.rmtree(work, ignore_errors=True)
    tree, home = os.path.join(work, "tree"), os.path.join(work, "home")
    os.makedirs(home)
    listed = subprocess.run(["git", "-C", source, "ls-files", "-co", "--exclude-standard", "-z"], capture_output=True)
    if listed.returncode == 0:
        for f in filter(None, listed.stdout.decode().split("\0")):
            if os.path.isfile(os.path.join(source, f)):
                os.makedirs(os.path.dirname(os.path.join(tree, f)), exist_ok=True)
                shutil.copy2(os.path.join(source, f), os.path.join(tree, f))
    else:  # not a git checkout (an unpacked release): everything but the build folders
        shutil.copytree(source, tree, ignore=shutil.ignore_patterns("build", ".git"))
    page = open(os.path.join(source, "docs", "getting-started.md")).read()
    step = page.split("## 1.", 1)[1].split("\n## ", 1)[0]
    lines = [l for block in re.findall(r"```sh\n(.*?)```", step, re.S) for l in block.splitlines() if l.strip()]
    env = dict(os.environ, HOME=home)
    out = ""
    for line in lines:
        print("$", line, flush=True)
        r = subprocess.run(line, shell=True, cwd=tree, env=env, capture_output=True, text=True, timeout=900)
        out = r.stdout
        if r.returncode != 0:
            print(r.stdout[-3000:], r.stderr[-3000:])
            print(f"FAIL: '{line}' exits {r.returncode}")
            return 1
    shown = re.search(r"<!-- output of first_sample -->\n```text\n(.*?)```", page, re.S).group(1)
    if out != shown:
        print(f"FAIL: the consumer's first_sample prints\n{out}\nbut the page shows\n{shown}")
        return 1
    print(f"ok: {len(lines)} lines ran as written; first_sample printed what the page shows")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
