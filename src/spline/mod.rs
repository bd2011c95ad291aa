//! C4 quintic splines through acceleration samples (DESIGN.md §1).
