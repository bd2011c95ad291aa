//! `input.wait: adaptive`: when the next input sample is due, so the input thread can sleep
//! through most of the period and poll only around the expected arrival. A robot's sensor
//! stream is periodic; a thread already awake when the sample lands saves the wake-up of a
//! sleeping one (tens of µs on a VM, docs/benchmarks.md#live-latency) at a fraction of the
//! core that `input.wait: spin` costs.
//!
//! The prediction never decides whether a sample is seen: the thread always waits on the
//! reader as well, so a sample outside the window is only as late as with `input.wait: block`.
//! Pure arithmetic on stamps (ns on one clock), no allocation.

/// Intervals kept for the period estimate (a power of two).
const RECENT: usize = 16;
/// Intervals needed before the first window.
const MIN_INTERVALS: usize = 8;
/// The window opens at least this long before the expected arrival …
const MIN_LEAD_NS: i64 = 20_000;
/// … and at most this long (a slow, irregular stream spins no longer than this per sample).
const MAX_LEAD_NS: i64 = 200_000;
/// Periods outside this range are not predicted (a stalled or bursty stream blocks).
const MIN_PERIOD_NS: i64 = 50_000;
const MAX_PERIOD_NS: i64 = 1_000_000_000;
/// The earlier timer start that covers a late timer wake-up is capped here.
const MAX_WAKE_ALLOWANCE_NS: i64 = 100_000;

/// Where to poll for the next sample: from `start_ns` (arm the timer for it) to `end_ns`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct SpinWindow {
    pub(super) start_ns: i64,
    pub(super) end_ns: i64,
}

/// The input stream's recent arrivals and how late the timer has been waking the thread.
#[derive(Clone, Debug)]
pub(super) struct ArrivalPredictor {
    intervals_ns: [i64; RECENT],
    count: usize,
    next: usize,
    last_arrival_ns: Option<i64>,
    /// Running mean of (woken − armed) of recent timer wake-ups.
    wake_allowance_ns: i64,
    scratch: [i64; RECENT],
}

impl ArrivalPredictor {
    pub(super) fn new() -> Self {
        Self {
            intervals_ns: [0; RECENT],
            count: 0,
            next: 0,
            last_arrival_ns: None,
            wake_allowance_ns: 0,
            scratch: [0; RECENT],
        }
    }

    /// A sample arrived at `arrival_ns` (RustDDS's receive stamp, so the thread's own wake-up
    /// delay does not shift the prediction). A stamp that is not after the previous one
    /// (a clock step) restarts the estimate.
    pub(super) fn record_arrival(&mut self, arrival_ns: i64) {
        if let Some(last) = self.last_arrival_ns {
            let interval = arrival_ns.saturating_sub(last);
            if interval <= 0 {
                self.count = 0;
            } else {
                self.intervals_ns[self.next] = interval;
                self.next = (self.next + 1) % RECENT;
                self.count = (self.count + 1).min(RECENT);
            }
        }
        self.last_arrival_ns = Some(arrival_ns);
    }

    /// The timer armed for `armed_ns` woke the thread at `woken_ns`: the next windows' timer
    /// starts earlier by the running mean of that delay.
    pub(super) fn record_timer_wake(&mut self, armed_ns: i64, woken_ns: i64) {
        let late = woken_ns
            .saturating_sub(armed_ns)
            .clamp(0, MAX_WAKE_ALLOWANCE_NS);
        self.wake_allowance_ns += (late - self.wake_allowance_ns) / 8;
    }

    /// The window around the next sample's expected arrival: the median recent interval after
    /// the last arrival, ± a lead of three median absolute deviations (at least 20 µs, at most
    /// 200 µs and an eighth of the period, so polling costs at most a quarter of the period).
    /// `None` until enough regular intervals have been seen.
    pub(super) fn window(&mut self) -> Option<SpinWindow> {
        let last = self.last_arrival_ns?;
        if self.count < MIN_INTERVALS {
            return None;
        }
        let recent = &mut self.scratch[..self.count];
        recent.copy_from_slice(&self.intervals_ns[..self.count]);
        let period = median(recent);
        if !(MIN_PERIOD_NS..=MAX_PERIOD_NS).contains(&period) {
            return None;
        }
        for interval in recent.iter_mut() {
            *interval = (*interval - period).abs();
        }
        let deviation = median(recent);
        let lead = deviation
            .saturating_mul(3)
            .clamp(MIN_LEAD_NS, MAX_LEAD_NS)
            .min(period / 8);
        let due = last.saturating_add(period);
        Some(SpinWindow {
            start_ns: due - lead - self.wake_allowance_ns,
            end_ns: due + lead,
        })
    }
}

