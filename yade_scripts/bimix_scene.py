# The scene half of bimix's YADE drivers: reads a folder written by `bimix export --to yade`
# (export.json, particles.csv) into O.bodies and sets the engine list, and holds the servo lid.
# Shared by prepare.py (the preparation protocol), shear.py (the direct shear test) and race.py
# (the timed benchmark), so all run the same model.
#
# Mapping (README, "Cross-code"): 2D disks are spheres held in the plane (blockedDOFs 'zXY') with
# the disk mass and inertia set by hand; contact stiffnesses are the series values bimix uses, set
# through MatchMaker (particle pairs: val, particle-wall: matches); NewtonIntegrator(damping) is the
# same local non-viscous damping.
import csv
import json
import math
import os
import sys

from yade import *
from yade.minieigenHP import Vector3
from yade import utils


class Scene(object):
    pass


def bounded_wall(spec, w, material):
    """A bounded wall of the export (the shear box's half walls and flanges) as a thin fixed box
    whose face on the sample side is the wall's plane: a sphere meets its face or, past its end,
    its edge, at the nearest point (Ig2_Box_Sphere_ScGeom), as bimix's bounded walls. Thickness
    1e-9 B (LAMMPS' plates: lammps_inputs/shear.in); an unbounded extent (null) reaches well past
    the sample (B below, 4 sample heights above, B beyond the box across)."""
    b_w = spec['box_width']
    tp = 1e-9 * b_w
    vert = spec['dim'] - 1
    height = spec['shear']['height'] if spec.get('shear') else spec['walls'][spec['top_wall']]['position']
    lo, hi = [0.0] * 3, [0.0] * 3
    ax = w['axis']
    # The plate lies behind the plane, on the side away from the sample.
    lo[ax], hi[ax] = (w['position'] - tp, w['position']) if w['sign'] > 0 else (w['position'], w['position'] + tp)
    for k in range(3):
        if k == ax:
            continue
        if k >= spec['dim']:
            lo[k], hi[k] = -b_w, b_w  # across the plane of a 2D scene
            continue
        bk = w['bounds'][k]
        far = (-b_w, 4.0 * height) if k == vert else (-b_w, 2.0 * b_w)
        lo[k] = far[0] if bk[0] is None else bk[0]
        hi[k] = far[1] if bk[1] is None else bk[1]
        if hi[k] - lo[k] < tp:
            # A degenerate extent (a wall reduced to a line): the plate's own thickness.
            lo[k], hi[k] = lo[k] - 0.5 * tp, hi[k] + 0.5 * tp
    centre = Vector3(*[0.5 * (a + b) for a, b in zip(lo, hi)])
    half = Vector3(*[0.5 * (b - a) for a, b in zip(lo, hi)])
    return utils.box(centre, half, fixed=True, material=material)


