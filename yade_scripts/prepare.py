# bimix protocol driver for YADE (tested with 2023.02a, Debian).
#
#   yade -n -x yade_scripts/prepare.py EXPORT_DIR OUT_DIR [--steps N]
#
# With --steps N it only runs N deposition steps and writes particles.csv plus bodies.csv (id, radius,
# mass, inertia, x, y, z, vx, vy, vz) and stiffness.json (the contact stiffnesses YADE will use):
# with N = 0 that is what YADE read back, for the exporter tests.
#
# Reads a folder written by `bimix export --to yade` (export.json, particles.csv), runs the paper's
# preparation stage exactly as bimix does (frictionless deposition under gravity with local damping,
# servo compression of the top wall to the target stress, equilibrium by the same criterion), and
# writes OUT_DIR/particles.csv, contacts.csv (bimix's result schema) and run.json. `bimix measure
# --from OUT_DIR` then computes porosity and coordination with bimix's own code.
#
# The model (materials, stiffness mapping, 2D disks, damping) is built by bimix_scene.py, shared with
# race.py; the servo (bimix_scene.servo) is a PyRunner every step (PFC rule, as bimix).
import csv
import json
import math
import os
import sys
import time

from yade import utils

args = [a for a in sys.argv[1:] if not a.endswith('.py')]
PROBE_STEPS = None
if '--steps' in args:
    k = args.index('--steps')
    PROBE_STEPS = int(args[k + 1])
    del args[k:k + 2]
if len(args) < 2:
    sys.stderr.write("usage: yade -n -x prepare.py EXPORT_DIR OUT_DIR [--steps N]\n")
    sys.exit(2)
EXPORT, OUT = args[0], args[1]
sys.path.insert(0, os.path.dirname(os.path.abspath([a for a in sys.argv if a.endswith('.py')][0])))
import bimix_scene
sc = bimix_scene.load(EXPORT, OUT)
spec, rows, N, dim, vert = sc.spec, sc.rows, sc.N, sc.dim, sc.vert
mS, mL, mW, kn, ks = sc.mS, sc.mL, sc.mW, sc.kn, sc.ks
wall_ids, top, mass, gvec = sc.wall_ids, sc.top, sc.mass, sc.gvec
newton = [e for e in O.engines if isinstance(e, NewtonIntegrator)][0]


def unbalanced_ratio():
    """bimix's criterion: mean |resultant incl. gravity| over particles / mean |contact force|."""
    ub = 0.0
    g = newton.gravity  # the stage's gravity (scaled during the deposition)
    for k in range(N):
        ub += (O.forces.f(k) + mass[k] * g).norm()
    cf, nc = 0.0, 0
    for it in O.interactions:
        if not it.isReal:
            continue
        f = (it.phys.normalForce + it.phys.shearForce).norm()
        if f > 0:
            cf += f
            nc += 1
    if nc == 0:
        return float('inf')
    return (ub / N) / (cf / nc)


def floating_fraction():
    """Fraction of particles touching nothing (still falling)."""
    touching = set()
    for it in O.interactions:
        if it.isReal and (it.phys.normalForce + it.phys.shearForce).norm() > 0:
            touching.add(it.id1)
            touching.add(it.id2)
    return sum(1 for k in range(N) if k not in touching) / float(N)


def top_stress():
    return bimix_scene.top_stress(sc)


