# bimix direct shear driver for YADE (tested with 2023.02a, Debian).
#
#   yade -n -x yade_scripts/shear.py EXPORT_DIR OUT_DIR
#
# Reads a folder written by `bimix export --to yade --from PREPARED --shear-case K` (the prepared
# assembly, the split box, Table 2's friction case, the shear's timestep: what `bimix shear` runs)
# and shears it as bimix does: the lower half moves along +x at the export's speed for its number
# of steps while the servo lid holds the vertical stress (bimix_scene.servo, as prepare.py). Writes
# OUT_DIR/shear_forces.txt (per row of steps_per_row steps: the mean x reaction of the lower half's
# walls on the grains, of the upper half's, the lid's stress), shear_heights.txt (the lid's height
# at each row's end), shear_start.txt (the same at step 0) and run.json: the files of LAMMPS' shear
# driver, which `bimix measure` reads back into bimix's shear schema (shear.csv, summary.json).
#
# The box (bimix's protocol/shear.rs): bottom, servo lid, the four half walls bounded at the split
# and two flanges at the split, one moving with the lower half. The bounded walls are thin fixed
# boxes (bimix_scene.bounded_wall), the moving ones kinematic (NewtonIntegrator moves them at their
# velocity). Friction from Table 2 through the scene's MatchMaker; walls frictionless. Local damping
# is NewtonIntegrator's, on forces and torques alike (bimix damps every degree of freedom).
import json
import os
import sys
import time

from yade import utils

args = [a for a in sys.argv[1:] if not a.endswith('.py')]
if len(args) < 2:
    sys.stderr.write("usage: yade -n -x shear.py EXPORT_DIR OUT_DIR\n")
    sys.exit(2)
EXPORT, OUT = args[0], args[1]
sys.path.insert(0, os.path.dirname(os.path.abspath([a for a in sys.argv if a.endswith('.py')][0])))
import bimix_scene
sc = bimix_scene.load(EXPORT, OUT)
spec, vert, top = sc.spec, sc.vert, sc.top
sh = spec.get('shear')
if not sh:
    sys.stderr.write("export.json: no shear section (export with bimix export --from DIR --shear-case K)\n")
    sys.exit(2)
import shutil
shutil.copy(os.path.join(EXPORT, 'export.json'), os.path.join(OUT, 'export.json'))

names = [w['name'] for w in spec['walls']]
lower = [sc.wall_ids[k] for k, n in enumerate(names) if n.endswith('_lower')]
upper = [sc.wall_ids[k] for k, n in enumerate(names) if n.endswith('_upper')]
if len(lower) != 3 or len(upper) != 3:
    sys.stderr.write("export.json: walls %s are not bimix's split box\n" % names)
    sys.exit(2)
EVERY, STEPS = int(sh['steps_per_row']), int(sh['steps'])


def top_stress():
    return bimix_scene.top_stress(sc)


def reactions():
    """x force of the lower half's walls on the grains and the upper half's reaction (bimix's
    tau and tau_upper times the area); O.forces.f is the force on each wall from the grains."""
    lo = -sum(O.forces.f(i)[0] for i in lower)
    up = sum(O.forces.f(i)[0] for i in upper)
    return lo, up


acc = {'l': 0.0, 'u': 0.0, 's': 0.0, 'n': 0}
forces = open(os.path.join(OUT, 'shear_forces.txt'), 'w')
heights = open(os.path.join(OUT, 'shear_heights.txt'), 'w')
forces.write("# step lower_x upper_x stress (means over the row's steps)\n")
heights.write("# step lid_height\n")


def row():
    """After this step's forces, before Newton moves anything: O.iter steps done so far (LAMMPS'
    step n and bimix's rows see the forces of the configuration after n moves)."""
    k = O.iter
    lo, up = reactions()
    s = top_stress()
    h = O.bodies[top].state.pos[vert]
    if k == 0:
        with open(os.path.join(OUT, 'shear_start.txt'), 'w') as f:
            f.write("0 %r %r %r %r\n" % (lo, up, s, h))
    else:
        acc['l'] += lo
        acc['u'] += up
        acc['s'] += s
        acc['n'] += 1
        if k % EVERY == 0 or k == STEPS:
            n = float(acc['n'])
            forces.write("%d %r %r %r\n" % (k, acc['l'] / n, acc['u'] / n, acc['s'] / n))
            heights.write("%d %r\n" % (k, h))
            acc.update(l=0.0, u=0.0, s=0.0, n=0)
    bimix_scene.servo(sc)


# After the interaction loop (this step's forces), before Newton moves the grains and the walls.
O.engines = O.engines[:3] + [PyRunner(command='row()', iterPeriod=1, initRun=True)] + O.engines[3:]
O.dt = spec['dt']
t0 = time.time()
O.run(STEPS + 1, True)
wall_seconds = time.time() - t0
forces.close()
heights.close()
run = {
    'code': 'yade',
    'version': str(yade.config.version),
    'command': 'yade -n -x yade_scripts/shear.py %s %s' % (EXPORT, OUT),
    'case': sh['case'],
    'steps_shear': STEPS,
    'steps_per_row': EVERY,
    'dt_s': O.dt,
    'wall_seconds': wall_seconds,
    'threads': int(os.environ.get('OMP_NUM_THREADS', '1')),
}
with open(os.path.join(OUT, 'run.json.tmp'), 'w') as f:
    json.dump(run, f, indent=1)
os.replace(os.path.join(OUT, 'run.json.tmp'), os.path.join(OUT, 'run.json'))
print("yade shear: %d steps in %.1f s, stress %.1f Pa" % (STEPS, wall_seconds, top_stress()))
sys.exit(0)
