//! The model: what particles are made of and how two of them push on each other.
//!
//! `material` holds kinds, masses, stiffness rules and the per-contact-type friction table;
//! `contact_law` holds the force laws, each a small plug-in behind one trait (as LAMMPS pair styles).

pub mod contact_law;
pub mod material;

pub use contact_law::{ContactLaw, LinearCoulomb, NormalOnly, PairInput, PairOutput};
pub use material::{ContactModel, ContactType, FrictionTable, Kind, MassConvention, StiffnessRule};
