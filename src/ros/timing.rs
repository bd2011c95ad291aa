//! Where an input sample's time goes in the node: per-stage rings of recent durations, read as
//! p50/p99 for the diagnostics and the closing summary.

/// One stage of an input sample's way through the node.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSummary {
    pub name: &'static str,
    pub p50_us: f64,
    pub p99_us: f64,
}

/// Durations (ns) of the recent samples, for p50/p99.
#[derive(Clone)]
pub(super) struct TimingRing {
    values: Vec<u64>,
    next: usize,
}

impl TimingRing {
    pub(super) const CAPACITY: usize = 8192;

    pub(super) fn new() -> Self {
        Self {
            values: Vec::with_capacity(Self::CAPACITY),
            next: 0,
        }
    }

    pub(super) fn push(&mut self, ns: u64) {
        if self.values.len() < Self::CAPACITY {
            self.values.push(ns);
        } else {
            self.values[self.next] = ns;
        }
        self.next = (self.next + 1) % Self::CAPACITY;
    }

    /// Copies the values into `into` (reusing it): cheap under the lock, sorted after it.
    pub(super) fn copy_into(&self, into: &mut Vec<u64>) {
        into.clear();
        into.extend_from_slice(&self.values);
    }

    /// (p50, p99) in µs of the values copied by [`copy_into`](Self::copy_into); sorts them.
    pub(super) fn percentiles_us(values: &mut [u64]) -> (f64, f64) {
        if values.is_empty() {
            return (0.0, 0.0);
        }
        values.sort_unstable();
        let at = |q: f64| {
            let i = ((values.len() - 1) as f64 * q).round() as usize;
            values[i] as f64 / 1e3
        };
        (at(0.5), at(0.99))
    }
}

/// Per-sample stage times (ns) of the input path. `dds_receive`: the publisher's source
/// timestamp → RustDDS's event loop takes up the DATA message (its receive timestamp; wall
/// clock, both on this machine); `wake`: → the input path has the sample (the cache insert,
/// the reader's notification, the thread wake-up, `take`); `process`: the core; `publish`:
/// every output encoded and handed to DDS.
pub(super) struct Stages {
    pub(super) rings: [TimingRing; 4],
}

impl Stages {
    pub(super) const NAMES: [&'static str; 4] = ["dds_receive", "wake", "process", "publish"];
    pub(super) const DDS_RECEIVE: usize = 0;
    pub(super) const WAKE: usize = 1;
    pub(super) const PROCESS: usize = 2;
    pub(super) const PUBLISH: usize = 3;

    pub(super) fn new() -> Self {
        Self {
            rings: std::array::from_fn(|_| TimingRing::new()),
        }
    }

    /// p50/p99 of every stage (sorts copies: call outside the lock on a cloned `Stages`).
    pub(super) fn summary(&self) -> Vec<StageSummary> {
        let mut scratch = Vec::with_capacity(TimingRing::CAPACITY);
        Self::NAMES
            .iter()
            .zip(&self.rings)
            .map(|(name, ring)| {
                ring.copy_into(&mut scratch);
                let (p50_us, p99_us) = TimingRing::percentiles_us(&mut scratch);
                StageSummary {
                    name,
                    p50_us,
                    p99_us,
                }
            })
            .collect()
    }
}

/// Wall clock, ns since the Unix epoch (RustDDS's timestamps are on this clock).
pub(super) fn wall_clock_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}
