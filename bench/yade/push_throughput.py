# push_throughput.py: the seed scene's push phase in YADE 2023.02a, for the throughput
# comparison of bench/yade/compare.sh (never used by the tests).
#   yade -j THREADS -n -x push_throughput.py PACKING.csv STEPS
# The scene (packing, material, boundary) is bench/yade/scene.py; dt = 0.5 x the P-wave estimate.
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import scene  # noqa: E402

packing, steps = sys.argv[1], int(sys.argv[2])
rows, wall_grains, wall = scene.build(globals(), packing)
O.dt = 0.5 * PWaveTimeStep()
O.run(2000, True)  # form the contacts with the paper's law
for b in [wall] + wall_grains:
    O.bodies[b].state.vel = (0.05, 0, 0)
t0 = time.time()
O.run(steps, True)
el = time.time() - t0
# particle-steps counted over all spheres, as demd's benchmark counts them
print("YADE_RESULT grains=%d steps=%d seconds=%.3f particle_steps_per_s=%.4g dt=%.4g contacts=%d"
      % (len(rows), steps, el, len(rows) * steps / el, O.dt, O.interactions.countReal()))
sys.stdout.flush()
