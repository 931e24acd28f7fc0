//! Where the method fails, it must fail loudly: these tests drive it there.

mod common;
use bimix::dim::D2;
use bimix::error::BimixError;
use bimix::protocol::{prepare::prepare, Silent};
use bimix::scene::{units::Quantity, Scene};
use common::*;
use glam::DVec2;

#[test]
fn timestep_past_the_limit_is_refused_before_running() {
    // In a scene: refused at validation, naming the field.
    let mut s = Scene::default_for(2, 1.0, 50.0);
    s.box_.width = Quantity::new(15.0, "mm");
    s.integration.dt_fraction = 1.5;
    match prepare(&s, 1, &Silent) {
        Err(BimixError::Invalid { field, value, why }) => {
            assert_eq!((field.as_str(), value.as_str()), ("integration.dt_fraction", "1.5"));
            assert!(why.contains("stability limit"), "{why}");
        }
        other => panic!("expected a refusal, got {:?}", other.map(|p| p.summary)),
    }
    // On an engine built by hand: refused by the guard before the first step.
    let r = 0.5e-3;
    let mut e = sim::<D2>(&[(r, DVec2::new(0.0, r))], vec![bimix::engine::Wall::plane("bottom", 1, 1.0, 0.0)], model(1.5e7, 0.0, 0.0));
    match e.set_timestep_fraction(1.5) {
        Err(BimixError::Unstable { step: 0, what, .. }) => assert!(what.contains("critical estimate"), "{what}"),
        other => panic!("expected the guard's refusal, got {other:?}"),
    }
}

/// A column of disks resting on a wall under gravity, undamped: sustained contacts. With the
/// refusal switched off, at 3x the estimate (past the leapfrog limit 2 sqrt(m/k) of a single
/// spring) it diverges; the guard must catch it within the run.
fn column(fraction: f64) -> bimix::engine::Simulation<D2> {
    let r = 0.5e-3;
    let balls: Vec<(f64, DVec2)> = (0..5).map(|k| (r, DVec2::new(0.0, r + 2.0 * r * k as f64))).collect();
    let mut s = sim::<D2>(&balls, vec![bimix::engine::Wall::plane("bottom", 1, 1.0, 0.0)], model(1.5e7, 0.0, 0.0));
    s.gravity = DVec2::new(0.0, -9.81);
    s.guard.max_dt_fraction = 100.0;
    s.set_timestep_fraction(fraction).unwrap();
    s
}

#[test]
fn divergence_past_the_limit_is_caught_not_integrated() {
    let mut s = column(3.0);
    let err = s.run(100_000).expect_err("must not integrate silently");
    match err {
        BimixError::Unstable { step, particle, .. } => {
            assert!(step > 0 && particle.is_some());
        }
        e => panic!("wrong error {e}"),
    }
    // Well below the limit the same column stays put (no damping: it oscillates about rest).
    let mut s = column(0.3);
    s.run(100_000).unwrap();
    assert!(s.max_speed() < 1e-2, "{}", s.max_speed());
}

#[test]
fn too_soft_a_stiffness_for_the_stress_is_caught() {
    let mut s = Scene::default_for(2, 1.0, 50.0);
    s.box_.width = Quantity::new(15.0, "mm");
    s.material.kn = Quantity::new(2e4, "N/m");
    s.material.ks = Quantity::new(2e4, "N/m");
    match prepare(&s, 1, &Silent) {
        Err(BimixError::Unstable { what, advice, .. }) => {
            assert!(what.contains("overlap"), "{what}");
            assert!(advice.contains("material.kn"), "{advice}");
        }
        other => panic!("expected an overlap error, got {:?}", other.map(|p| p.summary)),
    }
}
