//! bimix: a DEM code and cross-code validation harness for binary granular mixtures.
//!
//! Architecture (one concept per module):
//! - [`dim`]: the dimension as a type (2D disks, 3D spheres) — one generic core;
//! - [`model`]: materials, friction per contact type, contact laws by name (linear, Hertz-Mindlin);
//! - [`engine`]: particle state, neighbour search, force passes, integration, walls, guard;
//! - [`mixture`]: binary mixture generation (Table 1 counts, random cloud);
//! - [`protocol`]: the paper's stages (deposit, compress, shear);
//! - [`record`]: what a run records (summary, measured assembly), below `protocol` and `io`;
//! - [`measure`]: porosity in a measurement ball, coordination numbers;
//! - [`scene`]: every parameter with units, as TOML;
//! - [`io`]: atomic writes and the result schema shared with the YADE / LIGGGHTS drivers;
//! - [`sweep`]: resumable sweeps over P and seeds, curves and charts;
//! - [`analysis`]: thresholds, fits, the paper's tables side by side; [`paper`]: its equations;
//! - [`plot`]: PNG/SVG charts; [`stats`]: seed spreads, Student quantiles, equivalence tests;
//! - [`gate`]: the regression gate (`bimix gate`): recorded distributions, the rule, JUnit.
//!
//! The modules above the protocol (sweeps, analysis, plots, reports, studies, the cross-check,
//! the gate, benchmarks, the command line) come with the default feature `harness`; without it
//! the library is the engine and the protocol with what they read and write.

// `!(x > 0.0)` is how the validation catches NaN along with the out-of-range values: on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(feature = "harness")]
pub mod analysis;
pub mod atomic;
#[cfg(feature = "harness")]
pub mod bench;
#[cfg(feature = "harness")]
pub mod cli;
pub mod code;
#[cfg(feature = "harness")]
pub mod crosscheck;
pub mod dim;
pub mod export;
pub mod engine;
pub mod error;
pub mod io;
pub mod measure;
pub mod mixture;
pub mod model;
pub mod paper;
#[cfg(feature = "harness")]
pub mod plot;
pub mod protocol;
pub mod quantity;
pub mod record;
#[cfg(feature = "harness")]
pub mod report;
pub mod scene;
pub mod stats;
#[cfg(feature = "harness")]
pub mod studies;
#[cfg(feature = "harness")]
pub mod gate;
#[cfg(feature = "harness")]
pub mod sweep;

pub use error::{BimixError, Result};

#[cfg(feature = "python")]
mod python;
