//! Analytical checks of the contact law and integrator.

mod common;
use approx::assert_relative_eq;
use bimix::dim::{D2, D3};
use bimix::engine::Wall;
use common::*;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// Two equal disks approach head-on: for the linear spring the contact lasts pi sqrt(m*/k) and,
/// undamped, the rebound speed equals the approach speed. With a viscous dashpot (ratio beta) and
/// no tension, the force vanishes before the overlap does, at omega_d t* = pi - atan(2 beta
/// sqrt(1 - beta^2) / (1 - 2 beta^2)) (Schwager & Poeschel 2007); the restitution is the relative
/// speed then, from the closed-form damped oscillation. Returns (duration, expected, e, expected).
fn impact(beta: f64) -> (f64, f64, f64, f64) {
    let r = 0.5e-3;
    let kn = 1.5e7; // particle stiffness; the contact has kn/2 in series
    let mut s = sim::<D2>(&[(r, DVec2::new(0.0, 0.0)), (r, DVec2::new(2.0 * r + 1e-6, 0.0))], vec![], model(kn, 0.0, beta));
    let v0 = 0.1;
    s.particles.vel[0] = DVec2::new(v0, 0.0);
    s.particles.vel[1] = DVec2::new(-v0, 0.0);
    s.set_timestep_fraction(0.01).unwrap();
    let m = s.particles.mass[0];
    let m_eff = m / 2.0;
    let k = kn / 2.0;
    let (mut t_in, mut t_out) = (None, None);
    for _ in 0..200_000 {
        s.step(false).unwrap();
        let pushing = s.contacts().iter().any(|c| c.fn_ > 0.0);
        let t = s.step as f64 * s.dt;
        if pushing && t_in.is_none() {
            t_in = Some(t);
        }
        if !pushing && t_in.is_some() && t_out.is_none() {
            t_out = Some(t);
            break;
        }
    }
    let duration = t_out.unwrap() - t_in.unwrap();
    let omega = (k / m_eff).sqrt();
    let wd = omega * (1.0 - beta * beta).sqrt();
    let t_star = (PI - (2.0 * beta * (1.0 - beta * beta).sqrt() / (1.0 - 2.0 * beta * beta)).atan()) / wd;
    // Compression speed u(t) = u0 e^{-beta omega t} (cos wd t - beta omega / wd sin wd t).
    let u = (-beta * omega * t_star).exp() * ((wd * t_star).cos() - beta * omega / wd * (wd * t_star).sin());
    let e = -(s.particles.vel[0].x - s.particles.vel[1].x) / (2.0 * v0);
    (duration, t_star, e, -u)
}

#[test]
fn two_body_impact_undamped_duration_and_rebound() {
    let (t, t_exp, e, e_exp) = impact(0.0);
    assert_relative_eq!(t, t_exp, max_relative = 0.01);
    assert_relative_eq!(e, e_exp, max_relative = 1e-3);
}

#[test]
fn two_body_impact_viscous_restitution() {
    let (t, t_exp, e, e_exp) = impact(0.2);
    assert_relative_eq!(t, t_exp, max_relative = 0.01);
    assert_relative_eq!(e, e_exp, max_relative = 3e-3);
    // and not the unclamped dashpot's exp(-beta pi / sqrt(1 - beta^2)) = 0.527
    assert!((e - 0.5266).abs() > 0.02);
    assert!(e < 0.6, "damping must dissipate: e = {e}");
}

#[test]
fn disk_resting_on_a_wall_overlaps_mg_over_k() {
    let r = 0.5e-3;
    let kn = 1.5e7;
    let wall_kn = 1.3e9;
    let mut m = model(kn, 0.0, 0.0);
    m.law = bimix::model::Law::Linear(bimix::model::StiffnessRule::Particle { kn, ks: kn, wall_kn, wall_ks: wall_kn });
    let mut s = sim::<D2>(&[(r, DVec2::new(0.0, r))], vec![Wall::plane("bottom", 1, 1.0, 0.0)], m);
    s.gravity = DVec2::new(0.0, -9.81);
    s.local_damping = 0.7;
    s.set_timestep_fraction(0.2).unwrap();
    s.run(20_000).unwrap();
    let k = kn * wall_kn / (kn + wall_kn);
    let expected = s.particles.mass[0] * 9.81 / k;
    let overlap = r - s.particles.pos[0].y;
    assert_relative_eq!(overlap, expected, max_relative = 1e-6);
    // And the wall carries the weight.
    assert_relative_eq!(s.walls[0].force.y, -s.particles.mass[0] * 9.81, max_relative = 1e-6);
}

