//! Files: atomic writes and bimix's result schema (shared by all three codes).

pub mod atomic;
pub mod results;
pub mod vtk;

pub use atomic::{read_text, write_atomic};
pub use results::{read_contacts, read_particles, read_shear_summary, read_summary, write_prepared, write_shear, write_trace, ParticleRow};
