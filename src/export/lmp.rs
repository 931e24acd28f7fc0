//! Inputs for the two codes of the LAMMPS family, LAMMPS and its fork LIGGGHTS: `particles.data`
//! (read_data, atom_style sphere: id type diameter density x y z; types 1 small, 2 large, 3 the
//! walls in LIGGGHTS, the servo lid's marker atom in LAMMPS) and `vars.in` (the numbers of
//! export.json as variables, included by the decks in liggghts_inputs/ and lammps_inputs/), plus
//! LIGGGHTS' `top.stl` (its servo lid is a mesh).

use super::spec::ExportSpec;
use crate::code::Peer;
use crate::error::Result;
use crate::io::write_atomic;
use crate::model::Kind;
use crate::record::Assembly;
use std::fmt::Write;
use std::path::Path;

/// Per-atom density that gives `code` the scene's mass: in 2D LIGGGHTS takes m = rho pi r^2 from
/// read_data, LAMMPS (29 Sep 2021) m = 4/3 rho pi r^3 (measured by lammps_inputs/readback.in).
fn density_for(spec: &ExportSpec, code: Peer, r: f64) -> f64 {
    use crate::model::MassConvention::{Disk, Sphere};
    match (spec.dim, code, spec.mass) {
        (2, Peer::Liggghts, Sphere) => spec.density * 4.0 / 3.0 * r,
        (2, Peer::Lammps, Disk) => spec.density * 3.0 / (4.0 * r),
        _ => spec.density,
    }
}

/// A LAMMPS `tangential` model for one friction: none at all without friction (the preparation
/// protocol's contacts, the shear box's walls), else the linear spring with history and Coulomb's
/// limit.
fn lammps_tangential(kt: f64, mu: f64) -> String {
    if mu == 0.0 {
        "linear_nohistory 0.0 0.0".into()
    } else {
        format!("linear_history {kt:e} 0.0 {mu:e}")
    }
}

/// Servo gain equivalent to bimix's PFC rule v = g A / (sum k dt) (sigma0 - sigma). LIGGGHTS'
/// ctrlPV controller is normalised: v = vel_max kp (F0 - F) / F0 (measured: the mesh moved at
/// vel_max kp with F = 0), so kp = g F0 / (sum k dt vel_max), the contact stiffness sum estimated as
/// one wall contact per mean diameter of wall length (per mean diameter squared in 3D).
/// `dt`: the compression's timestep (the gain closes a fraction of the error per step).
fn kp(spec: &ExportSpec, a: &Assembly, dt: f64) -> f64 {
    let d_mean = 2.0 * a.radius.iter().sum::<f64>() / a.radius.len().max(1) as f64;
    let contacts = (spec.box_width / d_mean).powi(spec.dim as i32 - 1);
    let f0 = spec.target_stress * spec.top_area;
    spec.servo_gain * f0 / (contacts * spec.wall_kn * dt * spec.max_wall_speed)
}

/// The top wall as an STL rectangle at height 0 (the deck moves it above the pile): x in [0, B],
/// z in [zlo, zhi] in 2D (LIGGGHTS needs a z extent near the box width), x, y in [0, B] in 3D.
fn top_stl(spec: &ExportSpec, zlo: f64, zhi: f64) -> String {
    let b = spec.box_width;
    let (p, n) = if spec.dim == 2 {
        ([[0.0, 0.0, zlo], [b, 0.0, zlo], [b, 0.0, zhi], [0.0, 0.0, zhi]], [0.0, -1.0, 0.0])
    } else {
        ([[0.0, 0.0, 0.0], [b, 0.0, 0.0], [b, b, 0.0], [0.0, b, 0.0]], [0.0, 0.0, -1.0])
    };
    let mut s = String::from("solid top\n");
    for t in [[0, 1, 2], [0, 2, 3]] {
        let _ = writeln!(s, "  facet normal {:e} {:e} {:e}\n    outer loop", n[0], n[1], n[2]);
        for k in t {
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", p[k][0], p[k][1], p[k][2]);
        }
        let _ = writeln!(s, "    endloop\n  endfacet");
    }
    s.push_str("endsolid top\n");
    s
}

/// LIGGGHTS type of each kind: small 1, large 2; with no small particles (P = 100 %) the large
/// are type 1, since LIGGGHTS requires the types in use to start at 1.
pub fn large_type(a: &Assembly) -> u32 {
    if a.kind.contains(&Kind::Small) {
        2
    } else {
        1
    }
}

