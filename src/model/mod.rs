//! The model: what particles are made of and how two of them push on each other.
//!
//! `material` holds kinds, masses and the per-contact-type friction table; `law` holds the force
//! laws (linear, Hertz-Mindlin), each a small plug-in behind one trait (as LAMMPS pair styles).

pub mod law;
pub mod material;

pub use law::{ContactLaw, HertzMindlin, HertzNormal, Law, LinearCoulomb, NormalOnly, PairInput, PairNormal, PairOutput, StiffnessRule, WALL_RADIUS};
pub use material::{ContactModel, ContactType, FrictionTable, Kind, MassConvention};
