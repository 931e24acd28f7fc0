//! Invariances: thread count (bitwise), translation of the whole scene.

use bimix::dim::{Linear, D2};
use bimix::protocol::{build::build, prepare::prepare, shear::shear_prepared, Silent};
use bimix::scene::{units::Quantity, Scene};
use glam::DVec2;

fn small_scene() -> Scene {
    let mut s = Scene::default_for(2, 1.0, 50.0);
    s.box_.width = Quantity::new(30.0, "mm"); // ~1000 disks: several parallel chunks
    s
}

#[test]
fn one_two_and_three_threads_give_identical_results() {
    let s = small_scene();
    let a = prepare(&s, 1, &Silent).unwrap();
    let b = prepare(&s, 2, &Silent).unwrap();
    let c = prepare(&s, 3, &Silent).unwrap();
    assert!(a.assembly.pos.len() > 900);
    for other in [&b, &c] {
        assert_eq!(a.assembly.pos, other.assembly.pos, "positions differ between thread counts");
        assert_eq!(a.assembly.contacts, other.assembly.contacts);
        let mut x = other.summary.clone();
        x.wall_seconds = a.summary.wall_seconds;
        x.particle_steps_per_second = a.summary.particle_steps_per_second;
        x.threads = a.summary.threads;
        assert_eq!(a.summary, x);
    }
}

#[test]
fn fire_gives_the_same_bits_on_one_and_two_threads() {
    // FIRE's power and norms are sums over all particles: added per chunk in a fixed order.
    // (FIRE over local damping: the textbook FIRE's undamped pile passes the speed guard at this
    // scene's 64 g settling, reference/methods/fire/.)
    let mut s = small_scene();
    s.deposit.settle_method = bimix::scene::SettleMethod::FireDamped;
    let a = prepare(&s, 1, &Silent).unwrap();
    let b = prepare(&s, 2, &Silent).unwrap();
    assert_eq!(a.assembly.pos, b.assembly.pos, "positions differ between thread counts under FIRE");
    assert_eq!((a.summary.steps_deposit, a.summary.z), (b.summary.steps_deposit, b.summary.z));
    // and it is another path than the damped settling's (the option is read).
    let damped = prepare(&small_scene(), 1, &Silent).unwrap();
    assert_ne!(a.assembly.pos, damped.assembly.pos);
}

#[test]
fn translating_the_scene_translates_the_result() {
    // At the step 0.5: collisions amplify the different round-off of shifted coordinates
    // chaotically, and at the preparation's 0.8 faster (2.5e-9 m after the same simulated time),
    // which would hide a real position-dependent error under a loose bound.
    let mut s = small_scene();
    s.integration.preparation_dt_fraction = 0.5;
    let mut a = build::<D2>(&s).unwrap();
    let mut b = a.clone();
    let shift = DVec2::new(0.25, -0.125); // exact in binary: positions shift without rounding
    for x in &mut b.particles.pos {
        *x += shift;
    }
    for w in &mut b.walls {
        w.origin += shift;
    }
    b.gravity = a.gravity;
    a.run(3000).unwrap();
    b.run(3000).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..a.particles.len() {
        worst = worst.max((b.particles.pos[i] - shift - a.particles.pos[i]).norm());
    }
    // Round-off only (~1e-12 m after 3000 steps: 1e-9 of a diameter).
    assert!(worst < 1e-10, "largest deviation {worst} m");
    assert_eq!(a.contacts().len(), b.contacts().len());
}

/// A prepared assembly (the frictionless path: deposition, servo compression) and a short direct
/// shear of it with Table 2's case 1 (the frictional path: springs, torques, spins), as bits: the
/// final coordinates, then every shear row's displacement, stresses and dilatancy.
fn trajectory(s: &Scene) -> Vec<f64> {
    let prepared = prepare(s, 2, &Silent).unwrap();
    let dir = tempfile::tempdir().unwrap();
    bimix::io::write_prepared(dir.path(), &prepared).unwrap();
    let mut out: Vec<f64> = prepared.assembly.pos.iter().flatten().copied().collect();
    let sheared = shear_prepared(dir.path(), 1, Some(0.2e-3), 2, &Silent).unwrap();
    assert!(sheared.rows.len() >= 5, "too short a shear to compare: {} rows", sheared.rows.len());
    for r in &sheared.rows {
        out.extend([r.displacement_m, r.tau_pa, r.tau_upper_pa, r.sigma_pa, r.ratio]);
    }
    out
}

