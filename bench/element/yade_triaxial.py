# yade_triaxial.py: the drained triaxial shear of a compacted demd sample rebuilt in YADE
# 2023.02a (benchmark only; the tests never use YADE). Run by bench/element/yade_triaxial.sh:
#   yade -j 1 -n -x yade_triaxial.py GRAINS.csv SETUP.json OUT.csv
# GRAINS.csv: "x,y,z,r" [m], the spheres of demd's frame at axial strain 0 (after the
# compaction). SETUP.json: "walls_m" (the six wall positions [m]: left, right (x), bottom, top
# (y, axial), back, front (z)), "sigma_3" [Pa], "strain_rate" [1/s], "axial_strain_end" [-],
# "dt" [s], "density" [kg/m^3] (x demd's mass scaling), the material (E_c [Pa], ks_kn [-],
# friction_deg, beta [-], eta [-]), "damping" [-], "servo_max_speed" [m/s] (the lateral walls'
# cap) and "alpha_ktw" [-] (YADE's twisting stiffness over K_s R_a R_b; 0: none, as demd).
# The contact law: CohFrictMat with Law2_ScGeom6D_CohFrictPhys_CohesionMoment, not cohesive,
# as bench/yade/scene.py: K_n = 2 E_c R_a R_b / (R_a + R_b) (E_c R at a wall), K_s = 0.3 K_n,
# Coulomb friction mu, the rolling stiffness beta K_s R_a R_b capped at eta min(R_a, R_b) F_n
# (demd's numerics.rolling_limit_radius "min"), Cundall damping (paper eqs. 1-7). Walls: boxes,
# frictionless (the cell carries normal stress only, as demd's).
# The shear (YADE's TriaxialStressController, stressMask 5): the lateral walls x and z servo to
# sigma_3, the axial walls y move in at the rate goal2 of the current height, reset every 100
# steps to strain_rate h0 / h so that they keep demd's constant speed eps_dot h0 / 2.
# Prints and writes per sample: axial strain, volumetric strain (compression +), sigma_1,
# sigma_2, sigma_3 [Pa] (compression +), p, q [Pa], q/p.
import json
import sys
import time
from math import radians

grains_csv, setup_json, out_csv = sys.argv[1], sys.argv[2], sys.argv[3]
S = json.load(open(setup_json))
mat_p = S["material"]
rows = [tuple(map(float, l.split(","))) for l in open(grains_csv).read().split("\n")[1:] if l.strip()]


def cohfrict(friction_deg):
    return O.materials.append(CohFrictMat(
        young=mat_p["E_c"], poisson=mat_p["ks_kn"], frictionAngle=radians(friction_deg),
        density=S["density"], momentRotationLaw=True, alphaKr=mat_p["beta"],
        etaRoll=mat_p["eta"], isCohesive=False,
        # the twisting moment: YADE's default is an elastic spring 2 K_s R_a R_b without a cap
        # (alphaKtw 2, etaTwist -1); demd has none (numerics.twisting false): alphaKtw 0
        alphaKtw=S["alpha_ktw"]))


grain_mat, wall_mat = cohfrict(mat_p["friction_deg"]), cohfrict(0.0)
w = S["walls_m"]
lo, hi = [w[0], w[2], w[4]], [w[1], w[3], w[5]]
L = [hi[a] - lo[a] for a in range(3)]
c = [0.5 * (lo[a] + hi[a]) for a in range(3)]
t = 0.5 * max(L)  # half the thickness of a wall box
# the walls first, in TriaxialStressController's default ids 0-5 (left, right, bottom, top,
# back, front); each box's inner face on demd's wall plane, wide enough for the cell's motion
for a in range(3):
    for side in (0, 1):
        centre = list(c)
        centre[a] = (lo[a] - t) if side == 0 else (hi[a] + t)
        ext = [1.5 * max(L)] * 3
        ext[a] = t
        O.bodies.append(utils.box(tuple(centre), tuple(ext), fixed=True, material=wall_mat,
                                  wire=True))
for (x, y, z, r) in rows:
    O.bodies.append(utils.sphere((x, y, z), r, material=grain_mat))

triax = TriaxialStressController(
    thickness=2 * t, internalCompaction=False, stressMask=5,
    goal1=-S["sigma_3"], goal3=-S["sigma_3"], goal2=-S["strain_rate"],
    # strainDamping 0: the axial walls at their speed from the first step, as demd's
    max_vel=S["servo_max_speed"], strainDamping=0, stiffnessUpdateInterval=10,
    computeStressStrainInterval=10)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True,
                                                   always_use_moment_law=True)]),
    triax,
    NewtonIntegrator(damping=S["damping"], gravity=(0, 0, 0)),
    PyRunner(command="sample()", iterPeriod=100),
]
O.dt = S["dt"]


def extent():
    p = [O.bodies[k].state.pos for k in range(6)]
    return [p[1][0] - p[0][0] - 2 * t, p[3][1] - p[2][1] - 2 * t, p[5][2] - p[4][2] - 2 * t]


def wall_stress(a):
    # the mean normal stress of the two walls of axis a [Pa], compression +
    e = extent()
    area = e[(a + 1) % 3] * e[(a + 2) % 3]
    f = [abs(O.forces.f(2 * a)[a]), abs(O.forces.f(2 * a + 1)[a])]
    return 0.5 * (f[0] + f[1]) / area


e_start = extent()
h0, v0 = e_start[1], e_start[0] * e_start[1] * e_start[2]
out = open(out_csv, "w")
out.write("axial_strain,volumetric_strain,sigma_1,sigma_2,sigma_3,p,q,stress_ratio,iter\n")
t_wall = [time.time()]
done = [False]


def sample():
    e = extent()
    eps1 = (h0 - e[1]) / h0
    epsv = (v0 - e[0] * e[1] * e[2]) / v0
    s1, s3, s2 = wall_stress(1), wall_stress(0), wall_stress(2)
    p = (s1 + s2 + s3) / 3
    q = s1 - 0.5 * (s2 + s3)
    out.write("%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n" % (
        eps1, epsv, s1, s2, s3, p, q, q / p if p > 0 else 0, O.iter))
    # keep the axial walls' speed constant: goal2 is a rate of the current height
    triax.goal2 = -S["strain_rate"] * h0 / e[1]
    if O.iter % 20000 == 0:
        print("YADE_PROGRESS axial strain %.4f q/p %.3f after %.0f s" % (
            eps1, q / p if p > 0 else 0, time.time() - t_wall[0]))
        sys.stdout.flush()
    if eps1 >= S["axial_strain_end"]:
        done[0] = True
        O.pause()


O.run()
O.wait()
wall = time.time() - t_wall[0]
out.close()
print("YADE_DONE " + json.dumps({"wall_s": wall, "steps": O.iter, "grains": len(rows),
                                  "particle_steps_per_s": len(rows) * O.iter / wall,
                                  "reached_end": done[0]}))
sys.stdout.flush()
