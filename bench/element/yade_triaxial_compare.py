#!/usr/bin/python3
"""yade_triaxial_compare.py setup|table OUT: the two ends of bench/element/yade_triaxial.sh.

setup: from demd's run in OUT/demd (summary.json, job.json, the frame at axial strain 0) writes
OUT/grains.csv (x,y,z,r [m]) and OUT/yade_setup.json (the six wall positions, sigma_3, the strain
rate, the time step, the inertial density, the material, the damping) for
bench/element/yade_triaxial.py.
table: prints the markdown table of demd (OUT/demd/series.json) against YADE (OUT/yade.csv):
q/p and the volumetric strain at axial strains 0.01 ... , phi_peak, phi_residual, the dilatancy
at the peak (api/element_test.h's definitions, recomputed here for both from the series), and
the shear's wall time and particle-steps/s; writes it to OUT/yade_triaxial.md.
"""
import csv
import json
import math
import os
import sys

STRAINS = (0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15)


def setup(out):
    s = json.load(open(out + "/demd/summary.json"))
    job = json.load(open(out + "/demd/job.json"))
    p = json.load(open(out + "/demd/frames/000000/particles.json"))
    index = json.load(open(out + "/demd/frames/index.json"))
    if index[0]["u_over_h"] != 0 or "z" not in p:
        sys.exit("yade_triaxial: demd's first frame is not the compacted 3D sample")
    with open(out + "/grains.csv", "w") as f:
        f.write("x,y,z,r\n")
        for x, y, z, r in zip(p["x"], p["y"], p["z"], p["r"]):
            f.write("%.17g,%.17g,%.17g,%.17g\n" % (x, y, z, r))
    pr, num = job["params"], job["numerics"]
    m = pr["material"]
    e = s["element_test"]
    walls = e["compaction"]["walls_m"]
    width = min(walls[1] - walls[0], walls[5] - walls[4])
    setup = {"walls_m": walls, "sigma_3": pr["sigma_3"], "strain_rate": pr["strain_rate"],
             "axial_strain_end": pr["axial_strain_end"],
             # demd's mean time step of the shear (it re-estimates dt every 20 guard intervals),
             # from the frames at its start and end
             "dt": (index[-1]["time"] - index[0]["time"]) / (index[-1]["step"] - index[0]["step"]), "density": m["density"] * num["mass_scaling"],
             "material": {"E_c": m["E_c"], "ks_kn": m["nu_c"], "friction_deg": m["friction_deg"],
                          "beta": m["beta"], "eta": m["eta"]},
             "damping": num["damping"],
             # demd's speed cap of a lateral wall: servo_max_rate x half the cell's width [m/s]
             "servo_max_speed": pr["servo_max_rate"] * 0.5 * width,
             # no twisting moment, as demd's numerics.twisting false; DEMD_YADE_ALPHA_KTW=2:
             # YADE's default elastic, uncapped twist
             "alpha_ktw": float(os.environ.get("DEMD_YADE_ALPHA_KTW", "0"))}
    if num["twisting"]:
        sys.exit("yade_triaxial: demd's twisting moment has no counterpart here")
    json.dump(setup, open(out + "/yade_setup.json", "w"), indent=1)


def load_demd(out):
    s = json.load(open(out + "/demd/series.json"))
    c = s["columns"]
    col = {k: [r[c.index(k)] for r in s["rows"] if r[c.index("axial_strain")] is not None]
           for k in ("axial_strain", "volumetric_strain", "sigma_1", "sigma_2", "sigma_3")}
    sm = json.load(open(out + "/demd/summary.json"))
    steps = sm["steps"] - sm["element_test"]["compaction"]["steps"]
    wall = sm["timing_s"]["shear"]
    return col, wall, steps, sm["particles"]


def load_yade(out):
    rows = list(csv.DictReader(open(out + "/yade.csv")))
    col = {k: [float(r[k]) for r in rows]
           for k in ("axial_strain", "volumetric_strain", "sigma_1", "sigma_2", "sigma_3")}
    done = None
    for line in open(out + "/yade_stdout.log"):
        if line.startswith("YADE_DONE "):
            done = json.loads(line[len("YADE_DONE "):])
    if done is None:
        sys.exit("yade_triaxial: YADE did not finish (see %s/yade_stderr.log)" % out)
    return col, done["wall_s"], done["steps"], done["grains"]


def at(xs, ys, x):
    """ys linearly interpolated at x (None beyond the run)"""
    for k in range(1, len(xs)):
        if xs[k - 1] <= x <= xs[k]:
            f = (x - xs[k - 1]) / (xs[k] - xs[k - 1]) if xs[k] > xs[k - 1] else 0
            return ys[k - 1] + f * (ys[k] - ys[k - 1])
    return None


