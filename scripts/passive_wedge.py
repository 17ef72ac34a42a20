#!/usr/bin/env python3
"""Is the sand body long enough for the classical passive mechanism? One markdown row per run.

    passive_wedge.py NAME=RUN_DIR ...
    passive_wedge.py NAME=K_RESIDUAL,K_WINDOW,H,E0,D50 ...   (a run's figures, e.g. from a table
                                   of docs/validation.md; the default job's gamma, h, density and
                                   body length 0.4 m, the wall 0.03 m in at the end)

For each earth-pressure run (summary.json, job.json, frames/index.json) the friction angle phi
of the body is found from its K (the residual K and the largest K over windows of 0.005 in u/h,
from series.json) under two classical wedge theories, and with it the horizontal reach of the
failure plane from the wall foot, against the body's length in front of the wall at the end of
the push:

- K is 2 E_h / (gamma h^2 d50) (the paper's normalisation, h the wall height); the passive force
  of a layer d50 deep and H high is K_p gamma_b H^2 d50 / 2, with H the settled height and
  gamma_b = rho g / (1 + e0) its unit weight, so K_p = K (h / H)^2 (gamma / gamma_b).
- Rankine (smooth wall, delta = 0): K_p = tan^2(45 + phi/2); the failure plane rises from the
  wall foot at alpha = 45 - phi/2 to the horizontal and reaches the surface at
  L = H cot(alpha) = H tan(45 + phi/2) = H sqrt(K_p).
- Coulomb (planar wedge, wall friction delta = phi for the very rough wall): K_p =
  cos^2(phi) / (cos(delta) (1 - sqrt(sin(phi + delta) sin(phi) / cos(delta)))^2), the minimum
  over the plane's angle alpha of the wedge's K(alpha) = sin(alpha + phi) /
  (tan(alpha) cos(alpha + phi + delta)); L = H cot(alpha) at that minimum. A planar wedge
  overestimates K_p against the curved (log-spiral) surface of a rough wall, so the phi it gives
  is a lower bound and its L an upper one.
"""
import json
import math
import os
import sys


def coulomb_kp(phi, delta):
    """K_p and the critical plane angle [deg] of Coulomb's passive wedge (vertical wall, level
    surface): the minimum of the wedge's K(alpha) over alpha (a golden-section search)."""
    p, d = math.radians(phi), math.radians(delta)
    top = math.pi / 2 - p - d

    def k(a):
        return math.sin(a + p) / (math.tan(a) * math.cos(a + p + d))

    lo, hi = 1e-6, top - 1e-6
    g = (math.sqrt(5) - 1) / 2
    for _ in range(200):
        a1, a2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if k(a1) < k(a2):
            hi = a2
        else:
            lo = a1
    a = 0.5 * (lo + hi)
    return k(a), math.degrees(a)


def solve(f, target, lo, hi):
    """phi in [lo, hi] with f(phi) = target, f increasing (bisection)."""
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if f(mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def largest_window(series):
    c = series["columns"]
    iu, ik = c.index("u_over_h"), c.index("K")
    bins = {}
    for r in series["rows"]:
        if r[ik] is not None and r[iu] < 0.15:
            bins.setdefault(int(r[iu] / 0.005), []).append(r[ik])
    return max(sum(v) / len(v) for v in bins.values())


def run_figures(d):
    """K (residual, largest window), H [m], e0, d50 [m], gamma [N/m^3], h [m], density [kg/m^3]
    and the body's length in front of the wall at the end of the push [m] of a run folder."""
    s = json.load(open(os.path.join(d, "summary.json")))
    p = json.load(open(os.path.join(d, "job.json")))["params"]
    body = json.load(open(os.path.join(d, "frames", "index.json")))[-1]["body"]
    k_win = largest_window(json.load(open(os.path.join(d, "series.json"))))
    return (s["K_residual"], k_win, s["settle"]["height_m"], s["e0"], p["d50"], p["gamma"],
            p["height"], p["material"]["density"], body[2] - body[0])


def row(name, d):
    if "," in d:  # figures given: the default job's gamma, h, density and end geometry
        k_res, k_win, H, e0, d50 = (float(v) for v in d.split(","))
        fig = (k_res, k_win, H, e0, d50, 16750.0, 0.2, 2600.0, 0.4 - 0.005 - 0.15 * 0.2)
    else:
        fig = run_figures(d)
    k_res, k_win, H, e0, d50, gamma, h, rho, length = fig
    gamma_b = rho * 9.81 / (1 + e0)
    scale = (h / H) ** 2 * (gamma / gamma_b)
    cells = [name, "%g" % (1000 * d50), "%.3f" % H, "%.3f" % length]
    for K in (k_res, k_win):
        kp = K * scale
        phi_r = solve(lambda f: math.tan(math.radians(45 + f / 2)) ** 2, kp, 1, 89)
        l_r = H * math.tan(math.radians(45 + phi_r / 2))
        phi_c = solve(lambda f: coulomb_kp(f, f)[0], kp, 1, 44.9)
        alpha_c = coulomb_kp(phi_c, phi_c)[1]
        l_c = H / math.tan(math.radians(alpha_c))
        cells += ["%.2f" % K, "%.2f" % kp, "%.1f" % phi_r, "%.1f" % (45 - phi_r / 2), "%.3f" % l_r,
                  "%.1f" % phi_c, "%.1f" % alpha_c, "%.3f" % l_c]
    return "| " + " | ".join(cells) + " |"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    head = ["run", "d50 [mm]", "H [m]", "body length at the end [m]"]
    for which in ("residual", "largest window"):
        head += ["K (%s)" % which, "K_p", "phi Rankine [deg]", "alpha Rankine [deg]", "L Rankine [m]",
                 "phi Coulomb delta=phi [deg]", "alpha Coulomb [deg]", "L Coulomb [m]"]
    print("| " + " | ".join(head) + " |")
    print("|" + " --- |" * len(head))
    for a in sys.argv[1:]:
        name, d = a.split("=", 1)
        print(row(name, d))


if __name__ == "__main__":
    main()
