//! Measurement code on lattices whose porosity and coordination are known exactly.

use approx::assert_relative_eq;
use bimix::dim::{Dim, D2, D3};
use bimix::engine::{Particles, Simulation};
use bimix::measure::{coordination, porosity_in_ball, MeasureBall};
use bimix::model::{ContactModel, FrictionTable, Kind, Law, MassConvention, StiffnessRule};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

fn contacts_of<D: Dim>(pos: Vec<D::Vec>, r: f64, kinds: Vec<Kind>) -> Vec<bimix::engine::ContactRecord> {
    let mut p = Particles::<D>::new();
    for (x, k) in pos.into_iter().zip(kinds) {
        p.push(k, r, x, 2650.0, MassConvention::natural::<D>());
    }
    let model = ContactModel {
        law: Law::Linear(StiffnessRule::Particle { kn: 1e7, ks: 1e7, wall_kn: 1e9, wall_ks: 1e9 }),
        friction: FrictionTable::FRICTIONLESS,
        viscous_ratio: 0.0,
    };
    let mut s = Simulation::new(p, vec![], model, 0.05 * r);
    s.set_timestep_fraction(0.1).unwrap();
    s.run(1).unwrap();
    s.contacts()
}

#[test]
fn square_lattice_porosity_and_coordination() {
    let (n, r) = (40usize, 1.0);
    let overlap = 1e-6; // spacing 2r - overlap: every neighbour touches
    let a = 2.0 * r - overlap;
    let pos: Vec<DVec2> = (0..n * n).map(|k| DVec2::new((k % n) as f64 * a, (k / n) as f64 * a)).collect();
    // Kinds in a checkerboard of rows: LL, SS and LS contacts all occur.
    let kinds: Vec<Kind> = (0..n * n).map(|k| if (k / n) % 2 == 0 { Kind::Large } else { Kind::Small }).collect();
    let c = coordination(&kinds, &contacts_of::<D2>(pos.clone(), r, kinds.clone()), 3);
    // C = 2 n (n - 1) contacts; rows alternate: horizontal contacts are LL or SS, vertical LS.
    assert_eq!(c.c_ll + c.c_ls + c.c_ss, 2 * n * (n - 1));
    assert_eq!(c.c_ls, n * (n - 1));
    assert_relative_eq!(c.z, 4.0 * (n - 1) as f64 / n as f64, epsilon = 1e-12);
    assert_relative_eq!(c.zl, 2.0 * (n - 1) as f64 / n as f64, epsilon = 1e-12);
    // Interior porosity of the square packing: 1 - pi/4. The measurement circle cuts cells, so
    // the estimate converges as r / R; R = 30 r gives a few 1e-3.
    let radii = vec![r; n * n];
    let centre = DVec2::splat((n - 1) as f64 * a / 2.0);
    let por = porosity_in_ball(&MeasureBall::<D2> { centre, radius: 30.0 * r }, &pos, &radii);
    assert_relative_eq!(por, 1.0 - PI / 4.0, epsilon = 5e-3);
}

#[test]
fn hexagonal_lattice_porosity_and_coordination() {
    let (n, m, r) = (40usize, 40usize, 1.0);
    let a = 2.0 * r - 1e-6;
    let h = a * 3f64.sqrt() / 2.0;
    let mut pos = vec![];
    for row in 0..m {
        for col in 0..n {
            let shift = if row % 2 == 1 { 0.5 * a } else { 0.0 };
            pos.push(DVec2::new(col as f64 * a + shift, row as f64 * h));
        }
    }
    let kinds = vec![Kind::Small; n * m];
    let c = coordination(&kinds, &contacts_of::<D2>(pos.clone(), r, kinds.clone()), 3);
    // m (n - 1) in rows, (m - 1)(2n - 1) between rows.
    let expected = m * (n - 1) + (m - 1) * (2 * n - 1);
    assert_eq!(c.c_ss, expected);
    assert_relative_eq!(c.zs, 2.0 * expected as f64 / (n * m) as f64, epsilon = 1e-12);
    let centre = DVec2::new(n as f64 * a / 2.0, m as f64 * h / 2.0);
    let por = porosity_in_ball(&MeasureBall::<D2> { centre, radius: 25.0 * r }, &pos, &vec![r; n * m]);
    assert_relative_eq!(por, 1.0 - PI / (2.0 * 3f64.sqrt()), epsilon = 5e-3);
}

#[test]
fn simple_cubic_lattice_3d() {
    let (n, r) = (16usize, 1.0);
    let a = 2.0 * r - 1e-6;
    let pos: Vec<DVec3> =
        (0..n * n * n).map(|k| DVec3::new((k % n) as f64, ((k / n) % n) as f64, (k / (n * n)) as f64) * a).collect();
    let kinds = vec![Kind::Large; pos.len()];
    let c = coordination(&kinds, &contacts_of::<D3>(pos.clone(), r, kinds.clone()), 4);
    assert_eq!(c.c_ll, 3 * n * n * (n - 1));
    assert_relative_eq!(c.zl, 6.0 * (n - 1) as f64 / n as f64, epsilon = 1e-12);
    let centre = DVec3::splat((n - 1) as f64 * a / 2.0);
    let por = porosity_in_ball(&MeasureBall::<D3> { centre, radius: 12.0 * r }, &pos, &vec![r; pos.len()]);
    assert_relative_eq!(por, 1.0 - PI / 6.0, epsilon = 1e-2);
}

#[test]
fn rattlers_are_removed_recursively() {
    // A chain of three touching disks: ends have 1 contact, the middle 2; with the rule d + 1 = 3
    // all are rattlers, and removing them leaves nothing.
    let r = 1.0;
    let pos = vec![DVec2::new(0.0, 0.0), DVec2::new(2.0 - 1e-6, 0.0), DVec2::new(4.0 - 2e-6, 0.0)];
    let kinds = vec![Kind::Large; 3];
    let c = coordination(&kinds, &contacts_of::<D2>(pos, r, kinds.clone()), 3);
    assert_eq!(c.c_ll, 2);
    assert_eq!(c.rattlers, 3);
    assert_eq!(c.z_nr, 0.0);
}

/// The circle-disk intersection area against direct numerical quadrature.
#[test]
fn circle_disk_area_matches_quadrature() {
    for &(r1, r2, d) in &[(1.0, 0.5, 1.2), (2.0, 1.0, 1.5), (1.0, 1.0, 0.3), (3.0, 0.4, 2.8)] {
        let exact = D2::ball_intersection(r1, r2, d);
        let n = 2000;
        let (lo, hi) = (-r1, r1);
        let h = (hi - lo) / n as f64;
        let mut area = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = lo + (i as f64 + 0.5) * h;
                let y = lo + (j as f64 + 0.5) * h;
                if x * x + y * y <= r1 * r1 && (x - d) * (x - d) + y * y <= r2 * r2 {
                    area += h * h;
                }
            }
        }
        assert_relative_eq!(exact, area, max_relative = 2e-3);
    }
}
