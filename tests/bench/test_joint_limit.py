"""bench/accuracy/joint_limit.py: the joint fit of two wall-speed ladders recovers a known limit
from synthetic sweep rows, states an uncertainty that covers it under noise, and refuses a limit of
the final contacts above the contacts at the start."""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench", "accuracy"))
import joint_limit as jl  # noqa: E402

LOCAL_V = [0.00078125, 0.0015625, 0.003125, 0.00625, 0.0125, 0.025, 0.05]
DASHPOT_V = [0.003125, 0.0125, 0.025, 0.05]


def rows_for(k0s, p=0.79, q=1.0, a_rel=8.0, b_rel=1.0, noise=0.0, seed=0):
    """Sweep rows (read_runs' shape) of packings with limits k0s: K_local = K0 (1 + a_rel v^p),
    K_dashpot = K0 (1 + b_rel v^q), each times (1 + noise N(0, 1)); p and q on the fit's grids."""
    rng = np.random.default_rng(seed)
    rows = {}
    for s, k0 in enumerate(k0s, start=1):
        for v in LOCAL_V:
            k = k0 * (1 + a_rel * v ** p) * (1 + noise * rng.standard_normal())
            name = "reference" if v == 0.0125 else "dt0.8" if v == 0.05 else "v%g" % v
            rows[(s, name)] = {"status": "ok", "overrides": "dt_safety=0.8 wall_velocity=%g" % v,
                               "dt_safety": "0.8", "wall_velocity": repr(v), "K_max": repr(k),
                               "K_residual": repr(0.7 * k), "push_wall_s": repr(1.0 / v),
                               "push_steps": repr(int(1000 / v)), "contacts_start": "5000",
                               "contacts_end": repr(4000.0 * (1 - 2 * v))}
        for v in DASHPOT_V:
            k = k0 * (1 + b_rel * v ** q) * (1 + noise * rng.standard_normal())
            rows[(s, "a0_z0.3_v%g" % v)] = {
                "status": "ok",
                "overrides": "dt_safety=0.8 wall_velocity=%g numerics.damping=0 numerics.contact_damping=0.3" % v,
                "dt_safety": "0.8", "wall_velocity": repr(v), "K_max": repr(k), "K_residual": repr(0.7 * k),
                "push_wall_s": repr(1.0 / v), "push_steps": repr(int(1000 / v)), "contacts_start": "5000",
                "contacts_end": repr(4000.0 * (1 - v))}
    return rows


def test_exact_ladders_give_their_limit_and_exponents():
    rows = rows_for([10.0, 6.0, 5.0])
    fit = jl.fit_joint(jl.two_ladders(rows, "K_max", 0.05))
    assert abs(fit["p"] - 0.79) < 1e-9 and abs(fit["q"] - 1.0) < 1e-9
    for s, k0 in zip((1, 2, 3), (10.0, 6.0, 5.0)):
        assert abs(fit["seeds"][s]["K0"] - k0) < 1e-9 * k0
        assert abs(fit["seeds"][s]["a"] - 8.0 * k0) < 1e-6 * k0  # a_rel K0


def test_a_noisy_fit_covers_the_limit_within_its_uncertainty():
    k0s = [10.0, 6.0, 5.0]
    rows = rows_for(k0s, p=0.8, q=1.1, noise=0.03, seed=4)
    fit = jl.fit_joint(jl.two_ladders(rows, "K_max", 0.05))
    assert 0.01 < fit["sigma_rel"] < 0.06  # the pooled residual measures the 3% noise
    for s, k0 in zip((1, 2, 3), k0s):
        f = fit["seeds"][s]
        assert f["u"] > 0
        assert abs(f["K0"] - k0) < 3 * f["u"], (s, f["K0"], f["u"])
        assert abs(f["K0"] - k0) < 0.08 * k0


def test_rows_of_another_damping_or_time_step_stay_out_of_the_ladders():
    rows = rows_for([10.0])
    rows[(1, "a0_z0.6_v0.05")] = dict(rows[(1, "a0_z0.3_v0.05")],
                                      overrides="dt_safety=0.8 wall_velocity=0.05 numerics.damping=0 "
                                                "numerics.contact_damping=0.6", K_max="99")
    rows[(1, "dt0.5")] = dict(rows[(1, "dt0.8")], overrides="dt_safety=0.5 wall_velocity=0.05",
                              dt_safety="0.5", K_max="99")
    rows[(1, "v0.1")] = dict(rows[(1, "dt0.8")], overrides="dt_safety=0.8 wall_velocity=0.1",
                             wall_velocity="0.1", K_max="99")  # above vmax
    vl, kl, vd, kd = jl.two_ladders(rows, "K_max", 0.05)[1]
    assert len(vl) == len(LOCAL_V) and len(vd) == len(DASHPOT_V)
    assert max(kl.max(), kd.max()) < 99


def test_the_tables_give_the_presets_errors_and_refuse_contacts_above_the_start():
    rows = rows_for([10.0, 6.0])
    md, csv_rows = jl.body_tables("synthetic", os.path.join(jl.REPO, "x.csv"), rows, 0.05)
    ref = [r for r in csv_rows if r["metric"] == "K_max" and r["seed"] == 1][0]
    # the reference row (0.0125 m/s, local) lies a_rel v^p above K0, the accurate one b_rel v^q
    assert abs(ref["err_reference_pct"] - 800 * 0.0125 ** 0.79) < 1e-6
    assert abs(ref["err_accurate_pct"] - 1.25) < 1e-6
    assert abs(ref["err_default_pct"] - 800 * 0.05 ** 0.79) < 1e-6
    text = "\n".join(md)
    d = "%+.0f" % (800 * 0.05 ** 0.79)
    assert "| dt0.8 | default | 0.05 |" in text and "%s / %s" % (d, d) in text
    # contacts whose limit lies above the contacts at the start: not determined
    for r in rows.values():
        r["contacts_start"] = "3000"
    _, csv_rows = jl.body_tables("synthetic", os.path.join(jl.REPO, "x.csv"), rows, 0.05)
    c = [r for r in csv_rows if r["metric"] == "contacts_end" and r["seed"] == 1][0]
    assert c["limit_determined"] == "no" and math.isnan(c["K0"])
