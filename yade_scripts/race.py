# bimix benchmark driver for YADE (tested with 2023.02a, Debian): `bimix bench --vs yade`.
#
#   yade -n -jT -x yade_scripts/race.py EXPORT_DIR OUT_DIR STEPS
#
# Builds the exported (settled) scene with bimix_scene.py, the model prepare.py uses, keeps every
# wall where it is (no servo: it is a Python call per step in YADE and not part of the race), runs
# 10 warm-up steps, then times STEPS steps of O.run and writes OUT_DIR/race.json: {code, version,
# threads, particles, steps, wall_seconds, max_displacement_m}. The largest displacement over the
# timed steps shows that the packing stayed settled, as it does in bimix and LIGGGHTS.
import json
import os
import sys
import time

args = [a for a in sys.argv[1:] if not a.endswith('.py')]
if len(args) != 3:
    sys.stderr.write("usage: yade -n -jT -x race.py EXPORT_DIR OUT_DIR STEPS\n")
    sys.exit(2)
EXPORT, OUT, STEPS = args[0], args[1], int(args[2])
sys.path.insert(0, os.path.dirname(os.path.abspath([a for a in sys.argv if a.endswith('.py')][0])))
import bimix_scene
sc = bimix_scene.load(EXPORT, OUT)

O.run(10, True)
start = [O.bodies[k].state.pos for k in range(sc.N)]
t0 = time.time()
O.run(STEPS, True)
secs = time.time() - t0
dmax = max((O.bodies[k].state.pos - start[k]).norm() for k in range(sc.N))
run = {
    'code': 'yade',
    'version': str(yade.config.version),
    'threads': O.numThreads,
    'particles': sc.N,
    'steps': STEPS,
    'wall_seconds': secs,
    'max_displacement_m': dmax,
}
with open(os.path.join(OUT, 'race.json.tmp'), 'w') as f:
    json.dump(run, f, indent=1)
os.replace(os.path.join(OUT, 'race.json.tmp'), os.path.join(OUT, 'race.json'))
print("yade race: %d bodies, %d steps in %.2f s on %d threads" % (sc.N, STEPS, secs, O.numThreads))
sys.exit(0)
