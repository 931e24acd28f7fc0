//! Thresholds from curves, as the paper reads them, and fits of the Eqs. 5-6 form.

/// First P where y(P) crosses `level`, by linear interpolation between the two adjacent points
/// (the paper's rule). `p` must be increasing. None when the curve never reaches the level.
pub fn crossing(p: &[f64], y: &[f64], level: f64) -> Option<f64> {
    for k in 1..p.len().min(y.len()) {
        let (a, b) = (y[k - 1] - level, y[k] - level);
        if a == 0.0 {
            return Some(p[k - 1]);
        }
        if a * b < 0.0 || b == 0.0 {
            return Some(p[k - 1] + (p[k] - p[k - 1]) * a / (a - b));
        }
    }
    None
}

/// P of the smallest y (discrete), and the vertex of the parabola through it and its two
/// neighbours (clamped to them) as a refined estimate.
pub fn argmin(p: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = p.len().min(y.len());
    if n == 0 {
        return None;
    }
    let k = (0..n).min_by(|&a, &b| y[a].partial_cmp(&y[b]).unwrap_or(std::cmp::Ordering::Equal))?;
    if k == 0 || k + 1 >= n {
        return Some((p[k], p[k]));
    }
    let (x0, x1, x2) = (p[k - 1], p[k], p[k + 1]);
    let (y0, y1, y2) = (y[k - 1], y[k], y[k + 1]);
    let den = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
    let v = if a > 0.0 { (-b / (2.0 * a)).clamp(x0, x2) } else { x1 };
    Some((x1, v))
}

/// Fit P(alpha) = a - b / alpha^c by least squares in P. With `a` given (the paper fixes the
/// large-alpha limit: 0.70 for PL, 0.40 for PS) only b and c are fitted: for each c, b is linear
/// and solved exactly; c by golden-section search on [0.05, 5]. With `a = None` it is fitted too
/// (golden-section search above max P). Returns (a, b, c, rms).
pub fn fit_power_law(alpha: &[f64], p: &[f64], a: Option<f64>) -> Option<(f64, f64, f64, f64)> {
    if alpha.len() < 2 || alpha.len() != p.len() {
        return None;
    }
    let n = alpha.len() as f64;
    let sse = |a: f64, c: f64| -> (f64, f64) {
        let g: Vec<f64> = alpha.iter().map(|x| x.powf(-c)).collect();
        let gg: f64 = g.iter().map(|v| v * v).sum();
        let b = g.iter().zip(p).map(|(gi, pi)| gi * (a - pi)).sum::<f64>() / gg;
        let e = g.iter().zip(p).map(|(gi, pi)| (a - b * gi - pi).powi(2)).sum::<f64>();
        (b, e)
    };
    let golden = |lo: f64, hi: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(m1) < f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        0.5 * (lo + hi)
    };
    let best_c = |a: f64| golden(0.05, 5.0, &|c| sse(a, c).1);
    let a = match a {
        Some(a) => a,
        None => {
            let pmax = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            golden(pmax, pmax + 1.0, &|a| sse(a, best_c(a)).1)
        }
    };
    let c = best_c(a);
    let (b, e) = sse(a, c);
    Some((a, b, c, (e / n).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn crossing_of_a_known_line_and_curve() {
        let p: Vec<f64> = (0..=10).map(|k| 10.0 * k as f64).collect();
        // ZL = 0.04 P: crosses 2 at P = 50, 1 at P = 25.
        let zl: Vec<f64> = p.iter().map(|x| 0.04 * x).collect();
        assert_relative_eq!(crossing(&p, &zl, 2.0).unwrap(), 50.0, epsilon = 1e-12);
        assert_relative_eq!(crossing(&p, &zl, 1.0).unwrap(), 25.0, epsilon = 1e-12);
        assert!(crossing(&p, &zl, 5.0).is_none());
        // A convex curve: interpolation is between the adjacent points, not on the curve.
        let zq: Vec<f64> = p.iter().map(|x| 4.0 * (x / 100.0).powi(2)).collect();
        // between P = 70 (1.96) and 80 (2.56): 70 + 10 * 0.04 / 0.6
        assert_relative_eq!(crossing(&p, &zq, 2.0).unwrap(), 70.0 + 10.0 * 0.04 / 0.6, epsilon = 1e-12);
    }

    #[test]
    fn argmin_finds_the_parabola_vertex() {
        let p: Vec<f64> = (0..=10).map(|k| 10.0 * k as f64).collect();
        let y: Vec<f64> = p.iter().map(|x| 0.2 + 1e-5 * (x - 63.0).powi(2)).collect();
        let (d, v) = argmin(&p, &y).unwrap();
        assert_eq!(d, 60.0);
        assert_relative_eq!(v, 63.0, epsilon = 1e-9);
    }

    #[test]
    fn power_law_fit_recovers_eq5_and_eq6() {
        let alpha = [1.0, 2.0, 5.0, 9.5];
        let pl: Vec<f64> = alpha.iter().map(|&a| crate::paper::eq5_pl(a)).collect();
        let (a, b, c, rms) = fit_power_law(&alpha, &pl, Some(0.70)).unwrap();
        assert_eq!(a, 0.70);
        assert_relative_eq!(b, 0.292, epsilon = 1e-9);
        assert_relative_eq!(c, 1.007, epsilon = 1e-9);
        assert!(rms < 1e-12);
        let ps: Vec<f64> = alpha.iter().map(|&a| crate::paper::eq6_ps(a)).collect();
        let (a, b, c, _) = fit_power_law(&alpha, &ps, None).unwrap();
        assert_relative_eq!(a, 0.40, epsilon = 1e-4);
        assert_relative_eq!(b, 0.195, epsilon = 1e-3);
        assert_relative_eq!(c, 1.242, epsilon = 1e-2);
        // Noisy data: the fit is the least-squares one (residual orthogonal to the b direction).
        let noisy: Vec<f64> = pl.iter().enumerate().map(|(k, v)| v + if k % 2 == 0 { 0.01 } else { -0.01 }).collect();
        let (_, b2, c2, rms) = fit_power_law(&alpha, &noisy, Some(0.70)).unwrap();
        assert!(rms > 0.0 && rms <= 0.01 + 1e-12 && (b2 - 0.292).abs() < 0.05 && (c2 - 1.007).abs() < 0.5);
    }

    #[test]
    fn least_squares_on_table6_recovers_the_printed_eqs_5_and_6() {
        // The paper fitted Eq. 5 to Table 6's PLm (ZL = 2) with a = 0.70, and Eq. 6 to PSm
        // (ZL = 1) with a = 0.40. Least squares in P on the printed values gives exactly the
        // printed constants (b = 0.2918, c = 1.0070; b = 0.1946, c = 1.2420): this confirms both
        // the restored superscripts and that our fit is the paper's.
        let t = crate::paper::table6().unwrap();
        let p: Vec<f64> = t.plm_zl2.iter().map(|v| v / 100.0).collect();
        let (_, b, c, rms) = fit_power_law(&t.alpha, &p, Some(0.70)).unwrap();
        assert_eq!(((b * 1000.0).round(), (c * 1000.0).round()), (292.0, 1007.0), "b {b} c {c}");
        assert!(rms < 0.01);
        let p: Vec<f64> = t.psm_zl1.iter().map(|v| v / 100.0).collect();
        let (_, b, c, _) = fit_power_law(&t.alpha, &p, Some(0.40)).unwrap();
        assert_eq!(((b * 1000.0).round(), (c * 1000.0).round()), (195.0, 1242.0), "b {b} c {c}");
    }
}
