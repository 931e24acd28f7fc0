//! Measurement: porosity in a measurement circle / sphere and coordination numbers.

pub mod coordination;
pub mod porosity;
pub mod recount;

pub use coordination::{coordination, Coordination};
pub use porosity::{porosity_in_ball, MeasureBall};
