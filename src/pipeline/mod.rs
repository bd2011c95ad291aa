//! Samples in, output messages out. Time comes from message stamps only, never from the wall
//! clock, so live and replayed runs give identical outputs.

pub mod validate;
