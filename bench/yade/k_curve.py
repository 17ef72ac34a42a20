# k_curve.py: the seed scene's push in YADE 2023.02a, recording the paper's normalised wall force
# K = 2 E_h / (gamma h^2 d50) against u/h, for bench/yade/k_compare.sh (never used by the tests).
#   yade -j THREADS -n -x k_curve.py PACKING.csv U_OVER_H_END WALL_VELOCITY OUT.csv [RAMP]
# The scene is bench/yade/scene.py; dt = 0.5 x the P-wave estimate (YADE's PWaveTimeStep), 2000
# steps with the paper's law before the wall moves (as push_throughput.py); the wall's velocity
# ramped as demd's runner does (v / v_wall = sqrt(u / u_ramp), at least 0.05, up to u/h = RAMP,
# default 0.002, demd's params.wall_ramp; 0 = a sudden start). A sample every 1e-4
# of u/h: E_h = -(x force on the wall box and the grains fixed to it) [N], E_v their y force,
# the contacts between two spheres with at least one of them free (demd's count), kinetic
# energy [J] and YADE's unbalanced-force ratio.
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import scene  # noqa: E402

packing, u_end, v, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
u_ramp = float(sys.argv[5]) if len(sys.argv) > 5 else 0.002
h, d50, gamma = 0.2, 0.005, 16750.0  # wall height [m], mean diameter [m], unit weight [N/m^3]
rows, wall_grains, wall = scene.build(globals(), packing)
moving = [wall] + wall_grains
free = set(i for i, r in enumerate(rows) if r[3] == 0)
O.dt = 0.5 * PWaveTimeStep()
O.run(2000, True)
x0 = O.bodies[wall].state.pos[0]


def set_wall_velocity():
    u = (O.bodies[wall].state.pos[0] - x0) / h
    f = 1.0 if u_ramp <= 0 or u >= u_ramp else max(0.05, (u / u_ramp) ** 0.5)
    for b in moving:
        O.bodies[b].state.vel = (v * f, 0, 0)
    if f == 1.0:
        ramp.dead = True


ramp = PyRunner(iterPeriod=1, command="set_wall_velocity()")
O.engines = O.engines + [ramp]
set_wall_velocity()
every = max(1, int(round(1e-4 * h / (v * O.dt))))
t0 = time.time()
with open(out, "w") as f:
    f.write("u_over_h,K,K_vertical,contacts,kinetic_energy_J,unbalanced,time_s,wall_s\n")
    while True:
        u = (O.bodies[wall].state.pos[0] - x0) / h
        fx = sum(O.forces.f(b)[0] for b in moving)
        fy = sum(O.forces.f(b)[1] for b in moving)
        nc = 0
        for i in O.interactions:
            if i.isReal and (i.id1 in free or i.id2 in free) and i.id1 < len(rows) and i.id2 < len(rows) \
                    and i.phys.normalForce.norm() > 0:
                nc += 1
        k = 2 * (-fx) / (gamma * h * h * d50)
        kv = 2 * fy / (gamma * h * h * d50)
        f.write("%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,%.3f\n"
                % (u, k, kv, nc, kineticEnergy(), unbalancedForce(), O.time, time.time() - t0))
        f.flush()
        if u >= u_end - 1e-12:
            break
        O.run(every, True)
print("YADE_KCURVE steps=%d dt=%.4g seconds=%.1f" % (O.iter, O.dt, time.time() - t0))
