#!/usr/bin/python3
"""slurm_overhead.py [N]: what the Slurm executor adds to each job's start.

For each executor (demd --executor local, one worker of one thread; demd --executor slurm on the
one-node test cluster of tests/slurm/cluster.sh, one cpu a job), submits N small earth_pressure
jobs (default 5) one at a time to an otherwise idle daemon and times each from just before its
POST to its first progress event on the event stream (GET /api/v1/events), then cancels it.
Prints each time, and the minimum, median and maximum per executor and the difference of the
medians: the overhead of sbatch, Slurm's scheduling and launch, and the executor's polling.
Run from the repository root after building build/server/demd and build/server/dem; as root
(the test cluster's daemons run as root).
"""
import os
import shutil
import statistics
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "tests", "slurm"))
from demd_slurm import Demd, Events, free_port, job_body, on_test_cluster  # noqa: E402

DEMD = os.path.join(REPO, "build", "server", "demd")
DEM = os.path.join(REPO, "build", "server", "dem")


def times(tmp, name, args, n):
    data = os.path.join(tmp, name)
    d = Demd(DEMD, data, free_port(), os.path.join(tmp, name + ".log"), args)
    out = []
    try:
        ev = Events(d.port)
        time.sleep(0.2)  # the stream is open before the first POST
        for k in range(n):
            t0 = time.time()
            st, rec = d.call("POST", "/api/v1/jobs", job_body(k + 1))
            if st != 201:
                raise RuntimeError("%s: POST answered %d: %s" % (name, st, rec))
            first = ev.first("progress", 60, job=rec["id"])
            if first is None:
                raise RuntimeError("%s: no progress event within 60 s" % name)
            out.append(first[0] - t0)
            d.call("DELETE", "/api/v1/jobs/" + rec["id"])
            d.wait(rec["id"], lambda r: r["state"] not in ("queued", "running"), 30)
    finally:
        d.stop()
    return out


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    tmp = tempfile.mkdtemp(prefix="demd_slurm_bench_")
    try:
        local = times(tmp, "local", ["--workers", "1", "--threads-per-job", "1"], n)
        slurm = on_test_cluster(tmp, "slurm_overhead", lambda: times(
            tmp, "slurm", ["--executor", "slurm", "--slurm-cpus", "1", "--slurm-max-jobs", "1",
                           "--dem-bin", DEM], n))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("submission to first progress event [s], %d jobs each, one at a time" % n)
    for name, t in (("local", local), ("slurm", slurm)):
        print("%-6s %s  min %.2f median %.2f max %.2f" % (
            name, " ".join("%.2f" % x for x in t), min(t), statistics.median(t), max(t)))
    print("slurm adds %.2f s a job (difference of the medians)" %
          (statistics.median(slurm) - statistics.median(local)))


if __name__ == "__main__":
    main()
