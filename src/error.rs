//! Errors: each says what went wrong, where, and what to change.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum BimixError {
    #[error("scene: {0}")]
    SceneParse(String),

    #[error("invalid `{field}` = {value}: {why}")]
    Invalid { field: String, value: String, why: String },

    #[error("unstable run at step {step}: {what}{}. {advice}", .particle.map(|p| format!(" (particle {p})")).unwrap_or_default())]
    Unstable { step: u64, particle: Option<usize>, cause: Instability, what: String, advice: String },

    #[error("{stage} did not converge within {steps} steps: {detail}. {advice}")]
    NotConverged { stage: String, steps: u64, detail: String, advice: String },

    #[error("{what}: {detail}")]
    Input { what: String, detail: String },

    #[error("external code `{code}`: {detail}")]
    External { code: String, detail: String },

    /// The caller asked to stop (Ctrl-C in Python): nothing half-written was left behind.
    #[error("interrupted during {stage} at step {step}")]
    Interrupted { stage: String, step: u64 },

    #[error("i/o on {path}: {source}")]
    Io { path: String, source: std::io::Error },
}

pub type Result<T> = std::result::Result<T, BimixError>;

impl BimixError {
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        BimixError::Io { path: path.as_ref().display().to_string(), source }
    }
    pub fn invalid(field: &str, value: impl ToString, why: &str) -> Self {
        BimixError::Invalid { field: field.into(), value: value.to_string(), why: why.into() }
    }
}

/// What stopped an unstable run, for a caller that reacts to one kind (the compression's density
/// fallback reacts to an overlap) without reading the message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Instability {
    /// A timestep past the stability estimate, refused before the run.
    Timestep,
    /// A position or velocity became NaN or infinite.
    NonFinite,
    /// A particle-particle overlap past guard.max_overlap_fraction.
    Overlap,
    /// A particle-wall overlap past it.
    WallOverlap,
    /// A particle faster than guard.max_speed.
    Speed,
    /// A wall servo that rings or cannot follow.
    Servo,
}