/// The median of `values` (the mean of the middle two of an even count); reorders them.
fn median(values: &mut [i64]) -> i64 {
    if values.is_empty() {
        return 0;
    }
    let (count, middle) = (values.len(), values.len() / 2);
    let (below, &mut upper, _) = values.select_nth_unstable(middle);
    if count % 2 == 1 {
        return upper;
    }
    let lower = below.iter().copied().max().unwrap_or(upper);
    lower + (upper - lower) / 2
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fed(arrivals: impl IntoIterator<Item = i64>) -> ArrivalPredictor {
        let mut p = ArrivalPredictor::new();
        for a in arrivals {
            p.record_arrival(a);
        }
        p
    }

    #[test]
    fn no_window_before_enough_intervals() {
        let mut p = fed((0..MIN_INTERVALS as i64).map(|k| k * 1_000_000));
        assert_eq!(
            p.window(),
            None,
            "{} arrivals are {} intervals",
            MIN_INTERVALS,
            MIN_INTERVALS - 1
        );
        p.record_arrival(MIN_INTERVALS as i64 * 1_000_000);
        assert!(p.window().is_some());
    }

    #[test]
    fn regular_1_khz_stream_opens_the_minimum_lead_around_the_next_sample() {
        let mut p = fed((0..20).map(|k| k * 1_000_000));
        let w = p.window().unwrap();
        assert_eq!(w.start_ns, 20_000_000 - MIN_LEAD_NS);
        assert_eq!(w.end_ns, 20_000_000 + MIN_LEAD_NS);
    }

    #[test]
    fn jitter_widens_the_lead_up_to_an_eighth_of_the_period() {
        // ±10 µs alternating: intervals 0.98 and 1.02 ms, period 1 ms, deviation 20 µs → lead
        // 60 µs around the last arrival + 1 ms.
        let mut p = fed((0..20).map(|k| k * 1_000_000 + if k % 2 == 0 { 10_000 } else { -10_000 }));
        let w = p.window().unwrap();
        let due = 19 * 1_000_000 - 10_000 + 1_000_000;
        assert_eq!((w.start_ns, w.end_ns), (due - 60_000, due + 60_000));
        // ±40 µs: 3 × 80 µs is more than an eighth of the period (125 µs).
        let mut p = fed((0..20).map(|k| k * 1_000_000 + if k % 2 == 0 { 40_000 } else { -40_000 }));
        let w = p.window().unwrap();
        assert_eq!(w.end_ns - w.start_ns, 2 * 125_000);
        // At 10 kHz even the minimum lead (20 µs) is more than period / 8 = 12.5 µs: the cap
        // wins, the window is a quarter of the period.
        let mut fast = fed((0..20).map(|k| k * 100_000 + if k % 2 == 0 { 3_000 } else { -3_000 }));
        let w = fast.window().unwrap();
        assert_eq!(w.end_ns - w.start_ns, 2 * 12_500);
    }

    #[test]
    fn a_lost_sample_does_not_move_the_period() {
        // Every fifth sample missing: the median interval stays 1 ms.
        let arrivals: Vec<i64> = (0..40)
            .filter(|k| k % 5 != 4)
            .map(|k| k * 1_000_000)
            .collect();
        let last = *arrivals.last().unwrap();
        let w = fed(arrivals).window().unwrap();
        assert_eq!(w.end_ns, last + 1_000_000 + MIN_LEAD_NS);
    }

    #[test]
    fn a_clock_step_back_or_a_too_fast_stream_gives_no_window() {
        let mut p = fed((0..20).map(|k| k * 1_000_000));
        p.record_arrival(5_000_000);
        assert_eq!(p.window(), None, "a step back restarts the estimate");
        let mut burst = fed((0..20).map(|k| k * 10_000));
        assert_eq!(burst.window(), None, "100 kHz is not predicted");
    }

    #[test]
    fn late_timer_wake_ups_move_the_start_earlier_bounded() {
        let mut p = fed((0..20).map(|k| k * 1_000_000));
        let before = p.window().unwrap();
        for _ in 0..64 {
            p.record_timer_wake(0, 40_000);
        }
        let after = p.window().unwrap();
        assert_eq!(after.end_ns, before.end_ns);
        let earlier = before.start_ns - after.start_ns;
        assert!((35_000..=40_000).contains(&earlier), "{earlier}");
        for _ in 0..64 {
            p.record_timer_wake(0, 10_000_000);
        }
        let capped = before.start_ns - p.window().unwrap().start_ns;
        assert!(capped <= MAX_WAKE_ALLOWANCE_NS, "{capped}");
    }
}
