# push_throughput.py: the seed scene's push phase in YADE 2023.02a, for the throughput
# comparison of bench/yade/compare.sh (never used by the tests).
#   yade -j THREADS -n -x push_throughput.py PACKING.csv STEPS
# PACKING.csv: lines "x,y,r,kind" of a settled demd packing with its boundary grains (the cache
# written by dem_bench_throughput), d50 = 5 mm body 0.4 m long. Same material as demd's defaults: contact
# modulus 0.3 GPa, ks/kn 0.3, friction 18 deg, rolling stiffness 0.7, rolling limit 0.4, density
# 2600, Cundall damping 0.08, dt = 0.5 x the P-wave estimate, grains blocked out of the plane.
import sys
import time
from math import radians

packing, steps = sys.argv[1], int(sys.argv[2])
rows = [tuple(map(float, l.split(","))) for l in open(packing) if l.strip()]
# kind: 0 free grain, 1 fixed bottom grain, 2 grain fixed to the moving wall (as in demd)
mat = O.materials.append(CohFrictMat(young=0.3e9, poisson=0.3, frictionAngle=radians(18),
                                     density=2600, momentRotationLaw=True, alphaKr=0.7,
                                     etaRoll=0.4, isCohesive=False))
wallmat = O.materials.append(CohFrictMat(young=0.3e9, poisson=0.3, frictionAngle=radians(18),
                                         density=2600, momentRotationLaw=True, alphaKr=0.7,
                                         etaRoll=0.4, isCohesive=False))
d50 = 0.005
wall_grains = []
for (x, y, r, kind) in rows:
    b = O.bodies.append(utils.sphere((x, y, 0), r, material=mat, fixed=kind != 0))
    if kind == 0:
        O.bodies[b].state.blockedDOFs = 'zXY'
    elif kind == 2:
        wall_grains.append(b)
# boundary: bottom and the two vertical walls as boxes (YADE's box walls), thick, out of plane wide
t = 0.05
bottom = O.bodies.append(utils.box((0.2, -t, 0), (0.3, t, 0.05), fixed=True, material=wallmat))
wall = O.bodies.append(utils.box((-t + 0.0, 0.15, 0), (t, 0.25, 0.05), fixed=True, material=wallmat))
far = O.bodies.append(utils.box((0.4 + t, 0.15, 0), (t, 0.25, 0.05), fixed=True, material=wallmat))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)],
    ),
    NewtonIntegrator(damping=0.08, gravity=(0, -9.81, 0)),
]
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
