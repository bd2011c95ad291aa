//! The emitted segments: a fixed-capacity FIFO of spans (stamps + per-joint local
//! coefficients), allocation-free after construction.

use super::super::segment::{Basis, LocalCoefficients, Segment};

/// Seconds per nanosecond.
const S_PER_NS: f64 = 1e-9;

/// One emitted time interval with the local coefficients of every joint. Final: the
/// estimator never changes it.
#[derive(Debug, Clone, Copy)]
pub struct Span<'a> {
    /// Stamp of the segment start, ns.
    pub start_ns: i64,
    /// Length, ns.
    pub duration_ns: i64,
    /// Local coefficients (ascending powers of seconds since the start), one per joint.
    pub coefficients: &'a [LocalCoefficients],
}

impl Span<'_> {
    /// The segment of `joint` with times in seconds (start = start_ns · 1e-9).
    pub fn segment(&self, joint: usize) -> Segment {
        let start = self.start_ns as f64 * S_PER_NS;
        Segment {
            start,
            end: start + self.duration_ns as f64 * S_PER_NS,
            coefficients: self.coefficients[joint],
            basis: Basis::Local,
        }
    }
}

/// Ring of the last `capacity` spans; the oldest is overwritten when full.
#[derive(Debug, Clone)]
pub struct SpanWindow {
    joints: usize,
    capacity: usize,
    start_ns: Vec<i64>,
    duration_ns: Vec<i64>,
    coefficients: Vec<LocalCoefficients>,
    /// Index of the oldest span.
    head: usize,
    len: usize,
}

impl SpanWindow {
    /// Storage for `capacity` spans of `joints` joints.
    pub fn new(joints: usize, capacity: usize) -> Self {
        Self {
            joints,
            capacity,
            start_ns: vec![0; capacity],
            duration_ns: vec![0; capacity],
            coefficients: vec![[0.0; 6]; capacity * joints],
            head: 0,
            len: 0,
        }
    }

    /// Spans held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no span is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends a span and returns its coefficient slots to fill.
    pub fn push(&mut self, start_ns: i64, duration_ns: i64) -> &mut [LocalCoefficients] {
        let slot = if self.len == self.capacity {
            let slot = self.head;
            self.head = (self.head + 1) % self.capacity;
            slot
        } else {
            self.len += 1;
            (self.head + self.len - 1) % self.capacity
        };
        self.start_ns[slot] = start_ns;
        self.duration_ns[slot] = duration_ns;
        &mut self.coefficients[slot * self.joints..(slot + 1) * self.joints]
    }

    /// The `index`-th span from the oldest.
    pub fn get(&self, index: usize) -> Option<Span<'_>> {
        (index < self.len).then(|| self.span_at(index))
    }

    /// The spans from the oldest.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = Span<'_>> + ExactSizeIterator {
        (0..self.len).map(|i| self.span_at(i))
    }

    /// The `index`-th span from the oldest; `index` < `len`.
    fn span_at(&self, index: usize) -> Span<'_> {
        let slot = (self.head + index) % self.capacity;
        Span {
            start_ns: self.start_ns[slot],
            duration_ns: self.duration_ns[slot],
            coefficients: &self.coefficients[slot * self.joints..(slot + 1) * self.joints],
        }
    }
}