/// Compare a trajectory with its recording (one hex f64 per line) bit for bit; with
/// BIMIX_RECORD_BITS=1, write the recording instead.
fn same_bits_as_recorded(name: &str, now: &[f64]) {
    let path = format!("{}/reference/regression/{name}", env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("BIMIX_RECORD_BITS").is_some() {
        let text: String = now.iter().map(|x| format!("{:016x}\n", x.to_bits())).collect();
        std::fs::write(&path, text).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let recorded: Vec<f64> = text.lines().map(|l| f64::from_bits(u64::from_str_radix(l, 16).expect("a hex f64 per line"))).collect();
    assert_eq!(now.len(), recorded.len(), "{name}: another particle count");
    let differing = now.iter().zip(&recorded).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
    let worst = now.iter().zip(&recorded).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert_eq!(
        differing, 0,
        "{name}: {differing} of {} values differ from the recorded build (largest difference {worst:.3e} in the values' own units: m, Pa). A change that \
         alters round-off must say so and show with the equivalence study that the prepared state did not shift; \
         then record anew with BIMIX_RECORD_BITS=1",
        now.len()
    );
}

/// A preparation under `wide` and under the same scene with `set(scene, 0)` (the knob off) gives
/// the same bits, with fewer rebuilds under `wide` (2D and 3D); `default` is the knob's default.
fn a_skin_changes_no_bit(set: fn(&mut Scene, f64), default: fn(u32) -> f64, get: fn(&Scene) -> f64) {
    for (dim, alpha, b) in [(2, 2.0, 24.0), (3, 1.4, 10.0)] {
        let mut wide = Scene::default_for(dim, alpha, 50.0);
        wide.box_.width = Quantity::new(b, "mm");
        assert_eq!(get(&wide), default(dim), "the default");
        set(&mut wide, 0.5);
        let mut same = wide.clone();
        set(&mut same, 0.0);
        let (a, c) = (prepare(&wide, 2, &Silent).unwrap(), prepare(&same, 2, &Silent).unwrap());
        assert_eq!(a.assembly.pos, c.assembly.pos, "{dim}D positions");
        assert_eq!(a.assembly.contacts, c.assembly.contacts, "{dim}D contacts");
        assert_eq!((a.summary.steps_deposit, a.summary.steps_compress), (c.summary.steps_deposit, c.summary.steps_compress));
        assert!(a.summary.neighbour_rebuilds < c.summary.neighbour_rebuilds, "{dim}D: {} rebuilds against {}", a.summary.neighbour_rebuilds, c.summary.neighbour_rebuilds);
    }
}

/// The deposit's skin (deposit.skin_fraction) is a speed knob only: the lists hold every touching
/// pair at any skin, so a preparation with it and one without give the same bits.
#[test]
fn the_deposit_skin_changes_no_bit() {
    a_skin_changes_no_bit(|s, k| s.deposit.skin_fraction = k, |_| 0.5, |s| s.deposit.skin_fraction);
}

/// The compression's skin (compress.skin_fraction, 0.5 DS in 2D, off in 3D) likewise.
#[test]
fn the_compression_skin_changes_no_bit() {
    a_skin_changes_no_bit(|s, k| s.compress.skin_fraction = k, |dim| if dim == 2 { 0.5 } else { 0.0 }, |s| s.compress.skin_fraction);
}

/// The same bits as the build that recorded reference/regression/bits_*.hex (commit 7a56542,
/// before the hot loops got AVX2 clones chosen at run time): the clones must not change a bit
/// (Rust never fuses a multiply and an add on its own), and neither may the next speed lever
/// unless it says so.
/// The recordings predate the settling schedule (deposit.settle_gravity_factor) and the
/// compression's density scaling (compress.density_scale): they run without them, as they were
/// made (they gate the engine's arithmetic, not the protocol).
#[test]
fn the_same_bits_as_the_recorded_build() {
    let off = bimix::scene::GravityFactor::Fixed(0.0);
    let mut s = small_scene();
    s.deposit.settle_gravity_factor = off;
    s.deposit.skin_fraction = 0.0;
    s.compress.density_scale = 1.0;
    same_bits_as_recorded("bits_2d_alpha1_b30.hex", &trajectory(&s));
    let mut s = Scene::default_for(3, 1.4, 50.0);
    s.box_.width = Quantity::new(10.0, "mm");
    s.deposit.settle_gravity_factor = off;
    s.deposit.skin_fraction = 0.0;
    s.compress.density_scale = 1.0;
    same_bits_as_recorded("bits_3d_alpha1.4_b10.hex", &trajectory(&s));
}
