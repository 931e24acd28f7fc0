//! bimix's result schema, written by `bimix prepare` and by the YADE / LIGGGHTS drivers:
//!
//! - `summary.json`: the [`Summary`] fields;
//! - `particles.csv`: `id,kind,radius,x,y[,z]` (SI; kind `small` or `large`);
//! - `contacts.csv`: `i,j,kind,overlap,fn,ft` (kind `LL`, `LS`, `SS` or `PW`; for `PW`, `j` is the
//!   wall index: 0 bottom, 1 top, 2 x=0, 3 x=B, 4 y=0, 5 y=B);
//! - `particles.vtk`: legacy VTK polydata;
//! - `scene.toml`: the scene that made the run.

use crate::atomic::write_atomic;
use super::vtk::polydata;
use crate::engine::ContactRecord;
use crate::error::{BimixError, Result};
use crate::model::{ContactType, Kind};
use crate::record::{Assembly, Prepared, Summary};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ParticleRow {
    pub id: usize,
    pub kind: Kind,
    pub radius: f64,
    pub x: f64,
    pub y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
struct ContactRow {
    i: usize,
    j: usize,
    kind: ContactType,
    overlap: f64,
    #[serde(rename = "fn")]
    fn_: f64,
    ft: f64,
}

/// Write `rows` as CSV (the header from the fields' names) to `path`, atomically: every table
/// bimix writes goes through here.
pub fn write_csv<T: Serialize>(path: &Path, rows: impl IntoIterator<Item = T>) -> Result<()> {
    let bad = |e: &dyn std::fmt::Display| BimixError::Input { what: path.display().to_string(), detail: e.to_string() };
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| bad(&e))?;
    }
    write_atomic(path, &w.into_inner().map_err(|e| bad(&e))?)
}

/// Read a CSV written by [`write_csv`] (the header naming the fields) into rows.
pub fn read_csv<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| input_err(path, e))?;
    r.deserialize().map(|x| x.map_err(|e| input_err(path, e))).collect()
}

/// A stage history (`bimix prepare --trace`): one row per convergence check, every stage.
pub fn write_trace(path: &Path, rows: &[crate::record::Probe]) -> Result<()> {
    write_csv(path, rows)
}

pub fn particle_rows(a: &Assembly) -> Vec<ParticleRow> {
    (0..a.pos.len())
        .map(|i| ParticleRow {
            id: i,
            kind: a.kind[i],
            radius: a.radius[i],
            x: a.pos[i][0],
            y: a.pos[i][1],
            z: if a.dim == 3 { Some(a.pos[i][2]) } else { None },
        })
        .collect()
}

/// The files and folders a `prepare` (and its follow-ups: a trace, a render, the shear tests of
/// the packing) leaves in a case folder.
const CASE_FILES: [&str; 8] = ["summary.json", "particles.csv", "contacts.csv", "particles.vtk", "scene.toml", "trace.csv", "render.png", "render.svg"];
const CASE_FOLDERS: [&str; 4] = ["shear_case1", "shear_case2", "shear_case3", "shear_case4"];

/// Remove an earlier case's outputs from `dir` (bimix's own files only, summary.json first, so that
/// the folder never looks finished with another case's summary); returns what it removed. A folder
/// without a scene.toml or summary.json holds no case and is left alone.
pub fn clear_case(dir: &Path) -> Result<Vec<String>> {
    if !dir.join("summary.json").exists() && !dir.join("scene.toml").exists() {
        return Ok(vec![]);
    }
    let mut removed = vec![];
    for f in CASE_FILES {
        let p = dir.join(f);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(|e| BimixError::io(&p, e))?;
            removed.push(f.to_string());
        }
    }
    for d in CASE_FOLDERS {
        let p = dir.join(d);
        if p.is_dir() {
            std::fs::remove_dir_all(&p).map_err(|e| BimixError::io(&p, e))?;
            removed.push(format!("{d}/"));
        }
    }
    Ok(removed)
}

/// Write every output of a prepared case into `dir`, each atomically; summary.json goes last, so
/// its presence marks a complete case. A write that fails (a full disk, a file-size limit) removes
/// what this case had written and says that the case is unfinished and will be computed again.
pub fn write_prepared(dir: &Path, p: &Prepared) -> Result<()> {
    write_prepared_files(dir, p).map_err(|e| {
        let cleared = clear_case(dir).map(|v| if v.is_empty() { "nothing of it was left".to_string() } else { format!("its partial files ({}) were removed", v.join(", ")) });
        let cleared = cleared.unwrap_or_else(|c| format!("and its partial files could not be removed ({c})"));
        BimixError::Input {
            what: format!("writing the case into {}", dir.display()),
            detail: format!("{e}. The case is unfinished (no summary.json): {cleared}; the same command (or a resumed sweep) computes it again once there is room"),
        }
    })
}

