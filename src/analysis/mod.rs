//! Analysis of results: thresholds from curves, fits, tables side by side with the paper.

pub mod calibration;
pub mod shear_tables;
pub mod tables;
pub mod thresholds;