/// A column of a small, a large (alpha 3, nine times the mass) and a small disk on a wall under
/// gravity, started touching and unloaded, relaxed by FIRE: every contact carries the weight above
/// it, so each overlap is that weight over the contact's stiffness, and the motion has stopped.
#[test]
fn fire_brings_a_column_of_unequal_disks_to_its_static_equilibrium() {
    let (r, big) = (0.5e-3, 1.5e-3);
    let kn = 1.5e7;
    let mut m = model(kn, 0.0, 0.0);
    m.law = bimix::model::Law::Linear(bimix::model::StiffnessRule::Particle { kn, ks: kn, wall_kn: kn, wall_ks: kn });
    let balls = [(r, DVec2::new(0.0, r)), (big, DVec2::new(0.0, 2.0 * r + big)), (r, DVec2::new(0.0, 2.0 * r + 2.0 * big + r))];
    let mut s = sim::<D2>(&balls, vec![Wall::plane("bottom", 1, 1.0, 0.0)], m);
    s.gravity = DVec2::new(0.0, -9.81);
    s.set_timestep_fraction(0.5).unwrap();
    let dt = s.dt;
    s.start_fire(bimix::engine::FireParams::default()).unwrap();
    let mut longest = 0.0f64;
    for _ in 0..20_000 {
        s.step(false).unwrap();
        longest = longest.max(s.dt);
    }
    assert!(s.fire().unwrap().restarts > 0, "FIRE stopped the motion at least once");
    assert!(longest <= dt, "FIRE never takes a step beyond the scene's");
    assert!(s.stop_fire().is_some() && s.dt == dt, "the scene's step is back after FIRE");
    let w: Vec<f64> = s.particles.mass.iter().map(|m| m * 9.81).collect();
    let k = kn / 2.0; // two particle springs in series (the wall's kn equals the particles')
    let y = |i: usize| s.particles.pos[i].y;
    assert_relative_eq!(r - y(0), (w[0] + w[1] + w[2]) / k, max_relative = 1e-6);
    assert_relative_eq!(r + big - (y(1) - y(0)), (w[1] + w[2]) / k, max_relative = 1e-6);
    assert_relative_eq!(big + r - (y(2) - y(1)), w[2] / k, max_relative = 1e-6);
    assert!(s.max_speed() < 1e-9, "at rest: {}", s.max_speed());
}

#[test]
fn sphere_resting_on_a_wall_3d_modulus_rule() {
    let r = 0.5e-3;
    let mut m = model(1.0, 0.0, 0.0);
    m.law = bimix::model::Law::Linear(bimix::model::StiffnessRule::ContactModulus { ec: 1e7, kn_ks_ratio: 1.0 });
    let mut s = sim::<D3>(&[(r, DVec3::new(0.0, 0.0, r))], vec![Wall::plane("bottom", 2, 1.0, 0.0)], m);
    s.gravity = DVec3::new(0.0, 0.0, -9.81);
    s.local_damping = 0.7;
    s.set_timestep_fraction(0.2).unwrap();
    s.run(20_000).unwrap();
    let expected = s.particles.mass[0] * 9.81 / (4.0 * 1e7 * r);
    assert_relative_eq!(r - s.particles.pos[0].z, expected, max_relative = 1e-6);
}

#[test]
fn free_fall_leapfrog_exact_and_local_damping_gives_0_3_g() {
    for (alpha, g_eff) in [(0.0, 9.81), (0.7, 0.3 * 9.81)] {
        let mut s = sim::<D2>(&[(1e-3, DVec2::new(0.0, 1.0))], vec![], model(1e7, 0.0, 0.0));
        s.gravity = DVec2::new(0.0, -9.81);
        s.local_damping = alpha;
        s.set_timestep(1e-5).unwrap();
        let n = 1000;
        s.run(n).unwrap();
        // Leapfrog from v(-dt/2) = 0; the damping sign is taken on v(t) = v(t - dt/2) + g dt/2,
        // so the fall runs at g_eff = (1 - alpha) g from the first step: v_n = -g_eff n dt,
        // y_n = y0 - g_eff dt^2 n (n + 1) / 2 ("exactly 0.3 g t", as PFC and YADE).
        let dt = s.dt;
        let nf = n as f64;
        let v_n = -g_eff * nf * dt;
        let expected = 1.0 - g_eff * dt * dt * nf * (nf + 1.0) / 2.0;
        assert_relative_eq!(s.particles.pos[0].y, expected, max_relative = 1e-12);
        assert_relative_eq!(s.particles.vel[0].y, v_n, max_relative = 1e-12);
    }
}

