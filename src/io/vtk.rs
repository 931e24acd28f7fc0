//! Legacy VTK polydata (ASCII): points with radius, kind (0 small, 1 large) and id; opens in
//! ParaView (use a Glyph filter scaled by radius).

use crate::model::Kind;
use crate::record::Assembly;
use std::fmt::Write;

pub fn polydata(a: &Assembly) -> String {
    let n = a.pos.len();
    let mut s = String::with_capacity(64 * n);
    let _ = writeln!(s, "# vtk DataFile Version 3.0\nbimix particles\nASCII\nDATASET POLYDATA\nPOINTS {n} double");
    for p in &a.pos {
        let _ = writeln!(s, "{:e} {:e} {:e}", p[0], p[1], p[2]);
    }
    let _ = writeln!(s, "VERTICES {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(s, "POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default");
    for r in &a.radius {
        let _ = writeln!(s, "{r:e}");
    }
    let _ = writeln!(s, "SCALARS kind int 1\nLOOKUP_TABLE default");
    for k in &a.kind {
        let _ = writeln!(s, "{}", (*k == Kind::Large) as i32);
    }
    let _ = writeln!(s, "SCALARS id int 1\nLOOKUP_TABLE default");
    for i in 0..n {
        let _ = writeln!(s, "{i}");
    }
    s
}
