//! Pictures of a prepared assembly (the paper's Fig. 11): particles coloured by kind, large-large
//! contacts drawn as force chains whose width grows with the normal force. 3D assemblies are cut
//! by the vertical mid-plane (y = B / 2): each sphere the plane cuts is drawn as its section.
//! `bimix render --from DIR` writes DIR/render.png and .svg (or where --out says).

use crate::error::Result;
use crate::io::{read_contacts, read_particles, read_summary};
use crate::model::ContactType;
use crate::plot::Drawing;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const SMALL: RGBColor = RGBColor(200, 200, 200);
const LARGE: RGBColor = RGBColor(70, 130, 180);
const CHAIN: RGBColor = RGBColor(190, 30, 30);
const SIDE: u32 = 720;
const MARGIN: f64 = 20.0;
const TITLE: f64 = 44.0;

/// A disk to draw (a 2D particle or a 3D sphere's section), in metres.
struct Disk {
    x: f64,
    y: f64,
    r: f64,
    large: bool,
}

/// What a picture shows, read from a prepared folder.
pub struct Picture {
    disks: Vec<Option<Disk>>,
    /// Large-large contacts (i, j, normal force).
    chains: Vec<(usize, usize, f64)>,
    width: f64,
    height: f64,
    title: String,
}

impl Picture {
    /// Read particles.csv, contacts.csv, scene.toml and summary.json of a `prepare` folder.
    pub fn from_prepared(dir: &Path) -> Result<Picture> {
        let scene = crate::protocol::load::load_scene(dir)?;
        let summary = read_summary(&dir.join("summary.json"))?;
        let rows = read_particles(&dir.join("particles.csv"))?;
        let contacts = read_contacts(&dir.join("contacts.csv"))?;
        let width = scene.box_.width.value();
        let height = summary.sample_height_mm * 1e-3;
        let cut = 0.5 * width; // 3D: the plane y = B / 2
        let disks = rows
            .iter()
            .map(|p| {
                let large = p.kind == crate::model::Kind::Large;
                match (scene.dim, p.z) {
                    (3, Some(z)) => {
                        let d = p.y - cut;
                        (d.abs() < p.radius).then(|| Disk { x: p.x, y: z, r: (p.radius * p.radius - d * d).sqrt(), large })
                    }
                    _ => Some(Disk { x: p.x, y: p.y, r: p.radius, large }),
                }
            })
            .collect::<Vec<_>>();
        let chains = contacts
            .iter()
            .filter(|c| c.kind == ContactType::LL && c.fn_ > 0.0)
            .filter(|c| disks.get(c.i).is_some_and(|d| d.is_some()) && disks.get(c.j).is_some_and(|d| d.is_some()))
            .map(|c| (c.i, c.j, c.fn_))
            .collect();
        let slice = if scene.dim == 3 { ", section at y = B/2" } else { "" };
        let title = format!(
            "{}D alpha {}, P {} %{slice}: porosity {:.3}, ZL {:.2}",
            scene.dim, summary.alpha, summary.p_percent, summary.porosity, summary.zl
        );
        Ok(Picture { disks, chains, width, height, title })
    }

    /// Write STEM.png and STEM.svg.
    pub fn save(&self, stem: &Path) -> Result<()> {
        crate::plot::save_drawing(self, stem)
    }

    fn scale(&self) -> f64 {
        (SIDE as f64 - 2.0 * MARGIN) / self.width
    }


    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        area.fill(&WHITE)?;
        let s = self.scale();
        let (_, h) = self.size();
        let bottom = h as f64 - MARGIN;
        let px = |x: f64, y: f64| ((MARGIN + x * s).round() as i32, (bottom - y * s).round() as i32);
        // The box: floor, side walls, lid at the sample's height.
        let (x0, y0) = px(0.0, 0.0);
        let (x1, y1) = px(self.width, self.height);
        area.draw(&Rectangle::new([(x0, y1), (x1, y0)], ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 2 }))?;
        for d in self.disks.iter().flatten() {
            let colour = if d.large { LARGE } else { SMALL };
            let r = (d.r * s).max(1.0).round() as u32;
            area.draw(&Circle::new(px(d.x, d.y), r, colour.filled()))?;
            area.draw(&Circle::new(px(d.x, d.y), r, ShapeStyle { color: RGBColor(90, 90, 90).to_rgba(), filled: false, stroke_width: 1 }))?;
        }
        let f_max = self.chains.iter().map(|c| c.2).fold(0.0, f64::max);
        for &(i, j, f) in &self.chains {
            let (Some(a), Some(b)) = (&self.disks[i], &self.disks[j]) else { continue };
            let width = 1.0 + 5.0 * (f / f_max).sqrt();
            area.draw(&PathElement::new(vec![px(a.x, a.y), px(b.x, b.y)], ShapeStyle { color: CHAIN.to_rgba(), filled: false, stroke_width: width.round() as u32 }))?;
        }
        area.draw(&Text::new(self.title.clone(), (MARGIN as i32, 10), ("sans-serif", 18).into_font()))?;
        area.draw(&Text::new(
            "grey: small, blue: large, red: large-large contacts (width grows with the normal force)".to_string(),
            (MARGIN as i32, 30),
            ("sans-serif", 13).into_font(),
        ))?;
        Ok(())
    }
}

impl Drawing for Picture {
    const KIND: &'static str = "picture";
    fn size(&self) -> (u32, u32) {
        let h = (self.height * self.scale() + 2.0 * MARGIN + TITLE).ceil() as u32;
        (SIDE, h.max(200))
    }
    fn draw<DB: DrawingBackend>(&self, area: DrawingArea<DB, Shift>) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw_on(&area).map_err(|e| e.to_string())?;
        area.present().map_err(|e| e.to_string())
    }
}

/// `bimix render`: the picture of a prepared folder, written to STEM.png/.svg.
pub fn render(from: &Path, stem: &Path) -> Result<()> {
    Picture::from_prepared(from)?.save(stem)
}
