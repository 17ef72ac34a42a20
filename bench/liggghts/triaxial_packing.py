#!/usr/bin/env python3
# triaxial_packing.py: the compacted sample of a triaxial job (`dem run` of a job with
# output.frames_at [0]: frame 0 is the sample at the end of the compaction) as a 3D packing in the
# format of `dem_bench_throughput scaling --write-packing` ("# key value" lines: time step,
# material, skin; "# wall nx ny nz px py pz friction_deg" lines; then "x,y,z,r" lines), for
# `dem_bench_throughput scaling --packing3d` and bench/liggghts/box3d_throughput.py (never used by
# the tests).
#   bench/liggghts/triaxial_packing.py OUT_DIR PACKING
# The six walls stand where the compaction left them (summary element_test.compaction.walls_m:
# left, right, bottom, top, back, front along x, y, z), frictionless as the scene's; the skin is
# the element tests' 0.1 of the mean radius; the time step is the job's (summary dt_s).
import json
import os
import sys

import h5py
import numpy as np


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: triaxial_packing.py OUT_DIR PACKING")
    out, packing = sys.argv[1], sys.argv[2]
    job = json.load(open(os.path.join(out, "job.json")))
    summary = json.load(open(os.path.join(out, "summary.json")))
    if job.get("scene") != "triaxial":
        sys.exit("triaxial_packing: %s is not a triaxial job's output" % out)
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        frame = f["frames/000000"]
        if frame.attrs["step"] != summary["element_test"]["compaction"]["steps"]:
            sys.exit("triaxial_packing: frame 0 is not the compacted sample (run the job with "
                     "output.frames_at [0])")
        pos = np.asarray(frame["grains/position"][()], dtype=float)
        r = np.asarray(frame["grains/r"][()], dtype=float)
    mat = job["params"]["material"]
    walls = summary["element_test"]["compaction"]["walls_m"]
    with open(packing, "w") as f:
        f.write("# dt %.17g\n" % summary["dt_s"])
        for k in ("E_c", "nu_c", "friction_deg", "density", "beta", "eta"):
            f.write("# %s %.17g\n" % (k, mat[k]))
        f.write("# skin %.17g\n" % (0.1 * r.mean()))
        f.write("# d50 %.17g\n" % job["params"]["d50"])
        for w, at in enumerate(walls):   # 2a the low, 2a + 1 the high wall of axis a
            n = [0, 0, 0]
            n[w // 2] = 1 if w % 2 == 0 else -1
            p = [0.0, 0.0, 0.0]
            p[w // 2] = at
            f.write("# wall %g %g %g %.17g %.17g %.17g 0\n" % (*n, *p))
        for (x, y, z), rr in zip(pos, r):
            f.write("%.17g,%.17g,%.17g,%.17g\n" % (x, y, z, rr))
    print("triaxial_packing: %d grains, mean radius %.4g m, into %s" % (len(r), r.mean(), packing))


if __name__ == "__main__":
    main()
