//! The second contact law, Hertz-Mindlin, against Hertz's impact solution: the contact of two
//! elastic spheres lasts t_c = 2 I delta_max / v (I = int_0^1 (1 - x^(5/2))^(-1/2) dx, delta_max
//! from the energy balance 1/2 m* v^2 = 8/15 E* sqrt(R*) delta_max^(5/2)) and, undamped, rebounds
//! at the approach speed; Tsuji's damping makes the restitution independent of the impact speed,
//! at the value an independent high-accuracy integration of the same equation gives. Plus the
//! scene's side: the law is chosen by name, refused in 2D and by the exporters, and a 3D packing
//! prepared with it reaches the target stress.

mod common;
use approx::assert_relative_eq;
use bimix::dim::D3;
use bimix::model::{ContactModel, FrictionTable, HertzMindlin, Law};
use bimix::scene::{LawName, Scene};
use glam::DVec3;

const R: f64 = 0.5e-3;
const YOUNG: f64 = 7e10;
const POISSON: f64 = 0.25;

fn hertz_model(beta: f64) -> ContactModel {
    ContactModel {
        law: Law::HertzMindlin(HertzMindlin::from_material(YOUNG, POISSON)),
        friction: FrictionTable::FRICTIONLESS,
        viscous_ratio: beta,
    }
}

