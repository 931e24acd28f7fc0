//! Table 1 of the paper: box sizes and total particle counts of the 2D (PFC2D) samples.
//! The same numbers, with units and source, are in `reference/paper/table1.toml` (a test checks both agree).

/// The size ratios Table 1 covers.
pub const ALPHAS: [f64; 4] = [1.0, 2.0, 5.0, 9.5];
/// Box side B in mm, by alpha.
pub const BOX_MM: [f64; 4] = [50.0, 100.0, 125.0, 250.0];
/// P = 0, 10, ..., 100 %.
pub const COUNTS: [[u32; 11]; 4] = [
    [2773, 2772, 2770, 2776, 2777, 2773, 2771, 2768, 2740, 2776, 2768],
    [11180, 10373, 9529, 9159, 8490, 7796, 7126, 6413, 5734, 5001, 4331],
    [18080, 16006, 14455, 12661, 11251, 9511, 7817, 6036, 4348, 2452, 678],
    [73515, 64019, 57228, 51117, 44562, 37940, 30679, 23350, 16165, 8387, 761],
];

fn index(alpha: f64) -> Option<usize> {
    ALPHAS.iter().position(|&a| (a - alpha).abs() < 1e-9)
}

pub fn box_mm(alpha: f64) -> Option<f64> {
    index(alpha).map(|k| BOX_MM[k])
}

/// Table 1's total count at (alpha, P), linearly interpolated between the tabulated P.
pub fn count(alpha: f64, p_percent: f64) -> Option<f64> {
    let k = index(alpha)?;
    let x = (p_percent / 10.0).clamp(0.0, 10.0);
    let lo = (x.floor() as usize).min(9);
    let t = x - lo as f64;
    Some(COUNTS[k][lo] as f64 * (1.0 - t) + COUNTS[k][lo + 1] as f64 * t)
}
