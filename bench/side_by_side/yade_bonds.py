# YADE half of bench/side_by_side.py.  Run as:
#   yade -n -x -j THREADS yade_bonds.py ASSEMBLY.npz OUT.json [--seconds S] [--repeat R] [--collider]
# ASSEMBLY.npz holds x, y, r (particle centres and radii, m) and pairs (k, 2) exported from
# a pm2d assembly (pm2d generate). The script builds one sphere per particle at (x, y, 0),
# planar (blockedDOFs 'zXY'), CohFrictMat with the moment law, and one cohesive interaction
# per pm2d contact, created explicitly with utils.createInteraction (the pairs need not
# touch: 1/4 of pm2d's Laguerre neighbours have a gap). setCohesionNow bonds them and
# unp = penetrationDepth makes the current configuration the equilibrium of every bond
# (shear and moments start from zero in ScGeom6D anyway). It then warms up, times a batch of steps
# sized to last about S seconds and writes bond updates/s to OUT.json.
import json
import sys
import time

import numpy as np
from yade import O, utils
from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D,
                          Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                          Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator)

args = sys.argv[1:]
npz, out_json = args[0], args[1]
seconds = float(args[args.index("--seconds") + 1]) if "--seconds" in args else 12.0
repeat = int(args[args.index("--repeat") + 1]) if "--repeat" in args else 1
collider = "--collider" in args

t_setup = time.perf_counter()
A = np.load(npz)
x, y, r, pairs = A["x"], A["y"], A["r"], A["pairs"]

mat = O.materials.append(CohFrictMat(
    young=1e9, poisson=0.3, density=2000.0, frictionAngle=0.6,
    isCohesive=True, normalCohesion=1e9, shearCohesion=1e9,  # strong: no bond breaks while timed
    momentRotationLaw=True, alphaKr=2.0, alphaKtw=2.0, fragile=True))

ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)
law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True)
engines = [ForceResetter()]
if collider:
    engines.append(InsertionSortCollider([Bo1_Sphere_Aabb()]))
engines += [InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [ip2], [law]),
            NewtonIntegrator(damping=0.2)]
O.engines = engines

ids = O.bodies.append([utils.sphere((float(xi), float(yi), 0.0), float(ri), material=mat)
                       for xi, yi, ri in zip(x, y, r)])
for b in O.bodies:
    b.state.blockedDOFs = "zXY"  # planar: no z translation, rotation about z only

for a, b in pairs:
    i = utils.createInteraction(int(a), int(b))
    # Bond equilibrium at the current gap or overlap: the law takes Fn = kn (un - unp), and
    # setCohesionNow leaves unp = 0, so without this every bond starts loaded by kn * gap
    # (1/4 of the pairs have a gap: they would break or shake the assembly).
    i.phys.unp = i.geom.penetrationDepth
O.dt = 0.5 * utils.PWaveTimeStep()

# A small random motion, so the bonds carry forces and moments while timed.
rng = np.random.default_rng(3)
vscale = 2e-4 * float(np.mean(r)) / O.dt / 1000.0
for b in O.bodies:
    vx, vy = rng.normal(0.0, vscale, 2)
    b.state.vel = (vx, vy, 0.0)
    b.state.angVel = (0.0, 0.0, rng.normal(0.0, vscale / b.shape.radius))
t_setup = time.perf_counter() - t_setup

O.run(1, True)  # bonds set, forces from the random motion only
fn_max_1 = max((i.phys.normalForce.norm() for i in O.interactions if i.isReal), default=0.0)
from yade.wrapper import CohFrictPhys  # noqa: E402
bonds = sum(1 for i in O.interactions if i.isReal and isinstance(i.phys, CohFrictPhys)
            and not i.phys.cohesionBroken)
real = sum(1 for i in O.interactions if i.isReal)

O.run(20, True)  # warm-up
t0 = time.perf_counter()
O.run(20, True)
probe = (time.perf_counter() - t0) / 20
steps = max(20, int(seconds / probe))
walls = []
for _ in range(repeat):
    t0 = time.perf_counter()
    O.run(steps, True)
    walls.append(time.perf_counter() - t0)
wall = min(walls)
bonds_end = sum(1 for i in O.interactions if i.isReal and isinstance(i.phys, CohFrictPhys)
                and not i.phys.cohesionBroken)
res = {"code": "yade", "threads": int(O.numThreads), "bodies": len(O.bodies),
       "pairs_requested": int(len(pairs)), "bonds": bonds, "bonds_end": bonds_end,
       "interactions_real": real, "collider": collider, "steps": steps, "seconds": wall,
       "setup_seconds": t_setup, "dt": O.dt, "max_normal_force_step1_N": fn_max_1,
       "max_normal_force_end_N": max((i.phys.normalForce.norm() for i in O.interactions if i.isReal),
                                     default=0.0),
       "bond_updates_per_s": bonds * steps / wall,
       "interaction_updates_per_s": real * steps / wall,
       "samples_bond_updates_per_s": [bonds * steps / w for w in walls]}
with open(out_json, "w") as f:
    json.dump(res, f, indent=1)
print(json.dumps(res))
