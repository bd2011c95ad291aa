//! C4 quintic splines through acceleration samples (docs/design.md#the-acceleration-spline;
//! interpolation paper, eqs. (24)–(50)).
//!
//! q'' is a cubic spline through (or, smoothing, near) the samples (t_i, a_i); its second
//! derivative is the snap q'''' and its first the jerk q'''. q' and q are its running
//! integrals from q(t_0), q'(t_0), so q is a C4 quintic on each interval. The knot snaps
//! solve a tridiagonal system, in O(n): [`cubic`] solves it knot by knot, [`batch`] fits a
//! whole record, [`stream`] fits samples as they arrive into a ring buffer of settled
//! segments. [`segment`] evaluates pieces and converts between bases.
//!
//! Pure: no I/O, no clocks.

pub mod batch;
pub mod boundary;
pub mod cubic;
pub mod error;
pub mod position;
pub mod segment;
pub mod smoothed_stream;
pub mod smoothing;
pub mod stream;

pub use batch::{BatchConfig, QuinticSpline};
pub use boundary::EndCondition;
pub use cubic::{AccelerationSpline, CubicConfig, InterpolatingSpline};
pub use error::{SplineError, StreamError};
pub use segment::{Basis, Derivatives, Segment};
pub use smoothed_stream::SmoothedStream;
pub use stream::{QuinticStream, StreamConfig};
