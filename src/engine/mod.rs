//! The engine: state, neighbour search, contact force passes, integration, walls, guard.
//!
//! The per-chunk hot loops (the pair forces, the law of motion) are compiled twice: for the
//! baseline x86-64 and for its AVX2 level (AVX, AVX2, FMA, BMI1/2, LZCNT, POPCNT), and the
//! `multiversion` crate picks one at run time from the CPU's features, so one binary runs on
//! any x86-64 and uses the wider level where it exists. Both give the same bits: Rust never fuses a
//! multiply and an add unless asked (`mul_add`), so the clones differ in encoding, not in
//! arithmetic (tests/invariance.rs compares with a build that had no clones). The macro `hot::hot_loop!` marks them.
//! The frictionless pair pass, the hottest loop of a preparation, has its AVX2 form written by hand
//! for disks and spheres (`pair_avx2`, the same bits as the generic chunk, which its test checks).

pub mod awake;
pub mod fire;
pub mod forces;
pub mod frictionless;
pub mod guard;
mod hot;
pub mod integrate;
pub mod neighbour;
#[cfg(target_arch = "x86_64")]
pub mod pair_avx2;
pub mod simulation;
pub mod state;
pub mod timestep;
pub mod timing;
pub mod walls;

pub use awake::KeepAwake;
pub use fire::{Fire, FireParams};
pub use guard::Guard;
pub use simulation::{ContactRecord, Simulation};
pub use state::Particles;
pub use timing::StepTimes;
pub use walls::{Servo, Wall};
