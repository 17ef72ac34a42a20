#!/usr/bin/python3
"""friction_angles.py [COUNT3D] [COUNT2D]: the element tests (triaxial, biaxial) of the paper's
material (the default: E_c 0.3 GPa, v_c 0.3, mu 18 deg, beta 0.7, eta 0.4; d50 5 mm; sigma_3
100 kPa; axial strain to 0.15), dense (compacted frictionless) and loose (compacted at mu), in 3D
and in the one-grain layer, then the dense samples at mu = 10 and 30 deg, and the dense 3D sample
of three times the grains; one run at a time on one
thread through `dem run`, and a markdown table of e0, phi_peak, phi_residual, psi at the peak and
the Rankine K_p of phi_peak, and the servo's largest and mean lateral stress error in the shear
after its first 0.5% of axial strain (docs/validation.md, "Element tests").
  bench/element/friction_angles.py            1000 spheres in 3D, 800 grains in the layer"""
import atexit, json, os, shutil, subprocess, sys, tempfile, time

here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
dem = os.path.join(here, "build", "server", "dem")
if not os.access(dem, os.X_OK):
    sys.exit("build first: cmake --build build --target dem (no %s)" % dem)
n3 = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
n2 = int(sys.argv[2]) if len(sys.argv) > 2 else 800
tmp = tempfile.mkdtemp()
atexit.register(shutil.rmtree, tmp, True)
runs = []
for scene, n in (("triaxial", n3), ("biaxial", n2)):
    for density, cf in (("dense", 0.0), ("loose", None)):
        runs.append((scene, n, density, cf, 18.0))
for scene, n in (("triaxial", n3), ("biaxial", n2)):
    for mu in (10.0, 30.0):
        runs.append((scene, n, "dense", 0.0, mu))
runs.append(("triaxial", 3 * n3, "dense", 0.0, 18.0))  # the cell's size: three times the grains
print("| scene | grains | compaction | mu [deg] | e0 | phi_peak [deg] | phi_residual [deg] "
      "| psi at peak [deg] | axial strain at peak | K_p Rankine (phi_peak) "
      "| lateral stress error, shear, max / mean [%] | run [s] |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for k, (scene, n, density, cf, mu) in enumerate(runs):
    job = {"scene": scene,
           "params": {"count": n, "compaction_friction_deg": mu if cf is None else cf,
                      "material": {"friction_deg": mu}},
           "numerics": {"threads": 1},
           "output": {"frames_at": [], "frame_every": 0}}
    path = "%s/job%d.json" % (tmp, k)
    with open(path, "w") as f:
        json.dump(job, f)
    t0 = time.time()
    r = subprocess.run([dem, "run", path, "--out", "%s/out%d" % (tmp, k), "--quiet", "--no-cache"],
                       capture_output=True, text=True)
    wall = time.time() - t0
    out = json.loads(r.stdout.strip().splitlines()[-1])
    if "error" in out:
        print("| %s | %d | %s | %g | failed: %s |" % (scene, n, density, mu, out["error"]))
        continue
    e = out["element_test"]
    psi = e["dilatancy_deg_at_peak"]
    # the servo's lag: the largest lateral stress error after the first 0.5% of axial strain
    with open("%s/out%d/series.json" % (tmp, k)) as f:
        s = json.load(f)
    c = s["columns"]
    lateral = [c.index("sigma_3")] + ([c.index("sigma_2")] if scene == "triaxial" else [])
    target = 1e5  # sigma_3, the default
    errs = [abs(r[i] - target) / target for r in s["rows"] if r[c.index("axial_strain")] > 0.005
            for i in lateral]
    lag = "%.1f / %.1f" % (100 * max(errs), 100 * sum(errs) / len(errs)) if errs else "-"
    print("| %s | %d | %s | %g | %.3f | %.1f | %.1f | %s | %.3f | %.2f | %s | %.0f |" % (
        scene, n, density, mu, e["e0"], e["phi_peak_deg"], e["phi_residual_deg"],
        "%.1f" % psi if psi is not None else "-", e["axial_strain_at_peak"],
        e["K_p_rankine"]["phi_peak"], lag, wall), flush=True)
