//! The preparation stage end to end on small boxes: physically sane dense frictionless packings.

use bimix::model::ContactType;
use bimix::protocol::{prepare::prepare, Silent};
use bimix::scene::{units::Quantity, Scene};

#[test]
fn small_2d_packing_is_dense_isostatic_and_at_the_target_stress() {
    let mut s = Scene::default_for(2, 1.0, 50.0);
    s.box_.width = Quantity::new(20.0, "mm");
    let p = prepare(&s, 2, &Silent).unwrap();
    let m = &p.summary;
    assert!((m.stress_top_pa - 1e5).abs() / 1e5 < s.compress.stress_tolerance, "stress {}", m.stress_top_pa);
    assert!(m.unbalanced_ratio < s.compress.unbalanced_tolerance);
    // Dense random frictionless disks: porosity ~0.12-0.16 (bidisperse ~0.16 in the bulk; our
    // 12.5% polydispersity packs a little denser), Z a little above 4 with rattlers removed
    // (isostatic 2d = 4 plus the wall contacts' share).
    assert!(m.porosity > 0.08 && m.porosity < 0.2, "porosity {}", m.porosity);
    assert!(m.z_nr > 3.9 && m.z_nr < 4.6, "Z_nr {}", m.z_nr);
    // alpha = 1: the large are the small, relabelled; ZL ~ P Z.
    assert!((m.zl - 0.5 * m.z).abs() < 0.5, "ZL {} vs Z {}", m.zl, m.z);
    assert!((m.p_actual_percent - 50.0).abs() < 5.0);
    // The reported contacts belong to the final state: the top wall's contact forces add up to
    // the measured stress (unit-thickness disks), and a frictionless packing has no shear force.
    let c = &p.assembly.contacts;
    let top: f64 = c.iter().filter(|c| c.kind == ContactType::PW && c.j == 1).map(|c| c.fn_).sum();
    assert!((top / 20e-3 - m.stress_top_pa).abs() < 1e-9 * m.stress_top_pa, "{} vs {}", top / 20e-3, m.stress_top_pa);
    let fmax = c.iter().map(|c| c.fn_).fold(0.0, f64::max);
    assert!(c.iter().all(|c| c.fn_ > 0.0 && c.ft <= 1e-12 * fmax));
    // Every particle in force balance to the equilibrium tolerance: sum of contact forces on the
    // particles = weight carried by the bottom wall minus the top wall's push (vertical balance).
    let bottom: f64 = c.iter().filter(|c| c.kind == ContactType::PW && c.j == 0).map(|c| c.fn_).sum();
    let weight: f64 = p.assembly.radius.iter().map(|r| 2650.0 * std::f64::consts::PI * r * r * 9.81).sum();
    assert!((bottom - top - weight).abs() < 0.01 * (bottom + top), "bottom {bottom} top {top} weight {weight}");
}

#[test]
fn small_3d_packing_is_dense_and_near_z_6() {
    let s = Scene::default_for(3, 1.0, 50.0); // B = 9 mm >= 8 Dmax
    let p = prepare(&s, 2, &Silent).unwrap();
    let m = &p.summary;
    assert!((m.stress_top_pa - 1e5).abs() / 1e5 < s.compress.stress_tolerance);
    // Random close packing of frictionless spheres: porosity ~0.36 in the bulk (the small box's
    // walls loosen the sample: bulk porosity is larger), Z_nr ~ 6 (isostatic 2d).
    assert!(m.porosity > 0.30 && m.porosity < 0.42, "porosity {}", m.porosity);
    assert!(m.porosity_bulk > m.porosity - 0.02, "walls loosen the sample");
    assert!(m.z_nr > 5.6 && m.z_nr < 6.6, "Z_nr {}", m.z_nr);
}
