//! C4 quintic splines through acceleration samples (DESIGN.md §1).
pub mod smoothing;
