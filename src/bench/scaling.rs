//! How the cost of a step grows with N and with alpha (`bimix bench --scaling`).
//!
//! N: a settled packing of ~1,000 particles is tiled k^dim times (copies side by side and stacked,
//! in a box k times wider and taller, walls fixed), or k^(dim-1) x layers times when fewer layers
//! are stacked (3D 5 x 5 x 4 = 10^5, the end of the range asked for, where 5^3 overshoots it):
//! 10^3 to 10^6 particles without settling them,
//! with the contact density of a real packing. The tiles' faces met flat walls, so the copies meet
//! at arbitrary offsets and the frictionless grains there slide into each other's gaps: the tiled
//! packing is not at rest (lists rebuilt every 10-70 steps, against every few thousand in a settled
//! packing), which is why each row also reports the cost with the rebuilds' time taken out. Keep
//! that in mind before reading the raw cost as a locality effect.
//!
//! Alpha: settled 2D packings of ~2,000 particles at alpha 1, 2 and 5, and 10,000 at 9.5 (P = 50 %).
//! Each run has ~5e7 particle-steps, so small N is timed as well as large.
//!
//! Rounds, as in the race: every row is timed `repeats` times, round r timing every row before
//! round r + 1 starts, so that a burst of load on a shared host hits one round of each row and not
//! every round of one; a row reports its medians with the range beside them.

use super::race::{settled_scene, RaceScene};
use super::rate;
use crate::dim::Dim;
use crate::error::Result;
use crate::io::{read_particles, read_summary, ParticleRow};
use crate::protocol::load::{load_scene, simulation_from_rows};
use crate::protocol::Monitor;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ScalingRow {
    /// "n" (tiling a settled packing) or "alpha" (settled packings at each alpha).
    pub study: String,
    pub dim: u32,
    pub alpha: f64,
    /// Copies per horizontal axis (1 = the settled packing itself).
    pub tiles: usize,
    /// Copies stacked vertically (0 in files written before this column: as many as `tiles`).
    #[serde(default)]
    pub layers: usize,
    pub particles: usize,
    pub steps: u64,
    pub threads: usize,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub ns_per_particle_step: f64,
    /// Neighbour-list candidate pairs per particle (what the force loop walks).
    pub pairs_per_particle: f64,
    pub max_displacement_m: f64,
    /// Neighbour-list rebuilds per 1,000 timed steps (the fastest particle sets the rate).
    #[serde(default)]
    pub rebuilds_per_kstep: f64,
    /// Heap bytes per particle (state, neighbour lists, pass buffers).
    #[serde(default)]
    pub bytes_per_particle: f64,
    /// One neighbour-list rebuild of the final state, ms.
    #[serde(default)]
    pub rebuild_ms: f64,
    /// The cost per particle-step with the rebuilds' time (count x rebuild_ms) taken out: what a
    /// step costs at rest. The tiled packings are not quite at rest (the faces of the copies meet
    /// at arbitrary offsets and the frictionless grains rearrange there), so the larger tilings
    /// rebuild every 10-70 steps where a settled packing rebuilds every few thousand.
    #[serde(default)]
    pub ns_per_particle_step_between_rebuilds: f64,
    /// Rounds timed; the figures above are their medians (each column its own), and these the
    /// ranges over the rounds.
    #[serde(default)]
    pub repeats: usize,
    #[serde(default)]
    pub ns_min: f64,
    #[serde(default)]
    pub ns_max: f64,
    #[serde(default)]
    pub ns_between_rebuilds_min: f64,
    #[serde(default)]
    pub ns_between_rebuilds_max: f64,
}

impl ScalingRow {
    /// The median over rounds of the same row (each timed column its own median; the counts
    /// are the same in every round, the runs being deterministic), with the ranges.
    fn median_of(rounds: &[ScalingRow]) -> ScalingRow {
        use crate::stats::{median, median_range};
        let column = |f: fn(&ScalingRow) -> f64| rounds.iter().map(f).collect::<Vec<_>>();
        let (ns, ns_min, ns_max) = median_range(&column(|r| r.ns_per_particle_step));
        let (between, ns_between_rebuilds_min, ns_between_rebuilds_max) = median_range(&column(|r| r.ns_per_particle_step_between_rebuilds));
        ScalingRow {
            wall_seconds: median(&column(|r| r.wall_seconds)),
            particle_steps_per_second: median(&column(|r| r.particle_steps_per_second)),
            ns_per_particle_step: ns,
            rebuild_ms: median(&column(|r| r.rebuild_ms)),
            ns_per_particle_step_between_rebuilds: between,
            repeats: rounds.len(),
            ns_min,
            ns_max,
            ns_between_rebuilds_min,
            ns_between_rebuilds_max,
            ..rounds[0].clone()
        }
    }
}