if PROBE_STEPS is not None:
    if PROBE_STEPS > 0:
        O.run(PROBE_STEPS, True)
    with open(os.path.join(OUT, 'bodies.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['id', 'radius', 'mass', 'inertia', 'x', 'y', 'z', 'vx', 'vy', 'vz'])
        for k in range(N):
            b = O.bodies[k]
            w.writerow([k, repr(b.shape.radius), repr(b.state.mass), repr(b.state.inertia[0])]
                       + [repr(v) for v in b.state.pos] + [repr(v) for v in b.state.vel])
    st = {'pair_kn': kn(mS, mL), 'pair_ks': ks(mS, mS), 'wall_kn': kn(mW, mS), 'wall_ks': ks(mW, mL),
          'dt': O.dt, 'damping': O.engines[-1].damping, 'gravity': list(O.engines[-1].gravity),
          'walls': [[list(O.bodies[i].state.pos), O.bodies[i].shape.axis, O.bodies[i].shape.sense] for i in wall_ids],
          'steps': O.iter}
    json.dump(st, open(os.path.join(OUT, 'stiffness.json'), 'w'), indent=1)
    print("yade probe: %d bodies, %d steps" % (N, O.iter))
    sys.exit(0)

log = open(os.path.join(OUT, 'yade.log'), 'w')
t0 = time.time()
interval = int(spec['check_interval'])

# The stage checks run inside the simulation loop (a PyRunner every `interval` steps) and pause
# it when done: O.run(n, True) from Python polls with a sleep, which would cost ~40 ms per call.
# With a settle factor (bimix's deposit.settle_gravity_factor, resolved by the exporter; 0 = off)
# the deposition has three phases as in bimix: 'fall' until the kinetic energy is below a tenth of
# its peak, 'settle' at the settle factor to the deposit criteria, then 'deposit' (the same
# criteria at the fall's factor).
SETTLE = spec.get('deposit_settle_gravity_factor', 0.0)
LANDED = spec.get('deposit_landed_energy_fraction', 0.1)
state = {'stage': 'fall' if SETTLE > 0 else 'deposit', 'start': 0, 'failed': None, 'peak': 0.0}


def deposit_settled(r):
    return r < spec['deposit_unbalanced_tolerance'] and floating_fraction() <= spec['deposit_max_floating_fraction']


def check():
    steps = O.iter - state['start']
    r = unbalanced_ratio()
    if state['stage'] == 'fall':
        e = utils.kineticEnergy()
        state['peak'] = max(state['peak'], e)
        if e < LANDED * state['peak']:
            log.write("fall ends at %d (kinetic energy %.3e J, peak %.3e J)\n" % (steps, e, state['peak'])); log.flush()
            state['stage'] = 'settle'
            newton.gravity = sc.gvec * SETTLE
        elif steps >= spec['deposit_max_steps']:
            state['failed'] = "deposit (fall) did not land within %d steps" % steps
            O.pause()
    elif state['stage'] == 'settle':
        if deposit_settled(r):
            log.write("settle ends at %d\n" % steps); log.flush()
            state['stage'] = 'deposit'
            newton.gravity = sc.gvec * spec.get('deposit_gravity_factor', 1.0)
    elif state['stage'] == 'deposit':
        if steps % (100 * interval) == 0:
            log.write("deposit %d ratio %.3e\n" % (steps, r)); log.flush()
        if deposit_settled(r):
            O.pause()
        elif steps >= spec['deposit_max_steps']:
            state['failed'] = "deposit did not converge within %d steps (ratio %.3e)" % (steps, r)
            O.pause()
    else:
        s = top_stress()
        if steps % (100 * interval) == 0:
            log.write("compress %d stress %.1f ratio %.3e\n" % (steps, s, r)); log.flush()
        if abs(s - spec['target_stress']) / spec['target_stress'] < spec['compress_stress_tolerance'] and r < spec['compress_unbalanced_tolerance']:
            O.pause()
        elif steps >= spec['compress_max_steps']:
            state['failed'] = "compress did not converge within %d steps (stress %.1f, ratio %.3e)" % (steps, s, r)
            O.pause()


O.engines = O.engines + [PyRunner(command='check()', iterPeriod=interval, initRun=False)]

# Stage 1: deposition (skipped for a prepared assembly, `bimix export --from DIR`: released, a
# compressed packing would spring apart; it goes straight to the servo with the lid where it was).
# The deposition runs under deposit_gravity_factor x gravity (the same rigid-grain fall on a
# shorter time scale, bimix's deposit.gravity_factor); gravity is restored for the compression.
prepared = spec.get('prepared', False)
if not prepared:
    newton.gravity = sc.gvec * spec.get('deposit_gravity_factor', 1.0)
    O.run(); O.wait()
    newton.gravity = sc.gvec
    if state['failed']:
        sys.stderr.write(state['failed'] + "\n"); sys.exit(3)
steps_dep = O.iter

# Stage 2: lid to just above the pile, then the servo (PFC rule, as bimix's engine).
tp = O.bodies[top].state.pos
if prepared:
    tp[vert] = spec['walls'][spec['top_wall']]['position']
else:
    pile = max(O.bodies[k].state.pos[vert] + O.bodies[k].shape.radius for k in range(N))
    tp[vert] = pile + spec['lid_gap']
O.bodies[top].state.pos = tp

# PFC's density scaling in the compression (bimix's compress.density_scale; 1 = off): inertial
# masses and inertias x the scale, weights unchanged (gravity / the scale; the equilibrium ratio's
# weights use the scaled masses), timestep compress_dt = dt x sqrt(scale).
DENSITY = spec.get('compress_density_scale', 1.0)
if DENSITY != 1.0:
    for k in range(N):
        st = O.bodies[k].state
        st.mass = st.mass * DENSITY
        st.inertia = st.inertia * DENSITY
        mass[k] = mass[k] * DENSITY
    newton.gravity = sc.gvec / DENSITY
    O.dt = spec['compress_dt']


# The servo reads this step's wall force: it runs after the interaction loop, before Newton moves
# the wall (bimix: wall motion after the law of motion, from the same step's force).
O.engines = O.engines[:3] + [PyRunner(command='bimix_scene.servo(sc)', iterPeriod=1)] + O.engines[3:]
state['stage'], state['start'] = 'compress', O.iter
O.run(); O.wait()
if state['failed']:
    sys.stderr.write(state['failed'] + "\n"); sys.exit(3)
steps_cmp = O.iter - steps_dep
wall_seconds = time.time() - t0

# Results in bimix's schema.
with open(os.path.join(OUT, 'particles.csv.tmp'), 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(['id', 'kind', 'radius', 'x', 'y'] + (['z'] if dim == 3 else []))
    for k in range(N):
        p = O.bodies[k].state.pos
        w.writerow([k, rows[k]['kind'], repr(O.bodies[k].shape.radius), repr(p[0]), repr(p[1])] + ([repr(p[2])] if dim == 3 else []))
os.replace(os.path.join(OUT, 'particles.csv.tmp'), os.path.join(OUT, 'particles.csv'))
with open(os.path.join(OUT, 'contacts.csv.tmp'), 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(['i', 'j', 'kind', 'overlap', 'fn', 'ft'])
    for it in O.interactions:
        if not it.isReal or it.geom.penetrationDepth <= 0:
            continue
        a, b = it.id1, it.id2
        fn = it.phys.normalForce.norm()
        ft = it.phys.shearForce.norm()
        if a >= N or b >= N:
            pid, wid = (b, a) if a >= N else (a, b)
            w.writerow([pid, wall_ids.index(wid), 'PW', repr(it.geom.penetrationDepth), repr(fn), repr(ft)])
        else:
            i, j = min(a, b), max(a, b)
            ki, kj = rows[i]['kind'], rows[j]['kind']
            kind = 'LL' if ki == kj == 'large' else ('SS' if ki == kj == 'small' else 'LS')
            w.writerow([i, j, kind, repr(it.geom.penetrationDepth), repr(fn), repr(ft)])
os.replace(os.path.join(OUT, 'contacts.csv.tmp'), os.path.join(OUT, 'contacts.csv'))
run = {
    'code': 'yade',
    'version': str(yade.config.version),
    'command': 'yade -n -x yade_scripts/prepare.py %s %s' % (EXPORT, OUT),
    'steps_deposit': steps_dep,
    'steps_compress': steps_cmp,
    'dt_s': O.dt,
    'stress_top_pa': top_stress(),
    'sample_height_m': O.bodies[top].state.pos[vert],
    'unbalanced_ratio': unbalanced_ratio(),
    'wall_seconds': wall_seconds,
    'threads': int(os.environ.get('OMP_NUM_THREADS', '1')),
}
with open(os.path.join(OUT, 'run.json.tmp'), 'w') as f:
    json.dump(run, f, indent=1)
os.replace(os.path.join(OUT, 'run.json.tmp'), os.path.join(OUT, 'run.json'))
log.close()
print("yade: %d + %d steps in %.1f s, stress %.1f Pa" % (steps_dep, steps_cmp, wall_seconds, run['stress_top_pa']))
sys.exit(0)
