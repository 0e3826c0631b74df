"""The per-scan jobs over a cohort of scans on Dask (docs/python.md "A cohort").

    python3 -m endocast.cohort SCAN... --out DIR [--scheduler ADDRESS] [--workers N]
                               [--jobs tagging,frames,centreline,mesh,polyps,cleanse]

A scan is a DICOM folder, a volume file, or ``phantom:PRESET`` (``phantom:PRESET:SEED`` for
another seed, ``phantom:PRESET:SEED:NX,NY,NZ:MM`` for another size and isotropic spacing). ``--list FILE`` reads more,
one per line. Each scan's results go to ``DIR/<scan id>/`` (written to a temporary folder and
renamed when complete, so a folder there is a finished scan); one row per scan goes to
``DIR/summary.csv``. A scan that raises is reported there with its message while the others
go on, and is tried again by the next run; finished scans are not redone.

Without ``--scheduler`` a local cluster runs one single-threaded worker process per core
(``--workers``); with it, the same code runs on that ``dask.distributed`` scheduler, whose
workers must import this package and reach the scans and DIR by the same paths.
"""

import argparse
import csv
import json
import os
import re
import shutil
import sys
import tempfile
import time

JOBS = ("tagging", "frames", "centreline", "mesh", "polyps", "coverage", "cleanse")
DEFAULT_JOBS = ("tagging", "frames", "centreline", "polyps")
SUMMARY_FIELDS = ["scan", "id", "status", "seconds", "size", "spacing_mm", "levels", "fluid_hu", "centreline_mm",
                  "frames", "mesh_vertices", "polyp_candidates", "seen_both_ways", "seen_after_visits", "cleansed_voxels", "error"]


def scan_id(scan, taken):
    """A folder name for the scan: its last path parts, made safe and unique within the cohort."""
    base = scan.rstrip("/")
    if base.startswith("phantom:"):
        name = base.replace(":", "_").replace(",", "x")
    else:
        parts = base.split(os.sep)
        name = "_".join(p for p in parts[-2:] if p) or "scan"
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "scan"
    unique, k = name, 2
    while unique in taken:
        unique, k = f"{name}_{k}", k + 1
    taken.add(unique)
    return unique


def load(scan):
    """The scan's volume (and the phantom's ground truth, or None)."""
    import endocast

    if scan.startswith("phantom:"):
        fields = scan.split(":")
        if len(fields) < 2 or len(fields) > 5 or not fields[1]:
            raise endocast.Error("phantom:PRESET[:SEED[:NX,NY,NZ[:MM]]] expected, not '" + scan + "'")
        params = {"threads": 1}
        try:
            if len(fields) >= 3 and fields[2]:
                params["seed"] = int(fields[2])
            if len(fields) >= 4:
                params["size"] = tuple(int(n) for n in fields[3].split(","))
            if len(fields) == 5:
                params["spacing"] = (float(fields[4]),) * 3
        except ValueError:
            raise endocast.Error("phantom:PRESET[:SEED[:NX,NY,NZ[:MM]]] expected, not '" + scan + "'") from None
        volume, truth, _ = endocast.phantom(fields[1], **params)
        return volume, truth
    return endocast.read(scan), None


def qa_frames(volume, line, out, count=4, size=256):
    """Frames along the centreline's first segment, looking along it (count PNGs)."""
    import numpy as np

    import endocast

    if not line["segments"]:
        return 0
    points = np.array(line["segments"][0]["points_mm"])
    if len(points) < 10:
        return 0
    written = 0
    for k in range(count):
        i = int((k + 0.5) / count * (len(points) - 6))
        eye, ahead = points[i], points[i + 5]
        frame = endocast.render(volume, tuple(eye), tuple(ahead - eye), width=size, height=size, threads=1)
        endocast.write_png(os.path.join(out, f"frame_{k}.png"), frame["shaded"])
        written += 1
    return written