/// Write `particles.data`, `vars.in` (and LIGGGHTS' `top.stl`) for `code` into `out`.
pub fn write_inputs(spec: &ExportSpec, code: Peer, a: &Assembly, out: &Path, race: bool) -> Result<()> {
    let lt = large_type(a);
    let b = spec.box_width;
    let top = spec.walls[spec.top_wall].position;
    let mut s = String::new();
    let _ = writeln!(s, "{code} data file written by bimix {}\n", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "{} atoms\n3 atom types\n", a.pos.len());
    let (zlo, zhi) = if spec.dim == 2 { (-0.5 * b, 0.5 * b) } else { (0.0, b) };
    // Headroom above the top wall: LIGGGHTS drops atoms that leave a fixed boundary, and a
    // prepared (compressed) assembly springs up when released before the lid returns: its top
    // particles leave at ~1 m/s and climb a few cm before the (damped) gravity brings them back.
    // A race keeps the lid fixed where it is: the box then ends just above it, so that LIGGGHTS'
    // processor grid splits the particles, not empty space.
    let ceiling = if race { top * 1.02 + 2.0 * spec.skin } else { top + (2.0 * top).max(0.05) };
    // The shear box's lower half leaves [0, B] along x by up to the flange's length.
    let (xlo, xhi) = match &spec.shear {
        Some(sh) => (-sh.flange, b + sh.flange),
        None => (0.0, b),
    };
    if spec.dim == 2 {
        let _ = writeln!(s, "{xlo:e} {xhi:e} xlo xhi\n0 {ceiling:e} ylo yhi\n{zlo:e} {zhi:e} zlo zhi\n");
    } else {
        let _ = writeln!(s, "{xlo:e} {xhi:e} xlo xhi\n0 {b:e} ylo yhi\n0 {ceiling:e} zlo zhi\n");
    }
    let _ = writeln!(s, "Atoms\n");
    for i in 0..a.pos.len() {
        let t = if a.kind[i] == Kind::Large { lt } else { 1 };
        let p = a.pos[i];
        let _ = writeln!(s, "{} {t} {:e} {:e} {:e} {:e} {:e}", i + 1, 2.0 * a.radius[i], density_for(spec, code, a.radius[i]), p[0], p[1], p[2]);
    }
    write_atomic(&out.join("particles.data"), s.as_bytes())?;
    if code == Peer::Liggghts {
        write_atomic(&out.join("top.stl"), top_stl(spec, zlo, zhi).as_bytes())?;
    }
    let cmp_dt = if spec.compress_dt > 0.0 { spec.compress_dt } else { spec.dt };
    let mut v = String::new();
    let _ = writeln!(v, "# written by bimix from export.json; included by {code}_inputs/setup.in");
    for (k, val) in [
        ("dim", spec.dim as f64),
        ("dt", spec.dt),
        ("gravity", spec.gravity),
        ("dep_gravity", spec.gravity * spec.deposit_gravity_factor),
        ("settle_gravity", spec.gravity * spec.deposit_settle_gravity_factor),
        ("landed", spec.deposit_landed_energy_fraction),
        ("damping", spec.local_damping),
        ("kn_pp", spec.pair_kn),
        ("ks_pp", spec.pair_ks),
        ("kn_pw", spec.wall_kn),
        ("ks_pw", spec.wall_ks),
        // Friction by LIGGGHTS type pair (types 1, 2 as mapped above).
        ("mu_11", if lt == 1 { spec.friction_ll } else { spec.friction_ss }),
        ("mu_12", spec.friction_ls),
        ("mu_22", spec.friction_ll),
        ("large_type", lt as f64),
        ("mu_w", spec.friction_wall),
        ("width", b),
        ("top0", top),
        ("prepared", if spec.prepared { 1.0 } else { 0.0 }),
        ("target_force", spec.target_stress * spec.top_area),
        ("target_stress", spec.target_stress),
        ("top_area", spec.top_area),
        ("vmax", spec.max_wall_speed),
        ("lid_gap", spec.lid_gap),
        ("skin", spec.skin),
        ("check", spec.check_interval as f64),
        ("dep_tol", spec.deposit_unbalanced_tolerance),
        ("dep_float", spec.deposit_max_floating_fraction),
        ("dep_max", spec.deposit_max_steps as f64),
        ("cmp_stress_tol", spec.compress_stress_tolerance),
        ("cmp_tol", spec.compress_unbalanced_tolerance),
        ("cmp_max", spec.compress_max_steps as f64),
        ("zlo", zlo),
        ("zhi", zhi),
        ("n_particles", a.pos.len() as f64),
        ("kp", kp(spec, a, cmp_dt)),
        ("cmp_mass_scale", spec.compress_density_scale),
        ("cmp_dt", cmp_dt),
        ("cmp_gravity", spec.gravity / spec.compress_density_scale),
        ("rmax", a.radius.iter().cloned().fold(0.0, f64::max)),
        ("servo_gain", spec.servo_gain),
    ] {
        let _ = writeln!(v, "variable {k} equal {val:e}");
    }
    let _ = writeln!(v, "variable tangential string {}", if spec.frictionless() { "no_history" } else { "history" });
    // LAMMPS' granular style takes the tangential model per type pair (types as mapped above).
    let (mu_11, mu_22) = if lt == 1 { (spec.friction_ll, spec.friction_ll) } else { (spec.friction_ss, spec.friction_ll) };
    for (k, kt, mu) in [("tang_11", spec.pair_ks, mu_11), ("tang_12", spec.pair_ks, spec.friction_ls), ("tang_22", spec.pair_ks, mu_22), ("tang_w", spec.wall_ks, spec.friction_wall)] {
        let _ = writeln!(v, "variable {k} string \"{}\"", lammps_tangential(kt, mu));
    }
    if let Some(sh) = &spec.shear {
        for (k, val) in [
            ("sh_case", sh.case as f64),
            ("sh_split", sh.split),
            ("sh_speed", sh.speed),
            ("sh_displacement", sh.displacement),
            ("sh_flange", sh.flange),
            ("sh_every", sh.steps_per_row as f64),
            ("sh_steps", sh.steps as f64),
            ("sh_height", sh.height),
        ] {
            let _ = writeln!(v, "variable {k} equal {val:e}");
        }
    }
    write_atomic(&out.join("vars.in"), v.as_bytes())
}