fn write_prepared_files(dir: &Path, p: &Prepared) -> Result<()> {
    let a = &p.assembly;
    write_atomic(&dir.join("scene.toml"), p.scene.to_toml().as_bytes())?;
    write_csv(&dir.join("particles.csv"), particle_rows(a))?;
    let contacts = a.contacts.iter().map(|c| ContactRow {
        i: c.i,
        j: c.j,
        kind: c.kind,
        overlap: c.overlap,
        fn_: c.fn_,
        ft: c.ft,
    });
    write_csv(&dir.join("contacts.csv"), contacts)?;
    write_atomic(&dir.join("particles.vtk"), polydata(a).as_bytes())?;
    let json = serde_json::to_string_pretty(&p.summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(())
}

fn input_err(path: &Path, detail: impl ToString) -> BimixError {
    BimixError::Input { what: path.display().to_string(), detail: detail.to_string() }
}

/// Read particles.csv, checking every row (kind known, radius positive, coordinates finite).
pub fn read_particles(path: &Path) -> Result<Vec<ParticleRow>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| input_err(path, e))?;
    let mut out = Vec::new();
    for (line, row) in r.deserialize::<ParticleRow>().enumerate() {
        let row = row.map_err(|e| input_err(path, format!("row {}: {e}", line + 1)))?;
        if !(row.radius.is_finite() && row.radius > 0.0) {
            return Err(input_err(path, format!("row {}: radius {} is not positive", line + 1, row.radius)));
        }
        if !(row.x.is_finite() && row.y.is_finite() && row.z.is_none_or(f64::is_finite)) {
            return Err(input_err(path, format!("row {}: a coordinate is not finite", line + 1)));
        }
        out.push(row);
    }
    Ok(out)
}

/// Read contacts.csv into records (kind checked).
pub fn read_contacts(path: &Path) -> Result<Vec<ContactRecord>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| input_err(path, e))?;
    let mut out = Vec::new();
    for (line, row) in r.deserialize::<ContactRow>().enumerate() {
        let row = row.map_err(|e| input_err(path, format!("row {}: {e}", line + 1)))?;
        out.push(ContactRecord { i: row.i, j: row.j, kind: row.kind, overlap: row.overlap, fn_: row.fn_, ft: row.ft });
    }
    Ok(out)
}

pub fn read_summary(path: &Path) -> Result<Summary> {
    let text = crate::atomic::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| input_err(path, e))
}

/// Write a shear test into `dir`: shear.csv (the series), the charts, summary.json last.
pub fn write_shear(dir: &Path, o: &crate::record::ShearOutcome) -> Result<()> {
    write_csv(&dir.join("shear.csv"), &o.rows)?;
    // Charts come with the harness (plotters); a library build writes the CSV and summary only.
    #[cfg(feature = "harness")]
    shear_charts(dir, o)?;
    let json = serde_json::to_string_pretty(&o.summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

/// Read a shear summary.json.
pub fn read_shear_summary(path: &Path) -> Result<crate::record::ShearSummary> {
    let text = crate::atomic::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| input_err(path, e))
}

/// tau/sigma and dilatancy against shear displacement (PNG and SVG).
#[cfg(feature = "harness")]
fn shear_charts(dir: &Path, o: &crate::record::ShearOutcome) -> Result<()> {
    use crate::plot::{Chart, Series};
    let m = &o.summary;
    let title = format!(
        "{}D alpha {} P {}% case {} (fLL {} fLS {} fSS {})",
        m.dim, m.alpha, m.p_percent, m.case, m.f_ll, m.f_ls, m.f_ss
    );
    let mm = |r: &crate::record::ShearRow| r.displacement_m * 1e3;
    Chart {
        title: title.clone(),
        x_label: "shear displacement (mm)".into(),
        y_label: "tau / sigma".into(),
        series: vec![Series { name: "tau / sigma".into(), points: o.rows.iter().map(|r| (mm(r), r.ratio, 0.0)).collect(), line: true, hollow: false }],
        hlines: vec![(m.phi_max_deg.to_radians().tan(), format!("peak: phi_max = {:.1} deg", m.phi_max_deg))],
        vlines: vec![],
        log_x: false,
        log_y: false,
        labels: vec![],
        ..Default::default()
    }
    .save(&dir.join("shear_ratio"))?;
    Chart {
        title,
        x_label: "shear displacement (mm)".into(),
        y_label: "top wall rise, dilatancy (mm)".into(),
        series: vec![Series { name: "dilatancy".into(), points: o.rows.iter().map(|r| (mm(r), r.dilatancy_m * 1e3, 0.0)).collect(), line: true, hollow: false }],
        hlines: vec![],
        vlines: vec![(m.displacement_at_peak_m * 1e3, "peak".into())],
        log_x: false,
        log_y: false,
        labels: vec![],
        ..Default::default()
    }
    .save(&dir.join("shear_dilatancy"))
}