/// The particles of a prepared folder repeated `k` times along every horizontal axis and `layers`
/// times upwards.
pub fn tile(rows: &[ParticleRow], dim: u32, width: f64, height: f64, k: usize, layers: usize) -> Vec<ParticleRow> {
    let mut out = Vec::with_capacity(rows.len() * k.pow(dim - 1) * layers);
    let (kz, ky) = if dim == 3 { (layers, k) } else { (1, layers) };
    for a in 0..k {
        for b in 0..ky {
            for c in 0..kz {
                for r in rows {
                    let mut t = r.clone();
                    t.id = out.len();
                    t.x += a as f64 * width;
                    if dim == 2 {
                        t.y += b as f64 * height;
                    } else {
                        t.y += b as f64 * width;
                        t.z = t.z.map(|z| z + c as f64 * height);
                    }
                    out.push(t);
                }
            }
        }
    }
    out
}

fn steps_for(n: usize) -> u64 {
    (5.0e7 / n as f64).clamp(200.0, 20_000.0) as u64
}

fn time_tiled<D: Dim>(dir: &Path, study: &str, (k, layers): (usize, usize), threads: usize) -> Result<ScalingRow>
where
    crate::engine::Simulation<D>: Clone,
{
    let s = load_scene(dir)?;
    let h = read_summary(&dir.join("summary.json"))?.sample_height_mm * 1e-3;
    let b = s.box_.width.value();
    let rows = tile(&read_particles(&dir.join("particles.csv"))?, s.dim, b, h, k, layers);
    let mut sim = simulation_from_rows::<D>(&s, &rows, k as f64 * b, layers as f64 * h)?;
    sim.servo = None;
    let steps = steps_for(rows.len());
    let (r, _) = rate(&sim, steps, threads)?;
    let ns = 1e9 / r.particle_steps_per_second;
    let between = 1e9 * (r.wall_seconds - r.rebuilds as f64 * r.rebuild_ms * 1e-3).max(0.0) / (r.particles as f64 * steps as f64);
    Ok(ScalingRow {
        study: study.into(),
        dim: s.dim,
        alpha: s.mixture.alpha,
        tiles: k,
        layers,
        particles: r.particles,
        steps,
        threads,
        wall_seconds: r.wall_seconds,
        particle_steps_per_second: r.particle_steps_per_second,
        ns_per_particle_step: ns,
        pairs_per_particle: r.candidate_pairs as f64 / r.particles as f64,
        max_displacement_m: r.max_displacement_m,
        rebuilds_per_kstep: 1e3 * r.rebuilds as f64 / steps as f64,
        bytes_per_particle: r.bytes_per_particle,
        rebuild_ms: r.rebuild_ms,
        ns_per_particle_step_between_rebuilds: between,
        repeats: 1,
        ns_min: ns,
        ns_max: ns,
        ns_between_rebuilds_min: between,
        ns_between_rebuilds_max: between,
    })
}

fn time_one(dir: &Path, study: &str, tiling: (usize, usize), threads: usize) -> Result<ScalingRow> {
    crate::with_dim!(load_scene(dir)?.dim, D => time_tiled::<D>(dir, study, tiling, threads))
}

