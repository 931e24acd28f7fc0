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
