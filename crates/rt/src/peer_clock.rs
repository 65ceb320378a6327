//! A free-running peer's clock, as the controller's end of a raw link sees it: the instant each
//! fresh measurement arrives, against dss's own sample grid.
//!
//! A Simulink Real-Time/Speedgoat or dSPACE target that free-runs at T (`[link] clock =
//! "target"`, docs/lab-links.md's arrangement 2) ticks on its own crystal: its period is
//! T·(1 + ε) with ε some tens of ppm, up to a few hundred. Its measurement of tick j arrives at
//! τ₀ + j·T·(1 + ε) + transit; against dss's grid t_k = t₀ + k·T that phase moves by ε·T every
//! sample (100 ppm at 1 kHz: 0.1 µs a sample, the whole period in 10 s), and once the target's
//! tick leaves the window between dss's command and its receive deadline every sample is late.
//!
//! [`ClockFollower`] measures that phase over windows of [`ClockFollower::WINDOW_S`] (at most
//! [`ClockFollower::MAX_WINDOW`] samples): the median arrival offset of each window against the
//! first window's. The median, because both tails are outliers: a wake-up of the target (or of
//! dss) that is late makes one answer late, and the target catching up after a stall answers
//! the *next* command at once, just after dss's instant. When following, it moves dss's sample
//! instants by the residual spread over the next window (at most [`ClockFollower::MAX_SLEW`],
//! 2000 ppm): the target's tick stays where the start put it, half a period after dss's
//! command, lagging by at most the drift of one window (50 µs at 500 ppm, 1 kHz). The drift ε is
//! the slope of the phase (the shift applied plus the residual) over the time measured; past
//! `link.max_drift_ppm`, once [`ClockFollower::MIN_MEASURED_S`] have been measured, the test
//! stops (the target's sample time is not the description's).
//!
//! Every sample costs a few integer operations, a window's end a selection over its (at most
//! 128) offsets in place; nothing allocates.
//!
//! # Reference
//! D. L. Mills, *Computer Network Time Synchronization*, 2nd ed., CRC Press, 2011, ch. 4 (the
//! phase-locked loop of a clock discipline, here with a window median as the phase detector).

use serde::Serialize;

/// The peer's clock as measured over a test (`summary.json`'s `link.peer_clock`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PeerClock {
    /// Whether dss moved its sample instants to follow the peer (`link.clock = "target"`).
    pub followed: bool,
    /// The peer's period against dss's, (T_peer − T)/T in ppm (positive: the peer is slower).
    pub drift_ppm: f64,
    /// How far dss moved its sample instants to follow (µs; positive: later).
    pub shift_us: f64,
    /// The median arrival of a fresh measurement after dss's sample instant, in the first
    /// window (µs): where the start put the peer's tick.
    pub phase_us: f64,
    /// The time over which the drift was measured (s).
    pub measured_s: f64,
    /// The bound (`link.max_drift_ppm`).
    pub max_drift_ppm: f64,
}

impl PeerClock {
    /// The drift measured long enough and beyond its bound: its ppm.
    pub fn exceeded(&self) -> Option<f64> {
        (self.measured_s >= ClockFollower::MIN_MEASURED_S
            && self.drift_ppm.abs() > self.max_drift_ppm)
            .then_some(self.drift_ppm)
    }
}

/// Measures a peer's clock against dss's grid and, when following, moves the grid with it.
#[derive(Clone, Copy, Debug)]
pub struct ClockFollower {
    follow: bool,
    max_drift_ppm: f64,
    period_ns: f64,
    window: u32,
    /// Fresh arrivals in the current window: their offsets (ns, shift removed).
    n: u32,
    offsets: [i64; Self::MAX_WINDOW],
    /// The first window's median offset.
    reference: Option<i64>,
    /// The sample at the end of the first window, and the latest window's.
    first_k: u64,
    last_k: u64,
    /// The phase at the end of the latest window: shift then plus residual (ns).
    phase: f64,
    /// The shift applied so far (ns) and per sample from now on.
    shift: f64,
    slew: f64,
}

impl ClockFollower {
    /// The window over which the median arrival is taken (s).
    pub const WINDOW_S: f64 = 0.1;
    /// The most samples in a window.
    pub const MAX_WINDOW: usize = 128;
    /// The largest slew dss applies to its grid (fraction: 2000 ppm).
    pub const MAX_SLEW: f64 = 2e-3;
    /// Residuals smaller than this are not followed (ns): noise of the arrival times.
    pub const DEADBAND_NS: i64 = 10_000;
    /// The drift is judged against its bound after this much measured time (s).
    pub const MIN_MEASURED_S: f64 = 1.0;