def process_scan(scan, sid, out_dir, jobs):
    """Runs the jobs on one scan into out_dir/sid; returns its summary row (never raises)."""
    row = {"scan": scan, "id": sid, "status": "ok", "error": ""}
    final = os.path.join(out_dir, sid)
    if os.path.isfile(os.path.join(final, "result.json")):
        with open(os.path.join(final, "result.json")) as f:
            done = json.load(f)
        done["status"] = "done before"
        return done
    start = time.monotonic()
    work = tempfile.mkdtemp(prefix=sid + ".", dir=out_dir)
    try:
        import endocast

        volume, truth = load(scan)
        row["size"] = "x".join(str(n) for n in reversed(volume.shape))
        row["spacing_mm"] = ",".join(f"{s:g}" for s in volume.spacing)
        if truth is not None:
            with open(os.path.join(work, "truth.json"), "w") as f:
                json.dump(truth, f)
        if "tagging" in jobs:
            t = endocast.tagging(volume, threads=1)
            row["levels"], row["fluid_hu"] = len(t["levels"]), t["fluid_hu"]
            with open(os.path.join(work, "tagging.json"), "w") as f:
                json.dump(t, f)
        line = None
        if any(j in jobs for j in ("centreline", "frames")):
            line = endocast.centreline(volume, threads=1)
            row["centreline_mm"] = sum(s.get("length_mm", 0.0) for s in line["segments"])
            if "centreline" in jobs:
                with open(os.path.join(work, "centreline.json"), "w") as f:
                    json.dump(line, f)
        if "frames" in jobs:
            row["frames"] = qa_frames(volume, line, work)
        if "mesh" in jobs:
            m = endocast.wall_mesh(volume, threads=1)
            row["mesh_vertices"] = len(m["vertices"])
            endocast.write_mesh(m, os.path.join(work, "wall.ply"))
        if "polyps" in jobs:
            c = endocast.polyp_candidates(volume, threads=1)
            row["polyp_candidates"] = len(c["candidates"])
            with open(os.path.join(work, "polyps.json"), "w") as f:
                json.dump(c, f)
        if "coverage" in jobs:
            c = endocast.coverage(volume, threads=1)
            row["seen_both_ways"], row["seen_after_visits"] = c["seen_share"]["both"], c["seen_share"]["after_visits"]
            with open(os.path.join(work, "coverage.json"), "w") as f:
                json.dump(c, f)
        if "cleanse" in jobs:
            cleansed, changes, _ = endocast.cleanse(volume, threads=1)
            row["cleansed_voxels"] = int((changes.array > 0).sum())
            endocast.write(cleansed, os.path.join(work, "cleansed.nii.gz"))
        row["seconds"] = round(time.monotonic() - start, 3)
        with open(os.path.join(work, "result.json"), "w") as f:
            json.dump(row, f)
        if os.path.isdir(final):  # a folder left by a run that failed: replaced
            shutil.rmtree(final)
        os.rename(work, final)
    except Exception as e:  # reported in the summary; the other scans go on
        shutil.rmtree(work, ignore_errors=True)
        row["status"], row["error"] = "failed", f"{type(e).__name__}: {e}"
        row["seconds"] = round(time.monotonic() - start, 3)
    return row


def run(scans, out_dir, jobs=DEFAULT_JOBS, scheduler=None, workers=None, progress=None):
    """Processes the scans on Dask; writes out_dir/summary.csv and returns its rows in scan order."""
    from distributed import Client, LocalCluster, as_completed

    unknown = [j for j in jobs if j not in JOBS]
    if unknown:
        raise ValueError("unknown jobs: " + ", ".join(unknown) + " (known: " + ", ".join(JOBS) + ")")
    os.makedirs(out_dir, exist_ok=True)
    taken = set()
    ids = [scan_id(s, taken) for s in scans]
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(process_scan, s, i, os.path.abspath(out_dir), tuple(jobs), pure=False, key=f"scan-{i}")
                   for s, i in zip(scans, ids)]
        rows = {}
        for future in as_completed(futures):
            row = future.result()
            rows[row["id"]] = row
            if progress:
                progress(row)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    ordered = [rows[i] for i in ids]
    summary = os.path.join(out_dir, "summary.csv")
    with open(summary + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in ordered:
            w.writerow(r)
    os.replace(summary + ".tmp", summary)
    return ordered


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m endocast.cohort", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scans", nargs="*", help="DICOM folders, volume files or phantom:PRESET[:SEED[:NX,NY,NZ[:MM]]]")
    p.add_argument("--list", help="a text file with more scans, one per line")
    p.add_argument("--out", required=True, help="the result folder")
    p.add_argument("--jobs", default=",".join(DEFAULT_JOBS), help="comma-separated, of " + ", ".join(JOBS))
    p.add_argument("--scheduler", help="a dask.distributed scheduler address (default: a local cluster)")
    p.add_argument("--workers", type=int, help="local cluster: worker processes (default: one per core)")
    a = p.parse_args(argv)
    scans = list(a.scans)
    if a.list:
        with open(a.list) as f:
            scans += [line.strip() for line in f if line.strip() and not line.startswith("#")]
    if not scans:
        p.error("no scans given")
    if a.workers is not None and a.workers < 1:
        p.error("--workers must be at least 1")
    start = time.monotonic()

    def report(row):
        print(f"{row['status']:>11}  {row['id']}  {row.get('seconds', '')} s  {row.get('error', '')}".rstrip(), flush=True)

    try:
        rows = run(scans, a.out, [j for j in a.jobs.split(",") if j], a.scheduler, a.workers, report)
    except ValueError as e:
        p.error(str(e))
    failed = sum(r["status"] == "failed" for r in rows)
    print(f"{len(rows)} scans in {time.monotonic() - start:.1f} s: {len(rows) - failed} finished, {failed} failed; "
          f"wrote {os.path.join(a.out, 'summary.csv')}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
