//! Analysis of results: thresholds from curves, fits, tables side by side with the paper.

pub mod tables;
pub mod thresholds;
