#!/usr/bin/env python3
"""hostile_messages.py ENDOCAST OUT_DIR [VIEWER]: what the tools print stays safe for a terminal
and short, and a write cut by the file-size limit is reported (issue 28).

- a file name with ESC, a C1 control (0x9b, CSI to an 8-bit terminal) and a NUL-free raw byte:
  the message shows them as \\xNN, never raw;
- `ulimit -f` (SIGXFSZ): the write fails with "File too large", exit 1, no temporary left, the old
  file intact;
- the viewer: a settings file with ESC and NUL in its lines is echoed escaped and whole (not cut at
  the NUL); a `--set` value with ESC and 100,000 characters is echoed escaped, once, and cut."""
import pathlib
import resource
import subprocess
import sys

RAW = (b"\x1b", b"\x9b", b"\x07")


def check_printable(what, data, failures):
    for raw in RAW:
        if raw in data:
            failures.append("%s: the raw byte %r reached the terminal" % (what, raw))


def main(tool, out, viewer=None):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    failures = []

    hostile = out / ("scan\x1b[31m\x9b\x07.nrrd").encode("latin-1").decode("utf-8", "surrogateescape")
    info = subprocess.run([tool, "info", str(hostile)], capture_output=True, timeout=60)
    print(info.stderr.decode("utf-8", "replace"))
    check_printable("info of a hostile name", info.stdout + info.stderr, failures)
    if info.returncode != 1 or b"\\x1b[31m\\x9b\\x07.nrrd: file does not exist" not in info.stderr:
        failures.append("info does not name the hostile file escaped (\\x1b, \\x9b, \\x07)")
    command = subprocess.run([tool, "frob\x1b[2J"], capture_output=True, timeout=60)
    check_printable("an unknown command", command.stdout + command.stderr, failures)

    # the file-size limit: 64 KiB, far below the phantom's 2.4 MB
    target = out / "limited.nrrd"
    target.write_bytes(b"the old file\n")
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))
    cut = subprocess.run([tool, "phantom", "--phantom-size", "96x96x128", "--spacing", "1.5", "--out", str(target)],
                         capture_output=True, text=True, timeout=300, preexec_fn=limit)
    print(cut.stdout, cut.stderr)
    if cut.returncode != 1:
        failures.append("a write beyond ulimit -f exits %d (a signal is negative), not 1" % cut.returncode)
    if "File too large" not in cut.stderr or "ulimit -f" not in cut.stderr:
        failures.append("a write beyond ulimit -f does not say 'File too large' and name the limit")
    if target.read_bytes() != b"the old file\n":
        failures.append("the old file changed")
    left = [p.name for p in out.iterdir() if p.name.startswith(".endocast-")]
    if left:
        failures.append("temporaries left behind: %s" % left)

    if viewer:
        conf = out / "hostile.conf"
        conf.write_bytes(b"fov_degrees = 1\x1b[2J00\nk = a\x00b\x1b]0;title\x07\n")
        run = subprocess.run([viewer, "--settings", str(conf), str(out / "nowhere.nrrd"), "--headless",
                              "--screenshot", str(out / "x.png")], capture_output=True, timeout=120)
        err = run.stderr.decode("utf-8", "replace")
        print(err)
        check_printable("the viewer's settings warnings", run.stdout + run.stderr, failures)
        if "\\x1b[2J00" not in err or "a\\x00b\\x1b]0;title\\x07" not in err:
            failures.append("the viewer's settings warnings are not escaped whole (past the NUL)")
        long = "mpr_size_mm=\x1b[31m" + "9" * 100000
        run = subprocess.run([viewer, "--no-settings", "--set", long, "--headless", "--screenshot", str(out / "x.png")],
                             capture_output=True, timeout=120)
        err = run.stderr.decode("utf-8", "replace")
        print(err[:2000])
        check_printable("the viewer's --set echo", run.stdout + run.stderr, failures)
        if run.returncode != 2 or len(run.stderr) > 1000 or err.count("\\x1b[31m") != 1 or "more bytes" not in err:
            failures.append("the viewer's --set echo of a 100,000-character value is not escaped, once, and cut "
                            "(exit %d, %d bytes)" % (run.returncode, len(run.stderr)))

    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
