//! Invariances: thread count (bitwise), translation of the whole scene.

use bimix::dim::{Linear, D2};
use bimix::protocol::{build::build, prepare::prepare, Silent};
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
fn translating_the_scene_translates_the_result() {
    let s = small_scene();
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

/// The frictionless law in lanes (`engine::batch`) and the scalar contact path give the same
/// bits, in 2D and in 3D with the contact-modulus rule, through deposition and compression
/// (dense contacts, walls, the servo), with a wide size ratio so that rows span several batches.
#[test]
fn lanes_and_scalar_contacts_give_identical_trajectories() {
    use bimix::dim::{Dim, D3};
    use bimix::protocol::{compress::compress, deposit::deposit};
    fn check<D: Dim>(s: &Scene) {
        let mut a = build::<D>(s).unwrap();
        let mut b = a.clone();
        b.lanes = false;
        deposit(&mut a, s, &Silent).unwrap();
        deposit(&mut b, s, &Silent).unwrap();
        compress(&mut a, s, &Silent).unwrap();
        compress(&mut b, s, &Silent).unwrap();
        assert_eq!(a.step, b.step, "{}: the stages ended at different steps", D::NAME);
        assert_eq!(a.particles.pos, b.particles.pos, "{}: positions differ", D::NAME);
        assert_eq!(a.particles.vel, b.particles.vel);
        assert_eq!(a.contacts(), b.contacts());
        assert_eq!(a.unbalanced_ratio().to_bits(), b.unbalanced_ratio().to_bits());
    }
    let mut s2 = Scene::default_for(2, 5.0, 60.0);
    s2.box_.width = Quantity::new(30.0, "mm");
    s2.measure.clearance_large_diameters = 1.0;
    s2.deposit.gravity_factor = 16.0;
    check::<D2>(&s2);
    let mut s3 = Scene::default_for(3, 2.0, 50.0);
    s3.box_.width = Quantity::new(8.0, "mm");
    s3.measure.clearance_large_diameters = 1.0;
    s3.deposit.gravity_factor = 16.0;
    check::<D3>(&s3);
}
