# scene.py: the seed scene's settled demd packing rebuilt in YADE 2023.02a, shared by
# bench/yade/push_throughput.py and bench/yade/k_curve.py (benchmarks only; the tests never use
# YADE). Run inside YADE (yade -x), where O, utils and the engine classes are globals; the
# scripts import it after putting their own folder on sys.path and pass those globals in.
#
# PACKING.csv: lines "x,y,r,kind" [m] of a settled demd packing with its boundary grains (the
# cache written by build/bench/dem_bench_throughput scene): kind 0 a free grain, 1 a grain of
# the fixed bottom row, 2 a grain fixed to the moving wall. d50 = 5 mm, body 0.4 m long.
# Material as demd's defaults (paper eqs. 1-7): contact modulus E_c = 0.3 GPa, K_s/K_n = 0.3,
# friction 18 deg, rolling stiffness beta = 0.7, rolling limit eta = 0.4, density 2600 kg/m^3,
# Cundall damping 0.08; free grains blocked out of the plane (no z motion, spin about z only).
# YADE's CohFrictMat law caps the rolling moment with eta x min(R_A, R_B) x F_n (demd's
# numerics.rolling_limit_radius "min"; the paper's eq. 6 has the mean radius).
from math import radians


def build(g, packing, damping=0.08):
    """Adds the grains and the boxes to g["O"]; returns (rows, wall_grains, wall): the packing's
    rows (x, y, r, kind), the ids of the grains fixed to the wall and the wall box's id (the
    bodies that move with the wall)."""
    O, utils = g["O"], g["utils"]
    rows = [tuple(map(float, l.split(","))) for l in open(packing) if l.strip()]
    def material(friction_deg):
        return O.materials.append(g["CohFrictMat"](
            young=0.3e9, poisson=0.3, frictionAngle=radians(friction_deg), density=2600,
            momentRotationLaw=True, alphaKr=0.7, etaRoll=0.4, isCohesive=False))
    mat, smooth = material(18), material(0)
    # YADE computes contacts between two fixed bodies too (and adds their forces to the wall's):
    # with one mask for everything, the moving wall box presses into the fixed bottom row, and
    # K climbs by about 60 per 0.001 of u/h. The masks let the free grains (7) touch every
    # boundary body and keep the bottom's (1), the wall's (2) and the far end's (4) apart, as
    # demd's boundary grains never interact.
    FREE, BOTTOM, WALL, FAR = 7, 1, 2, 4
    wall_grains = []
    for (x, y, r, kind) in rows:
        mask = FREE if kind == 0 else BOTTOM if kind == 1 else WALL
        b = O.bodies.append(utils.sphere((x, y, 0), r, material=mat, fixed=kind != 0, mask=mask))
        if kind == 0:
            O.bodies[b].state.blockedDOFs = 'zXY'
        elif kind == 2:
            wall_grains.append(b)
    # boundary: the bottom and the two vertical walls as boxes (YADE's box walls), thick, wide out
    # of the plane; the bottom and the wall with the paper's friction, the far end smooth (demd's
    # far plane stands for the rest of an infinite backfill)
    t = 0.05
    O.bodies.append(utils.box((0.2, -t, 0), (0.3, t, 0.05), fixed=True, material=mat, mask=BOTTOM))
    wall = O.bodies.append(utils.box((-t, 0.15, 0), (t, 0.25, 0.05), fixed=True, material=mat,
                                     mask=WALL))
    O.bodies.append(utils.box((0.4 + t, 0.15, 0), (t, 0.25, 0.05), fixed=True, material=smooth,
                              mask=FAR))
    O.engines = [
        g["ForceResetter"](),
        g["InsertionSortCollider"]([g["Bo1_Sphere_Aabb"](), g["Bo1_Box_Aabb"]()]),
        g["InteractionLoop"](
            [g["Ig2_Sphere_Sphere_ScGeom6D"](), g["Ig2_Box_Sphere_ScGeom6D"]()],
            [g["Ip2_CohFrictMat_CohFrictMat_CohFrictPhys"]()],
            [g["Law2_ScGeom6D_CohFrictPhys_CohesionMoment"](useIncrementalForm=True,
                                                           always_use_moment_law=True)],
        ),
        g["NewtonIntegrator"](damping=damping, gravity=(0, -9.81, 0)),
    ]
    return rows, wall_grains, wall
