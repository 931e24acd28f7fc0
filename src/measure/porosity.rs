//! Porosity in a measurement ball (circle in 2D, sphere in 3D), from exact ball-ball intersection
//! measures (no voxels). Overlapping particles count their shared lens twice; at the overlaps of a
//! compressed packing (~1% of the radius) that is far below the statistical spread.

use crate::dim::{Dim, Linear};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasureBall<D: Dim> {
    pub centre: D::Vec,
    pub radius: f64,
}

/// What the measurement ball is called in dimension `dim` (for labels).
pub fn ball_name(dim: u32) -> &'static str {
    if dim == 2 {
        "circle"
    } else {
        "sphere"
    }
}

/// n = 1 - (solid measure inside the ball) / (measure of the ball).
pub fn porosity_in_ball<D: Dim>(ball: &MeasureBall<D>, pos: &[D::Vec], radius: &[f64]) -> f64 {
    let solid: f64 = pos
        .iter()
        .zip(radius)
        .map(|(x, &r)| D::ball_intersection(ball.radius, r, (*x - ball.centre).norm()))
        .sum();
    1.0 - solid / D::ball_measure(ball.radius)
}
