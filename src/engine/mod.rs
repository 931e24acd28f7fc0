//! The engine: state, neighbour search, contact force passes, integration, walls, guard.

pub mod forces;
pub mod guard;
pub mod integrate;
pub mod neighbour;
pub mod simulation;
pub mod state;
pub mod timestep;
pub mod walls;

pub use guard::Guard;
pub use simulation::{ContactRecord, Simulation};
pub use state::Particles;
pub use walls::{Servo, Wall};