/// Simpson's rule for I = int_0^1 (1 - x^(5/2))^(-1/2) dx after x = 1 - u^2 (smooth integrand).
fn hertz_integral() -> f64 {
    let f = |u: f64| {
        if u == 0.0 {
            // 1 - (1 - u^2)^(5/2) ~ 5/2 u^2: the integrand 2u / sqrt(...) -> 2 / sqrt(5/2).
            2.0 / 2.5f64.sqrt()
        } else {
            2.0 * u / (1.0 - (1.0 - u * u).powf(2.5)).sqrt()
        }
    };
    let n = 20_000;
    let h = 1.0 / n as f64;
    let mut s = f(0.0) + f(1.0);
    for k in 1..n {
        s += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// Head-on impact of two equal spheres, each at `v` towards the other: (contact duration, peak
/// overlap, restitution, m*).
fn impact(beta: f64, v: f64) -> (f64, f64, f64, f64) {
    let mut s = common::sim::<D3>(&[(R, DVec3::ZERO), (R, DVec3::new(2.0 * R + 1e-7, 0.0, 0.0))], vec![], hertz_model(beta));
    s.particles.vel[0] = DVec3::new(v, 0.0, 0.0);
    s.particles.vel[1] = DVec3::new(-v, 0.0, 0.0);
    s.set_timestep_fraction(0.02).unwrap();
    let (mut t_in, mut t_out, mut peak) = (None, None, 0.0f64);
    for _ in 0..1_000_000 {
        s.step(false).unwrap();
        let c = s.contacts();
        let pushing = c.iter().any(|c| c.fn_ > 0.0);
        peak = peak.max(c.iter().map(|c| c.overlap).fold(0.0, f64::max));
        let t = s.step as f64 * s.dt;
        if pushing && t_in.is_none() {
            t_in = Some(t);
        }
        if !pushing && t_in.is_some() {
            t_out = Some(t);
            break;
        }
    }
    let e = -(s.particles.vel[0].x - s.particles.vel[1].x) / (2.0 * v);
    (t_out.expect("the spheres separate") - t_in.unwrap(), peak, e, 0.5 * s.particles.mass[0])
}

#[test]
fn hertz_impact_lasts_hertz_time_reaches_hertz_overlap_and_rebounds_elastically() {
    let h = HertzMindlin::from_material(YOUNG, POISSON);
    let k = 4.0 / 3.0 * h.e_star * (0.5 * R).sqrt(); // Fn = k delta^(3/2), R* = R/2
    let integral = hertz_integral();
    assert!((integral - 1.4716).abs() < 1e-4, "I = {integral}");
    for v in [0.05, 0.5] {
        let (t, peak, e, m_eff) = impact(0.0, v);
        let u = 2.0 * v; // approach speed
        let delta_max = (5.0 * m_eff * u * u / (4.0 * k)).powf(0.4);
        let t_c = 2.0 * integral * delta_max / u;
        assert_relative_eq!(t, t_c, max_relative = 0.003);
        assert_relative_eq!(peak, delta_max, max_relative = 1e-3);
        assert_relative_eq!(e, 1.0, max_relative = 1e-3);
    }
    // The duration scales as v^(-1/5) (a linear spring's would not change).
    let (t_slow, ..) = impact(0.0, 0.05);
    let (t_fast, ..) = impact(0.0, 0.5);
    assert_relative_eq!(t_slow / t_fast, 10f64.powf(0.2), max_relative = 0.003);
}

/// The same damped equation, m* x'' = -k x^(3/2) - c x^(1/4) x' (force cut at zero), by RK4 with
/// 10^5 steps per contact: the restitution the engine's leapfrog should reproduce.
fn restitution_by_rk4(beta: f64, m_eff: f64, u: f64) -> f64 {
    let h = HertzMindlin::from_material(YOUNG, POISSON);
    let r_eff = 0.5 * R;
    let k = 4.0 / 3.0 * h.e_star * r_eff.sqrt();
    // gamma = 2 sqrt(5/6) beta sqrt(m* Sn), Sn = 2 E* sqrt(R* x).
    let c = 2.0 * (5.0f64 / 6.0).sqrt() * beta * (m_eff * 2.0 * h.e_star * r_eff.sqrt()).sqrt();
    let accel = |x: f64, w: f64| {
        let x = x.max(0.0);
        let f = k * x.powf(1.5) + c * x.powf(0.25) * w;
        -f.max(0.0) / m_eff
    };
    let delta_max = (5.0 * m_eff * u * u / (4.0 * k)).powf(0.4);
    let dt = 2.0 * 1.4716 * delta_max / u / 1e5;
    let (mut x, mut w) = (0.0, u);
    for _ in 0..10_000_000 {
        let (k1x, k1w) = (w, accel(x, w));
        let (k2x, k2w) = (w + 0.5 * dt * k1w, accel(x + 0.5 * dt * k1x, w + 0.5 * dt * k1w));
        let (k3x, k3w) = (w + 0.5 * dt * k2w, accel(x + 0.5 * dt * k2x, w + 0.5 * dt * k2w));
        let (k4x, k4w) = (w + dt * k3w, accel(x + dt * k3x, w + dt * k3w));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        w += dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        // Separation: the overlap closes, or the force (spring plus dashpot) reaches zero.
        if x <= 0.0 || (w < 0.0 && k * x.powf(1.5) + c * x.powf(0.25) * w <= 0.0) {
            return -w / u;
        }
    }
    panic!("the RK4 reference never separated");
}

#[test]
fn tsuji_damping_gives_one_restitution_at_every_speed() {
    let beta = 0.2;
    let mut es = vec![];
    for v in [0.05, 0.5] {
        let (_, _, e, m_eff) = impact(beta, v);
        let reference = restitution_by_rk4(beta, m_eff, 2.0 * v);
        assert_relative_eq!(e, reference, max_relative = 1e-3);
        es.push(e);
    }
    assert!(es[0] < 0.8, "damping must dissipate: e = {}", es[0]);
    assert_relative_eq!(es[0], es[1], max_relative = 1e-3);
}

fn hertz_scene(dim: u32) -> Scene {
    let mut s = Scene::default_for(dim, 1.4, 50.0);
    s.material.law = LawName::HertzMindlin;
    s
}

#[test]
fn the_law_is_named_in_the_scene_and_refused_where_it_does_not_apply() {
    let s = hertz_scene(3);
    s.validate().unwrap();
    let text = s.to_toml();
    assert!(text.contains("law = \"hertz_mindlin\""), "{text}");
    assert_eq!(Scene::from_toml(&text).unwrap(), s);
    // A scene file from before the field: the linear law.
    let old = Scene::default_for(3, 1.4, 50.0).to_toml().replace("law = \"linear\"\n", "");
    assert_eq!(Scene::from_toml(&old).unwrap().material.law, LawName::Linear);
    let e = hertz_scene(2).validate().unwrap_err().to_string();
    assert!(e.contains("material.law") && e.contains("hertz_mindlin") && e.contains("dim = 3"), "{e}");
    let mut bad = hertz_scene(3);
    bad.material.poisson_ratio = 0.7;
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("material.poisson_ratio") && e.contains("0.7"), "{e}");
    let e = Scene::from_toml(&text.replace("law = \"hertz_mindlin\"", "law = \"jkr\"")).unwrap_err().to_string();
    assert!(e.contains("material.law"), "{e}");
    // The peers' drivers run the linear law: an export says so, and writes nothing.
    let out = std::env::temp_dir().join(format!("bimix_hertz_export_{}", std::process::id()));
    let e = bimix::export::export_scene(&s, bimix::code::Peer::Liggghts, &out).unwrap_err().to_string();
    assert!(e.contains("material.law") && e.contains("linear"), "{e}");
    assert!(!out.exists(), "a refused export left {}", out.display());
}

#[test]
fn a_hertz_packing_reaches_the_target_stress_and_every_contact_obeys_hertz() {
    // A softer solid than glass (0.7 GPa): the same law in a tenth of the steps.
    let mut s = hertz_scene(3);
    s.mixture.alpha = 1.0;
    s.box_.width = bimix::scene::units::Quantity::new(9.0, "mm");
    s.material.young_modulus = bimix::scene::units::Quantity::new(0.7, "GPa");
    let p = bimix::protocol::prepare::prepare(&s, 2, &bimix::protocol::Silent).unwrap();
    let m = &p.summary;
    assert!((m.stress_top_pa - 1e5).abs() / 1e5 < s.compress.stress_tolerance, "stress {}", m.stress_top_pa);
    assert!(m.unbalanced_ratio < s.compress.unbalanced_tolerance);
    assert!(m.porosity > 0.30 && m.porosity < 0.42, "porosity {}", m.porosity);
    let h = HertzMindlin::from_material(0.7e9, s.material.poisson_ratio);
    let r = &p.assembly.radius;
    let mut checked = 0;
    for c in &p.assembly.contacts {
        let r_eff = if c.kind == bimix::model::ContactType::PW { r[c.i] } else { r[c.i] * r[c.j] / (r[c.i] + r[c.j]) };
        let hertz = 4.0 / 3.0 * h.e_star * r_eff.sqrt() * c.overlap.powf(1.5);
        assert_relative_eq!(c.fn_, hertz, max_relative = 1e-9);
        checked += 1;
    }
    assert!(checked > 500, "{checked} contacts");
}