    /// A follower at sample time `ts` (s); `follow`: move dss's grid with the peer's clock.
    pub fn new(ts: f64, follow: bool, max_drift_ppm: f64) -> Self {
        Self {
            follow,
            max_drift_ppm,
            period_ns: ts * 1e9,
            window: ((Self::WINDOW_S / ts).round() as u32).clamp(10, Self::MAX_WINDOW as u32),
            n: 0,
            offsets: [0; Self::MAX_WINDOW],
            reference: None,
            first_k: 0,
            last_k: 0,
            phase: 0.0,
            shift: 0.0,
            slew: 0.0,
        }
    }

    /// How far dss's sample instants are moved (ns).
    pub fn shift_ns(&self) -> i64 {
        self.shift.round() as i64
    }

    /// Once per sample: the slew applied.
    pub fn advance(&mut self) {
        self.shift += self.slew;
    }

    /// A fresh measurement arrived `offset_ns` after dss's (shifted) instant of the command it
    /// answers, at sample `k`.
    pub fn arrival(&mut self, k: u64, offset_ns: i64) {
        self.offsets[self.n as usize] = offset_ns;
        self.n += 1;
        if self.n < self.window {
            return;
        }
        let w = &mut self.offsets[..self.n as usize];
        let mid = w.len() / 2;
        let median = *w.select_nth_unstable(mid).1;
        match self.reference {
            None => {
                self.reference = Some(median);
                self.first_k = k;
            }
            Some(r) => {
                let residual = median - r;
                self.phase = self.shift + residual as f64;
                if self.follow {
                    let max = Self::MAX_SLEW * self.period_ns;
                    self.slew = if residual.abs() > Self::DEADBAND_NS {
                        (residual as f64 / f64::from(self.window)).clamp(-max, max)
                    } else {
                        0.0
                    };
                }
            }
        }
        self.last_k = k;
        self.n = 0;
    }

    /// The clock as measured so far.
    pub fn report(&self) -> PeerClock {
        let measured_ns = (self.last_k - self.first_k) as f64 * self.period_ns;
        PeerClock {
            followed: self.follow,
            drift_ppm: if measured_ns > 0.0 {
                1e6 * self.phase / measured_ns
            } else {
                0.0
            },
            shift_us: 1e-3 * self.shift,
            phase_us: self.reference.map_or(f64::NAN, |r| 1e-3 * r as f64),
            measured_s: 1e-9 * measured_ns,
            max_drift_ppm: self.max_drift_ppm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ClockFollower;

    /// A peer 300 ppm slow, ticking with ±40 µs of jitter and one answer in ten an outlier (a
    /// late wake-up, 0.4 ms; or a catch-up tick just after dss's instant): followed, its tick
    /// stays within a window's drift of where it started, and the drift is measured to a few
    /// ppm.
    #[test]
    fn it_follows_a_slow_jittery_peer() {
        let ts = 1e-3;
        let mut f = ClockFollower::new(ts, true, 1000.0);
        let mut seed = 2016u64;
        let start_phase = 500_000.0;
        let mut worst = 0i64;
        for k in 1..5000u64 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let jitter = ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 80_000.0;
            let tick = start_phase + k as f64 * ts * 1e9 * 300e-6 + jitter;
            let offset = match k % 10 {
                3 => tick as i64 + 400_000,
                7 => 20_000 + f.shift_ns(),
                _ => tick as i64,
            } - f.shift_ns();
            if k > 200 && k % 10 != 3 && k % 10 != 7 {
                worst = worst.max((offset - start_phase as i64).abs());
            }
            f.arrival(k, offset);
            f.advance();
        }
        let r = f.report();
        assert!(worst < 120_000, "the tick wandered {worst} ns");
        assert!((r.drift_ppm - 300.0).abs() < 10.0, "{r:?}");
        assert!(r.exceeded().is_none());
    }

    /// A triggered peer (its answer a fixed time after the command, whatever the grid): nothing
    /// to follow, 0 ppm; a peer 3000 ppm fast exceeds a bound of 1000 ppm.
    #[test]
    fn a_triggered_peer_does_not_drift_and_a_wrong_rate_is_caught() {
        let mut f = ClockFollower::new(1e-3, true, 1000.0);
        for k in 1..3000u64 {
            f.arrival(k, 40_000 + (k % 7) as i64 * 1000);
            f.advance();
        }
        assert_eq!(f.shift_ns(), 0);
        assert!(f.report().drift_ppm.abs() < 1.0, "{:?}", f.report());
        let mut f = ClockFollower::new(1e-3, false, 1000.0);
        for k in 1..3000u64 {
            f.arrival(k, 500_000 - k as i64 * 3000);
        }
        let r = f.report();
        assert!((r.drift_ppm + 3000.0).abs() < 50.0, "{r:?}");
        assert!(r.exceeded().is_some());
    }
}