/// Both studies on `threads` threads, `repeats` rounds; rows (medians and ranges) go to
/// OUT/scaling.csv, every round's timing to OUT/scaling_rounds.csv, charts beside them. The
/// settled packings are kept under SCENES/scenes (shared with the race).
pub fn scaling(out: &Path, scenes: &Path, threads: usize, repeats: usize, monitor: &dyn Monitor) -> Result<Vec<ScalingRow>> {
    let repeats = repeats.max(1);
    // (folder, study, (tiles, layers)) of every row, in the order they are timed within a round.
    let mut configs = vec![];
    // 2D up to 32 x 32 tiles (~10^6 disks: past the paper's 7 x 10^4); 3D up to 5 x 5 x 4 (10^5)
    // and 5^3 (1.25 x 10^5) past it.
    let square = |ks: &[usize]| ks.iter().map(|&k| (k, k)).collect::<Vec<_>>();
    let cubes = [square(&[1, 2, 3, 4]), vec![(5, 4), (5, 5)]].concat();
    for (dim, alpha, tilings) in [(2u32, 2.0, square(&[1, 2, 4, 7, 10, 32])), (3, 1.4, cubes)] {
        let rs = RaceScene::new(dim, alpha, 1000);
        monitor.stage(&rs.name);
        let dir = settled_scene(&rs, scenes, monitor)?;
        for tiling in tilings {
            configs.push((dir.clone(), "n", tiling));
        }
    }
    // ~2,000 disks, except alpha 9.5: a box that holds 2,000 has no room for the measurement
    // circle (4 DL clearance), so the race's 10,000-disk scene stands in (the N study shows the
    // cost per particle-step flat between them).
    for (alpha, n) in [(1.0, 2000), (2.0, 2000), (5.0, 2000), (9.5, 10_000)] {
        let rs = RaceScene::new(2, alpha, n);
        monitor.stage(&rs.name);
        configs.push((settled_scene(&rs, scenes, monitor)?, "alpha", (1, 1)));
    }
    let mut rounds: Vec<Vec<ScalingRow>> = vec![vec![]; configs.len()];
    for round in 0..repeats {
        monitor.stage(&format!("scaling, round {} of {repeats}", round + 1));
        for (c, (dir, study, k)) in configs.iter().enumerate() {
            monitor.tick((round * configs.len() + c) as u64, &format!("{study} {}x{}", k.0, k.1));
            rounds[c].push(time_one(dir, study, *k, threads)?);
        }
    }
    let rows: Vec<ScalingRow> = rounds.iter().map(|r| ScalingRow::median_of(r)).collect();
    crate::io::write_csv(&out.join("scaling.csv"), &rows)?;
    crate::io::write_csv(&out.join("scaling_rounds.csv"), rounds.iter().flatten())?;
    charts(&rows, out)?;
    Ok(rows)
}

/// Redraw the charts of OUT from its scaling.csv (no timing).
pub fn replot(out: &Path) -> Result<()> {
    let rows: Vec<ScalingRow> = crate::io::read_csv(&out.join("scaling.csv"))?;
    charts(&rows, out)
}