def angles(col):
    """api/element_test.cc's element_summary: phi from sigma_1 and the mean lateral stress; the
    peak, the residual (mean over the last quarter of the strain reached), psi from the
    least-squares slope of eps_v over eps_1 within +-0.01 of the peak"""
    e1, ev = col["axial_strain"], col["volumetric_strain"]
    lat = [0.5 * (a + b) for a, b in zip(col["sigma_2"], col["sigma_3"])]
    phi = [math.degrees(math.asin((s1 - s3) / (s1 + s3))) if s1 + s3 > 0 else 0
           for s1, s3 in zip(col["sigma_1"], lat)]
    k = max(range(len(phi)), key=phi.__getitem__)
    res = [f for x, f in zip(e1, phi) if x >= 0.75 * e1[-1]]
    win = [(x, v) for x, v in zip(e1, ev) if abs(x - e1[k]) <= 0.01]
    mx = sum(x for x, _ in win) / len(win)
    mv = sum(v for _, v in win) / len(win)
    r = sum((x - mx) * (v - mv) for x, v in win) / sum((x - mx) ** 2 for x, _ in win)
    psi = math.degrees(math.asin(-r / (2 - r)))
    return phi[k], e1[k], sum(res) / len(res), psi


def table(out):
    runs = {"demd": load_demd(out), "YADE 2023.02a": load_yade(out)}
    lines = ["| axial strain | " + " | ".join("q/p %s | eps_v %s" % (n, n) for n in runs) + " |",
             "|---|" + "---|---|" * len(runs)]
    for x in STRAINS:
        cells = []
        for col, _, _, _ in runs.values():
            p = [(a + b + c) / 3 for a, b, c in zip(col["sigma_1"], col["sigma_2"], col["sigma_3"])]
            q = [a - 0.5 * (b + c) for a, b, c in zip(col["sigma_1"], col["sigma_2"], col["sigma_3"])]
            qp = at(col["axial_strain"], [a / b for a, b in zip(q, p)], x)
            ev = at(col["axial_strain"], col["volumetric_strain"], x)
            cells += ["%.3f" % qp if qp is not None else "-", "%.4f" % ev if ev is not None else "-"]
        lines.append("| %.3f | %s |" % (x, " | ".join(cells)))
    lines += ["", "| | " + " | ".join(runs) + " |", "|---|" + "---|" * len(runs)]
    a = {n: angles(r[0]) for n, r in runs.items()}
    for label, i, fmt in (("phi_peak [deg]", 0, "%.1f"), ("axial strain at the peak", 1, "%.3f"),
                          ("phi_residual [deg] (last quarter)", 2, "%.1f"),
                          ("psi at the peak [deg]", 3, "%.1f")):
        lines.append("| %s | %s |" % (label, " | ".join(fmt % v[i] for v in a.values())))
    lines.append("| shear: steps | %s |" % " | ".join("%d" % r[2] for r in runs.values()))
    lines.append("| shear: wall time [s] | %s |" % " | ".join("%.1f" % r[1] for r in runs.values()))
    lines.append("| shear: particle-steps/s | %s |" % " | ".join(
        "%.3g" % (r[3] * r[2] / r[1]) for r in runs.values()))
    # the servos: the lateral stresses' largest and mean error after 0.5% of axial strain
    target = json.load(open(out + "/yade_setup.json"))["sigma_3"]
    errs = {}
    for n, r in runs.items():
        col = r[0]
        errs[n] = [abs(v - target) / target for k, x in enumerate(col["axial_strain"]) if x > 0.005
                   for v in (col["sigma_2"][k], col["sigma_3"][k])]
    lines.append("| lateral stress error after 0.005, max / mean [%%] | %s |" % " | ".join(
        "%.2f / %.2f" % (100 * max(e), 100 * sum(e) / len(e)) for e in errs.values()))
    # how closely the curves follow each other: |q/p demd - q/p YADE| every 0.0025 of axial strain
    (n0, r0), (n1, r1) = list(runs.items())[:2]
    qp = {}
    for n, r in runs.items():
        col = r[0]
        qp[n] = [(a - 0.5 * (b + c)) / ((a + b + c) / 3)
                 for a, b, c in zip(col["sigma_1"], col["sigma_2"], col["sigma_3"])]
    lines.append("")
    for lim in (0.075, 1.0):
        d = []
        x = 0.0025
        while x <= lim + 1e-9:
            a0 = at(r0[0]["axial_strain"], qp[n0], x)
            a1 = at(r1[0]["axial_strain"], qp[n1], x)
            if a0 is None or a1 is None:
                break
            d.append(abs(a0 - a1))
            x += 0.0025
        if d:
            lines.append("The difference |q/p %s - q/p %s| every 0.0025 of axial strain up to "
                         "%.3f: mean %.4f, largest %.4f." % (n0, n1, x - 0.0025, sum(d) / len(d),
                                                            max(d)))
    text = "\n".join(lines) + "\n"
    open(out + "/yade_triaxial.md", "w").write(text)
    print(text, end="")


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("setup", "table"):
        sys.exit(__doc__)
    (setup if sys.argv[1] == "setup" else table)(sys.argv[2])
