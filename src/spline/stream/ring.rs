//! The settled segments: [`SpanRef`] hands one out, `SpanRing` keeps them in a fixed-capacity
//! FIFO that never allocates after construction.

use super::config::S_PER_NS;
use crate::spline::segment::{Basis, LocalCoefficients, Segment};

/// One settled time interval with the local coefficients of every joint.
#[derive(Debug, Clone, Copy)]
pub struct SpanRef<'a> {
    /// Stamp of the segment start, ns.
    pub start_ns: i64,
    /// Length, ns.
    pub duration_ns: i64,
    /// Local coefficients (ascending powers of seconds since start), one per joint.
    pub coefficients: &'a [LocalCoefficients],
}

impl SpanRef<'_> {
    /// The segment of `joint` with times in seconds (start = start_ns · 1e-9; for display
    /// and export — evaluate through the stream for full stamp precision).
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

/// A fixed-capacity FIFO of spans (stamps + per-joint coefficients), allocation-free.
#[derive(Debug, Clone)]
pub(super) struct SpanRing {
    pub(super) joints: usize,
    pub(super) capacity: usize,
    pub(super) head: usize,
    pub(super) len: usize,
    pub(super) start_ns: Vec<i64>,
    pub(super) duration_ns: Vec<i64>,
    pub(super) coefficients: Vec<LocalCoefficients>,
}

impl SpanRing {
    pub(super) fn new(joints: usize, capacity: usize) -> Self {
        Self {
            joints,
            capacity,
            head: 0,
            len: 0,
            start_ns: vec![0; capacity],
            duration_ns: vec![0; capacity],
            coefficients: vec![[0.0; 6]; capacity * joints],
        }
    }

    pub(super) fn physical(&self, logical: usize) -> usize {
        (self.head + logical) % self.capacity
    }

    pub(super) fn get(&self, logical: usize) -> SpanRef<'_> {
        let p = self.physical(logical);
        SpanRef {
            start_ns: self.start_ns[p],
            duration_ns: self.duration_ns[p],
            coefficients: &self.coefficients[p * self.joints..(p + 1) * self.joints],
        }
    }

    /// Appends; when full, the oldest is overwritten and returned by slot to copy first.
    pub(super) fn push_slot(&mut self) -> usize {
        debug_assert!(self.len < self.capacity);
        let p = self.physical(self.len);
        self.len += 1;
        p
    }

    pub(super) fn pop_front_into(&mut self, other: &mut SpanRing) -> bool {
        if self.len == 0 || other.len == other.capacity {
            return false;
        }
        let from = self.head;
        let to = other.push_slot();
        other.start_ns[to] = self.start_ns[from];
        other.duration_ns[to] = self.duration_ns[from];
        let j = self.joints;
        other.coefficients[to * j..(to + 1) * j]
            .copy_from_slice(&self.coefficients[from * j..(from + 1) * j]);
        self.head = (self.head + 1) % self.capacity;
        self.len -= 1;
        true
    }

    pub(super) fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Logical index of the span holding `stamp_ns` (right-continuous at span boundaries).
    pub(super) fn find(&self, stamp_ns: i64) -> Option<usize> {
        let (mut low, mut high) = (0, self.len);
        while low < high {
            let mid = (low + high) / 2;
            if self.start_ns[self.physical(mid)] <= stamp_ns {
                low = mid + 1;
            } else {
                high = mid;
            }
        }
        let index = low.checked_sub(1)?;
        let p = self.physical(index);
        (stamp_ns <= self.start_ns[p] + self.duration_ns[p]).then_some(index)
    }
}