def load(export, out):
    """Build the exported scene in O; returns what the drivers need (spec, rows, N, walls...)."""
    spec = json.load(open(os.path.join(export, 'export.json')))
    if spec.get('format') != 'bimix-export-1':
        sys.stderr.write("export.json: unknown format %r\n" % spec.get('format'))
        sys.exit(2)
    os.makedirs(out, exist_ok=True)
    import shutil
    shutil.copy(os.path.join(export, 'scene.toml'), os.path.join(out, 'scene.toml'))
    dim = spec['dim']
    vert = dim - 1

    # Materials: small, large, wall. Friction angles from the per-type table (radians).
    mS = O.materials.append(FrictMat(young=1.0, poisson=1.0, frictionAngle=0.0, density=spec['density'], label='small'))
    mL = O.materials.append(FrictMat(young=1.0, poisson=1.0, frictionAngle=0.0, density=spec['density'], label='large'))
    mW = O.materials.append(FrictMat(young=1.0, poisson=1.0, frictionAngle=0.0, density=0.0, label='wall'))
    fa = lambda mu: math.atan(mu)
    frict = MatchMaker(algo='val', val=fa(spec['friction_ss']),
                       matches=((mS, mS, fa(spec['friction_ss'])), (mS, mL, fa(spec['friction_ls'])),
                                (mL, mL, fa(spec['friction_ll'])), (mW, mS, fa(spec['friction_wall'])),
                                (mW, mL, fa(spec['friction_wall']))))
    kn = MatchMaker(algo='val', val=spec['pair_kn'], matches=((mW, mS, spec['wall_kn']), (mW, mL, spec['wall_kn'])))
    ks = MatchMaker(algo='val', val=spec['pair_ks'], matches=((mW, mS, spec['wall_ks']), (mW, mL, spec['wall_ks'])))

    rows = list(csv.DictReader(open(os.path.join(export, 'particles.csv'))))
    rho = spec['density']
    for k, r in enumerate(rows):
        if int(r['id']) != k:
            sys.stderr.write("particles.csv: ids must be 0..N-1 in order (row %d has %s)\n" % (k, r['id']))
            sys.exit(2)
        rad = float(r['radius'])
        pos = (float(r['x']), float(r['y']), float(r['z']) if dim == 3 else 0.0)
        b = utils.sphere(pos, rad, material=(mL if r['kind'] == 'large' else mS))
        if dim == 2:
            b.state.blockedDOFs = 'zXY'
        if spec['mass'] == 'disk':
            m = rho * math.pi * rad ** 2
            i = 0.5 * m * rad ** 2
        else:
            m = rho * 4.0 / 3.0 * math.pi * rad ** 3
            i = 0.4 * m * rad ** 2
        b.state.mass = m
        b.state.inertia = Vector3(i, i, i)
        O.bodies.append(b)
    n = len(rows)
    wall_ids = []
    bounded = any(w.get('bounds') for w in spec['walls'])
    for w in spec['walls']:
        if w.get('bounds'):
            b = bounded_wall(spec, w, mW)
        else:
            p = [0.0, 0.0, 0.0]
            p[w['axis']] = w['position']
            b = utils.wall(Vector3(*p), axis=w['axis'], sense=int(w['sign']), material=mW)
        if w.get('velocity_x'):
            # A kinematic body: NewtonIntegrator moves it at its velocity (the shear box's lower half).
            b.state.vel = Vector3(w['velocity_x'], 0.0, 0.0)
        wall_ids.append(O.bodies.append(b))

    grav = [0.0, 0.0, 0.0]
    grav[vert] = -spec['gravity']
    bounds = [Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()] + ([Bo1_Box_Aabb()] if bounded else [])
    geoms = [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()] + ([Ig2_Box_Sphere_ScGeom()] if bounded else [])
    O.engines = [
        ForceResetter(),
        InsertionSortCollider(bounds, verletDist=spec['skin']),
        InteractionLoop(geoms,
                        [Ip2_FrictMat_FrictMat_FrictPhys(kn=kn, ks=ks, frictAngle=frict)],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=spec['local_damping'], gravity=Vector3(*grav)),
    ]
    O.dt = spec['dt']

    sc = Scene()
    sc.spec, sc.rows, sc.N, sc.dim, sc.vert = spec, rows, n, dim, vert
    sc.mS, sc.mL, sc.mW, sc.kn, sc.ks = mS, mL, mW, kn, ks
    sc.wall_ids, sc.top = wall_ids, wall_ids[spec['top_wall']]
    sc.mass = [O.bodies[k].state.mass for k in range(n)]
    sc.gvec = Vector3(*grav)
    return sc


def top_stress(sc):
    """The vertical stress on the lid: the particles push it up (+vertical), force / area."""
    return O.forces.f(sc.top)[sc.vert] / sc.spec['top_area']


def servo(sc):
    """PFC's servo rule, as bimix's engine: the lid's speed into the sample v = gain A / (sum kn dt)
    (sigma0 - sigma), at most vmax, vmax with no contact. Runs after the interaction loop (this
    step's wall force), before Newton moves the lid."""
    spec, top = sc.spec, sc.top
    ksum = 0.0
    for it in O.interactions.withBody(top):
        if it.isReal and it.geom.penetrationDepth > 0:
            ksum += it.phys.kn
    stress = top_stress(sc)
    vmax = spec['max_wall_speed']
    if ksum > 0:
        v = spec['servo_gain'] * spec['top_area'] / (ksum * O.dt) * (spec['target_stress'] - stress)
    else:
        v = vmax
    v = max(-vmax, min(vmax, v))
    vel = Vector3(0, 0, 0)
    vel[sc.vert] = -v  # the top wall's normal points down, into the sample
    O.bodies[top].state.vel = vel
