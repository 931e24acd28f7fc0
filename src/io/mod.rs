//! Files: bimix's result schema (shared by every code), written atomically ([`crate::atomic`]).

pub mod results;
pub mod vtk;

pub use crate::atomic::{read_text, write_atomic};
pub use results::{clear_case, read_contacts, read_csv, read_particles, read_shear_summary, read_summary, write_csv, write_prepared, write_shear, write_trace, ParticleRow};