fn charts(rows: &[ScalingRow], out: &Path) -> Result<()> {
    use crate::plot::{Chart, Series};
    // A point is (median, lowest, highest) over the rounds: the median with a bar over the range.
    type Column<'a> = &'a dyn Fn(&ScalingRow) -> (f64, f64, f64);
    let series_of = |study: &str, dim: u32, x: &dyn Fn(&ScalingRow) -> f64, y: Column, name: String, hollow: bool| {
        let of: Vec<&ScalingRow> = rows.iter().filter(|r| r.study == study && r.dim == dim).collect();
        let points = of.iter().map(|r| (x(r), y(r).0, 0.0)).collect();
        (Series { name, points, line: true, hollow }, of.iter().map(|r| (y(r).1, y(r).2)).collect::<Vec<_>>())
    };
    let raw: Column = &|r| (r.ns_per_particle_step, r.ns_min, r.ns_max);
    let between: Column = &|r| (r.ns_per_particle_step_between_rebuilds, r.ns_between_rebuilds_min, r.ns_between_rebuilds_max);
    let series = |study: &str, dim: u32, x: &dyn Fn(&ScalingRow) -> f64, name: String| series_of(study, dim, x, raw, name, false);
    let at_rest = |dim: u32, name: String| series_of("n", dim, &|r| r.particles as f64, between, name, true);
    let t = rows.first().map_or(1, |r| r.threads);
    let (series_n, ranges_n): (Vec<_>, Vec<_>) = [
        series("n", 2, &|r| r.particles as f64, "2D alpha 2, P 50 % (tiled)".into()),
        at_rest(2, "2D, rebuild time taken out".into()),
        series("n", 3, &|r| r.particles as f64, "3D alpha 1.4, P 50 % (tiled)".into()),
        at_rest(3, "3D, rebuild time taken out".into()),
    ]
    .into_iter()
    .unzip();
    Chart {
        title: format!("Cost per particle-step against N ({t} thread(s); medians, bars: range of {} rounds)", rows.first().map_or(1, |r| r.repeats)),
        x_label: "particles N".into(),
        y_label: "ns per particle-step".into(),
        series: series_n,
        ranges: ranges_n,
        log_x: true,
        legend_at: crate::plot::LegendAt::UpperLeft,
        ..Default::default()
    }
    .save(&out.join("scaling_n"))?;
    let (alpha_series, alpha_ranges) = series("alpha", 2, &|r| r.alpha, "2D, P 50 %".into());
    Chart {
        title: format!("Cost per particle-step against alpha (2D, {t} thread(s); medians, bars: range of rounds)"),
        x_label: "size ratio alpha = DL/DS".into(),
        y_label: "ns per particle-step".into(),
        series: vec![alpha_series],
        ranges: vec![alpha_ranges],
        ..Default::default()
    }
    .save(&out.join("scaling_alpha"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round(ns: f64, between: f64, rebuild_ms: f64) -> ScalingRow {
        ScalingRow {
            study: "n".into(),
            dim: 3,
            alpha: 1.4,
            tiles: 2,
            layers: 2,
            particles: 8000,
            steps: 100,
            threads: 1,
            wall_seconds: ns * 8e-4,
            particle_steps_per_second: 1e9 / ns,
            ns_per_particle_step: ns,
            pairs_per_particle: 3.8,
            max_displacement_m: 1e-4,
            rebuilds_per_kstep: 8.0,
            bytes_per_particle: 400.0,
            rebuild_ms,
            ns_per_particle_step_between_rebuilds: between,
            repeats: 1,
            ns_min: ns,
            ns_max: ns,
            ns_between_rebuilds_min: between,
            ns_between_rebuilds_max: between,
        }
    }

    /// 5 x 5 x 4 copies of a packing: 100 of them, ids renumbered in order, each copy shifted by
    /// whole box widths sideways and whole sample heights upwards, none shifted by more.
    #[test]
    fn a_tiling_with_fewer_layers_stacks_only_them() {
        use crate::io::ParticleRow;
        use crate::model::Kind;
        let rows: Vec<ParticleRow> = (0..3)
            .map(|i| ParticleRow { id: i, kind: Kind::Small, radius: 0.1, x: 0.2 + 0.3 * i as f64, y: 0.5, z: Some(0.4) })
            .collect();
        let (width, height) = (1.0, 0.8);
        let tiled = tile(&rows, 3, width, height, 5, 4);
        assert_eq!(tiled.len(), 300);
        assert!(tiled.iter().enumerate().all(|(n, t)| t.id == n));
        let copy = |t: &ParticleRow| {
            let r = &rows[t.id % 3];
            let shift = |d: f64, unit: f64| {
                let k = d / unit;
                assert!((k - k.round()).abs() < 1e-9, "shift {d} is not a whole number of {unit}");
                k.round() as usize
            };
            (shift(t.x - r.x, width), shift(t.y - r.y, width), shift(t.z.unwrap() - r.z.unwrap(), height))
        };
        let mut copies: Vec<_> = tiled.iter().map(copy).collect();
        copies.dedup();
        assert_eq!(copies.len(), 100);
        assert!(copies.iter().all(|&(a, b, c)| a < 5 && b < 5 && c < 4));
        // 2D: `layers` rows of `k` copies.
        let flat = tile(&rows, 2, width, height, 3, 2);
        assert_eq!(flat.len(), 18);
        assert!(flat.iter().all(|t| t.z == Some(0.4) && t.y < 0.5 + 2.0 * height - 1e-9 && t.x < 0.8 + 3.0 * width));
    }

    /// Each timed column gets its own median; the ranges span the rounds; the counts come through.
    #[test]
    fn rounds_reduce_to_medians_and_ranges() {
        let rows = [round(50.0, 40.0, 5.0), round(90.0, 38.0, 4.0), round(55.0, 60.0, 6.0)];
        let m = ScalingRow::median_of(&rows);
        assert_eq!((m.ns_per_particle_step, m.ns_min, m.ns_max), (55.0, 50.0, 90.0));
        assert_eq!((m.ns_per_particle_step_between_rebuilds, m.ns_between_rebuilds_min, m.ns_between_rebuilds_max), (40.0, 38.0, 60.0));
        assert_eq!((m.rebuild_ms, m.repeats, m.particles, m.rebuilds_per_kstep), (5.0, 3, 8000, 8.0));
        assert!((m.particle_steps_per_second - 1e9 / 55.0).abs() < 1e-3);
    }
}
