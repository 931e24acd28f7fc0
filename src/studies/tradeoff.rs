//! The speed-accuracy chart (`bimix tradeoff`).