/// A disk sliding on a frictional wall decelerates at mu g until it stops (then rolls: the
/// friction torque spins it up, as for a real disk, so we check the sliding phase only).
#[test]
fn sliding_against_friction_decelerates_at_mu_g() {
    let r = 0.5e-3;
    let kn = 1.5e7;
    let mu = 0.5;
    let mut s = sim::<D2>(&[(r, DVec2::new(0.0, r))], vec![Wall::plane("bottom", 1, 1.0, 0.0)], model(kn, mu, 0.0));
    s.gravity = DVec2::new(0.0, -9.81);
    s.local_damping = 0.0;
    s.set_timestep_fraction(0.05).unwrap();
    // Settle the normal overlap first with damping, frictionless.
    s.model.friction = bimix::model::FrictionTable::FRICTIONLESS;
    s.local_damping = 0.7;
    s.run(20_000).unwrap();
    s.local_damping = 0.0;
    s.model.friction = bimix::model::FrictionTable { ll: mu, ls: mu, ss: mu, wall: mu };
    let v0 = 0.05;
    s.particles.vel[0].x = v0;
    s.particles.vel[0].y = 0.0;
    let steps = 2000;
    s.run(steps).unwrap();
    let t = steps as f64 * s.dt;
    // Disk: sliding ends when v = r w; v(t) = v0 - mu g t, w(t) = 2 mu g t / r (I = m r^2 / 2).
    assert!(t < v0 / (3.0 * mu * 9.81), "still sliding at t");
    assert_relative_eq!(s.particles.vel[0].x, v0 - mu * 9.81 * t, max_relative = 2e-3);
    assert_relative_eq!(s.particles.spin[0], -2.0 * mu * 9.81 * t / r, max_relative = 5e-3);
}

/// Without damping, frictionless elastic collisions conserve energy: kinetic + spring energy of
/// a gas of disks bouncing in a box stays constant to O(dt^2).
#[test]
fn energy_is_conserved_without_damping() {
    let r = 0.5e-3;
    let mut balls = vec![];
    let mut seed = 1u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..10 {
        for j in 0..10 {
            balls.push((r * (0.9 + 0.2 * rnd()), DVec2::new((i as f64 + 0.5) * 3.0 * r, (j as f64 + 0.5) * 3.0 * r)));
        }
    }
    let w = 30.0 * r;
    let walls = vec![
        Wall::plane("b", 1, 1.0, 0.0),
        Wall::plane("t", 1, -1.0, w),
        Wall::plane("l", 0, 1.0, 0.0),
        Wall::plane("r", 0, -1.0, w),
    ];
    let mut s = sim::<D2>(&balls, walls, model(1.5e7, 0.0, 0.0));
    for i in 0..s.particles.len() {
        s.particles.vel[i] = DVec2::new(rnd() - 0.5, rnd() - 0.5) * 0.2;
    }
    s.set_timestep_fraction(0.05).unwrap();
    let e0 = s.particles.kinetic_energy() + s.elastic_energy();
    let mut max_dev: f64 = 0.0;
    let mut contacts_seen = 0;
    for _ in 0..200 {
        s.run(100).unwrap();
        // Leapfrog velocities are at half steps: this costs O(dt) in the kinetic energy of a
        // particle in contact; still well below 1e-3 here.
        let e = s.particles.kinetic_energy() + s.elastic_energy();
        max_dev = max_dev.max((e - e0).abs() / e0);
        contacts_seen += s.contacts().len();
    }
    assert!(contacts_seen > 50, "the test must exercise collisions ({contacts_seen})");
    assert!(max_dev < 2e-3, "energy drift {max_dev}");
}
