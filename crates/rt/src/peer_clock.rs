//! A peer's clock against dss's sample grid, from the kernel receive times of its periodic
//! datagrams — the one clock follower of both ends of a link.
//!
//! * **The controller's end of a raw link** ([`crate::links::raw`], `[link] clock = "target"`,
//!   docs/lab-links.md's arrangement 2): a Simulink Real-Time/Speedgoat or dSPACE target that
//!   free-runs at T ticks on its own crystal, its period T·(1 + ε) with ε some tens of ppm, up
//!   to a few hundred. Its measurement of tick j arrives at τ₀ + j·T·(1 + ε) + transit; against
//!   dss's grid t_k = t₀ + k·T that phase moves by ε·T every sample (100 ppm at 1 kHz: the whole
//!   period in 10 s), and once the tick leaves the window between dss's command and its receive
//!   deadline every sample is late. dss moves its sample instants to keep the tick where the
//!   start put it.
//! * **The rig's end of dss's protocol** ([`crate::server`], `dss rig serve`): the rig's ticks
//!   follow the arrival of the controller's commands, so that two machines' crystals drifting
//!   apart do not slide the commands past the ticks.
//!
//! # The measurement
//! Each arrival is the kernel's receive time ([`crate::rx_time`]), not the time the loop read
//! it: a late wake-up of the reading loop does not move it. Its *offset* is the arrival less the
//! nominal (unshifted) grid instant it answers. Over windows of [`ClockFollower::WINDOW_S`] (at
//! most [`ClockFollower::MAX_WINDOW`] samples) an arrival is *clean* unless
//! * the loop that sent what it answers was late ([`Arrival::loop_late`]: past a quarter of a
//!   period, the peer may have ticked before the command came),
//! * it follows a missed sample ([`Arrival::after_gap`]: a peer that stalled answers the newer
//!   command at once when it wakes, early against the grid), or
//! * it came within a quarter of a period of the previous one (a burst: a peer catching up).
//!
//! A window is **rejected** when fewer than half of its samples are clean arrivals, when more
//! than a quarter of them were late on dss's side, or when it held a burst. Of a clean window the
//! follower keeps one point: the [`FollowerSpec::quantile`] of its clean offsets (a low one: a
//! late tick of either side only delays an arrival, never advances it). The drift ε is the
//! **Theil–Sen slope** of the last [`ClockFollower::MAX_POINTS`] such points (the median of the
//! slopes of all their pairs: a point in three or four may be an outlier without moving it).
//!
//! # Following
//! When following, the grid is moved by a slew per sample: the drift estimate (feed-forward, once
//! [`ClockFollower::MIN_FIT_POINTS`] points span [`ClockFollower::MIN_FIT_S`]) plus the phase error
//! of the latest clean window spread over the next window (beyond
//! [`FollowerSpec::deadband_ns`]), clamped to [`FollowerSpec::max_slew`]. The peer's tick stays
//! where the first clean window put it. Past `max_drift_ppm`, once [`ClockFollower::MIN_MEASURED_S`]
//! have been fitted, the test stops (the target's sample time is not the description's).
//!
//! Every sample costs a few integer operations; a window's end two selections over its (at most
//! 128) offsets and one over the (at most 2016) slopes of its points' pairs, in place; nothing
//! allocates.
//!
//! # Reference
//! D. L. Mills, *Computer Network Time Synchronization*, 2nd ed., CRC Press, 2011, ch. 4 (a clock
//! discipline's phase-locked loop); P. K. Sen, "Estimates of the regression coefficient based on
//! Kendall's tau", *J. Amer. Statist. Assoc.* 63 (1968) 1379–1389 (the Theil–Sen slope).

use serde::Serialize;

/// The peer's clock as measured over a test (`summary.json`'s `link.peer_clock`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PeerClock {
    /// Whether dss moved its sample instants to follow the peer (`link.clock = "target"`).
    pub followed: bool,
    /// The peer's period against dss's, (T_peer − T)/T in ppm (positive: the peer is slower):
    /// the Theil–Sen slope of the clean windows' arrival phases.
    pub drift_ppm: f64,
    /// How far dss moved its sample instants to follow (µs; positive: later).
    pub shift_us: f64,
    /// The first clean window's arrival of a fresh measurement after dss's sample instant
    /// (µs): where the start put the peer's tick.
    pub phase_us: f64,
    /// The time spanned by the clean windows the drift was fitted to (s).
    pub measured_s: f64,
    /// The median distance of those windows' phases from the fitted line (µs).
    pub fit_spread_us: f64,
    /// Clean windows (the fit's points, the last [`ClockFollower::MAX_POINTS`] of them kept).
    pub windows_used: u32,
    /// Windows rejected: dss's loop late, a burst of the peer's datagrams, too few clean
    /// arrivals.
    pub windows_rejected: u32,
    /// Of those: more than a quarter of the window's commands late on dss's side.
    pub rejected_loop_late: u32,
    /// Of those: a burst of the peer's datagrams.
    pub rejected_burst: u32,
    /// Where the arrival times came from: `kernel` (`SO_TIMESTAMPNS`), `read` (the loop's read
    /// time: the kernel gave no stamp), or `kernel+read`.
    pub timestamps: &'static str,
    /// Arrivals timed by their read time.
    pub read_timestamps: u64,
    /// The bound (`link.max_drift_ppm`).
    pub max_drift_ppm: f64,
}

impl PeerClock {
    /// The drift measured long enough and beyond its bound: its ppm.
    pub fn exceeded(&self) -> Option<f64> {
        (self.measured_s >= ClockFollower::MIN_MEASURED_S
            && self.windows_used >= ClockFollower::MIN_FIT_POINTS
            && self.drift_ppm.abs() > self.max_drift_ppm)
            .then_some(self.drift_ppm)
    }
}

/// How a follower follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerSpec {
    /// The sample time T (s).
    pub ts: f64,
    /// Move the grid with the peer's clock (false: measure only).
    pub follow: bool,
    /// The bound on the drift (ppm) reported by [`PeerClock::exceeded`].
    pub max_drift_ppm: f64,
    /// The largest slew of the grid (fraction).
    pub max_slew: f64,
    /// Phase errors smaller than this are not corrected (ns).
    pub deadband_ns: i64,
    /// The quantile of a window's clean offsets taken as its phase (0: the minimum).
    pub quantile: f64,
    /// The phase to hold (ns after the nominal instant; None: where the first clean window
    /// found it).
    pub hold_phase_ns: Option<i64>,
}

impl FollowerSpec {
    /// The controller following a free-running raw target: slews up to 2000 ppm, a 10 µs
    /// deadband, a window's phase its clean arrivals' 25 % quantile, the tick held half a
    /// period after dss's command (where the start aims it: a stall of either side at the
    /// start exchange would otherwise leave it near the receive deadline for the whole test).
    pub fn target(ts: f64, follow: bool, max_drift_ppm: f64) -> Self {
        Self {
            ts,
            follow,
            max_drift_ppm,
            max_slew: 2e-3,
            deadband_ns: 10_000,
            quantile: 0.25,
            hold_phase_ns: Some((0.5 * ts * 1e9).round() as i64),
        }
    }

    /// The rig server following the controller's commands: slews up to 100 ppm, a 20 µs
    /// deadband, a window's phase its earliest clean command.
    pub fn rig(ts: f64) -> Self {
        Self {
            ts,
            follow: true,
            max_drift_ppm: f64::INFINITY,
            max_slew: 1e-4,
            deadband_ns: 20_000,
            quantile: 0.0,
            hold_phase_ns: None,
        }
    }
}

/// One arrival of the peer's periodic datagram.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Arrival {
    /// When it arrived less the nominal (unshifted) grid instant it answers (ns).
    pub offset_ns: i64,
    /// When it arrived (monotonic ns), to tell a burst.
    pub at_ns: i64,
    /// The loop that sent what it answers was late (past a quarter of a period).
    pub loop_late: bool,
    /// The sample before it had no fresh arrival.
    pub after_gap: bool,
    /// Its time is the read time, not the kernel's stamp.
    pub read_time: bool,
}

/// Measures a peer's clock against dss's grid and, when following, moves the grid with it.
#[derive(Clone, Debug)]
pub struct ClockFollower {
    spec: FollowerSpec,
    period_ns: f64,
    window: u32,
    /// Samples in the current window, its clean arrivals (offsets less the shift at their
    /// time, and as they are), those late on dss's side, the bursts.
    seen: u32,
    n: u32,
    rel: [i64; Self::MAX_WINDOW],
    abs: [i64; Self::MAX_WINDOW],
    late: u32,
    bursts: u32,
    last_at: Option<i64>,
    /// The first clean window's phase (relative to the shifted grid).
    reference: Option<i64>,
    /// The clean windows' points (sample, absolute phase ns), a ring.
    pts: [(f64, f64); Self::MAX_POINTS],
    npts: usize,
    head: usize,
    slopes: [f64; Self::MAX_POINTS * (Self::MAX_POINTS - 1) / 2],
    drift: f64,
    spread: f64,
    span: f64,
    used: u32,
    rejected: u32,
    rejected_late: u32,
    rejected_burst: u32,
    kernel: u64,
    read: u64,
    /// The shift applied so far (ns) and per sample from now on.
    shift: f64,
    slew: f64,
}

impl ClockFollower {
    /// The window over which the arrivals are judged (s).
    pub const WINDOW_S: f64 = 0.1;
    /// The most samples in a window.
    pub const MAX_WINDOW: usize = 128;
    /// The clean windows the drift is fitted to (the latest).
    pub const MAX_POINTS: usize = 64;
    /// The drift is fed forward once this many clean windows …
    pub const MIN_FIT_POINTS: u32 = 5;
    /// … span this long (s).
    pub const MIN_FIT_S: f64 = 0.3;
    /// The drift is judged against its bound after this much fitted time (s).
    pub const MIN_MEASURED_S: f64 = 1.0;

    /// A follower as `spec` says.
    pub fn new(spec: FollowerSpec) -> Self {
        Self {
            period_ns: spec.ts * 1e9,
            window: ((Self::WINDOW_S / spec.ts).round() as u32).clamp(10, Self::MAX_WINDOW as u32),
            spec,
            seen: 0,
            n: 0,
            rel: [0; Self::MAX_WINDOW],
            abs: [0; Self::MAX_WINDOW],
            late: 0,
            bursts: 0,
            last_at: None,
            reference: None,
            pts: [(0.0, 0.0); Self::MAX_POINTS],
            npts: 0,
            head: 0,
            slopes: [0.0; Self::MAX_POINTS * (Self::MAX_POINTS - 1) / 2],
            drift: 0.0,
            spread: f64::NAN,
            span: 0.0,
            used: 0,
            rejected: 0,
            rejected_late: 0,
            rejected_burst: 0,
            kernel: 0,
            read: 0,
            shift: 0.0,
            slew: 0.0,
        }
    }

    /// How far the grid is moved (ns).
    pub fn shift_ns(&self) -> i64 {
        self.shift.round() as i64
    }

    /// The drift measured so far (ns per sample).
    pub fn drift_ns_per_sample(&self) -> f64 {
        self.drift
    }

    /// An arrival of the current sample (at most one a sample counts).
    pub fn arrival(&mut self, a: Arrival) {
        if a.read_time {
            self.read += 1;
        } else {
            self.kernel += 1;
        }
        let burst = self
            .last_at
            .is_some_and(|p| ((a.at_ns - p) as f64) < 0.25 * self.period_ns);
        self.last_at = Some(a.at_ns);
        if burst {
            self.bursts += 1;
        }
        if a.loop_late {
            self.late += 1;
        }
        if burst || a.loop_late || a.after_gap || self.n as usize >= Self::MAX_WINDOW {
            return;
        }
        let shift = self.shift_ns();
        self.rel[self.n as usize] = a.offset_ns - shift;
        self.abs[self.n as usize] = a.offset_ns;
        self.n += 1;
    }

    /// The loop's side was late at this sample without an arrival to show it.
    pub fn loop_late(&mut self) {
        self.late += 1;
    }

    /// Once per sample, after its arrival (if any) at sample `k`: the slew applied; at a
    /// window's end, its verdict.
    pub fn sample(&mut self, k: u64) {
        self.shift += self.slew;
        self.seen += 1;
        if self.seen < self.window {
            return;
        }
        let late = self.late * 4 > self.window;
        let clean = self.n >= self.window / 2 && !late && self.bursts == 0;
        if late {
            self.rejected_late += 1;
        } else if self.bursts > 0 {
            self.rejected_burst += 1;
        }
        if clean {
            self.close_clean(k);
        } else {
            self.rejected += 1;
            // A phase error is corrected over one window only: after a rejected one the grid
            // moves with the fitted drift alone.
            if self.spec.follow && self.reference.is_some() {
                self.slew = self.feed_forward();
            }
        }
        self.seen = 0;
        self.n = 0;
        self.late = 0;
        self.bursts = 0;
    }

    fn quantile(&self, w: &mut [i64]) -> i64 {
        let i = ((w.len() - 1) as f64 * self.spec.quantile).round() as usize;
        *w.select_nth_unstable(i).1
    }

    fn close_clean(&mut self, k: u64) {
        let n = self.n as usize;
        let mut rel = self.rel;
        let mut abs = self.abs;
        let phase_rel = self.quantile(&mut rel[..n]);
        let phase_abs = self.quantile(&mut abs[..n]);
        self.used += 1;
        let at = k as f64 - 0.5 * f64::from(self.window);
        self.pts[self.head] = (at, phase_abs as f64);
        self.head = (self.head + 1) % Self::MAX_POINTS;
        self.npts = (self.npts + 1).min(Self::MAX_POINTS);
        self.fit();
        let first = *self.reference.get_or_insert(phase_rel);
        let Some(reference) = self.spec.hold_phase_ns.or((self.used > 1).then_some(first)) else {
            return;
        };
        if !self.spec.follow {
            return;
        }
        let error = phase_rel - reference;
        let mut slew = self.feed_forward();
        if error.abs() > self.spec.deadband_ns {
            slew += error as f64 / f64::from(self.window);
        }
        let max = self.spec.max_slew * self.period_ns;
        self.slew = slew.clamp(-max, max);
    }

    /// The slew of the fitted drift alone (ns per sample; 0 until the fit has enough points).
    fn feed_forward(&self) -> f64 {
        let max = self.spec.max_slew * self.period_ns;
        if self.npts >= Self::MIN_FIT_POINTS as usize && self.span * self.spec.ts >= Self::MIN_FIT_S
        {
            self.drift.clamp(-max, max)
        } else {
            0.0
        }
    }

    /// The Theil–Sen line through the points kept: its slope, the span, the spread.
    fn fit(&mut self) {
        let pts = &self.pts[..self.npts];
        let mut m = 0;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, a) in pts.iter().enumerate() {
            lo = lo.min(a.0);
            hi = hi.max(a.0);
            for b in &pts[i + 1..] {
                if b.0 != a.0 {
                    self.slopes[m] = (b.1 - a.1) / (b.0 - a.0);
                    m += 1;
                }
            }
        }
        self.span = (hi - lo).max(0.0);
        if m == 0 {
            return;
        }
        self.drift = median(&mut self.slopes[..m]);
        // The intercept: the median of the points less the slope's line; the spread: the
        // median distance from it.
        let mut r = [0.0; Self::MAX_POINTS];
        for (o, p) in r.iter_mut().zip(pts) {
            *o = p.1 - self.drift * p.0;
        }
        let c = median(&mut r[..pts.len()]);
        for (o, p) in r.iter_mut().zip(pts) {
            *o = (p.1 - self.drift * p.0 - c).abs();
        }
        self.spread = median(&mut r[..pts.len()]);
    }

    /// The clock as measured so far.
    pub fn report(&self) -> PeerClock {
        PeerClock {
            followed: self.spec.follow,
            drift_ppm: 1e6 * self.drift / self.period_ns,
            shift_us: 1e-3 * self.shift,
            phase_us: self.reference.map_or(f64::NAN, |r| 1e-3 * r as f64),
            measured_s: self.span * self.spec.ts,
            fit_spread_us: 1e-3 * self.spread,
            windows_used: self.used,
            windows_rejected: self.rejected,
            rejected_loop_late: self.rejected_late,
            rejected_burst: self.rejected_burst,
            timestamps: match (self.kernel, self.read) {
                (_, 0) => "kernel",
                (0, _) => "read",
                _ => "kernel+read",
            },
            read_timestamps: self.read,
            max_drift_ppm: self.spec.max_drift_ppm,
        }
    }
}

/// The median of `v` (the upper one of an even count), reordering it.
fn median(v: &mut [f64]) -> f64 {
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pseudo-random in [0, 1).
    fn rand(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A peer 300 ppm slow, its ticks late by up to 40 µs (its wake-ups), one answer in ten
    /// late by 0.4 ms (a stall), and every 50th sample a stall of the peer past dss's next
    /// instant (missed, then the catch-up answered early) — followed, its tick stays within a
    /// few µs of where it started after the fit takes over, and the drift is measured to a
    /// few ppm.
    #[test]
    fn it_follows_a_slow_jittery_peer() {
        let ts = 1e-3;
        let mut f = ClockFollower::new(FollowerSpec::target(ts, true, 1000.0));
        let mut seed = 2016u64;
        let start = 500_000.0;
        let mut worst = 0i64;
        let mut gap = false;
        for k in 1..5000u64 {
            let tick = start + k as f64 * 1e6 * 300e-6 + 40_000.0 * rand(&mut seed);
            let at = k as i64 * 1_000_000 + tick as i64;
            match k % 50 {
                0 => gap = true,
                _ => {
                    let (offset, after_gap) = match (k % 10, gap) {
                        (_, true) => (20_000 + f.shift_ns(), true),
                        (3, _) => (tick as i64 + 400_000, false),
                        _ => (tick as i64, false),
                    };
                    f.arrival(Arrival {
                        offset_ns: offset,
                        at_ns: at,
                        after_gap,
                        ..Arrival::default()
                    });
                    gap = false;
                    if k > 1000 && k % 10 != 3 && !after_gap {
                        worst = worst.max((offset - f.shift_ns() - start as i64).abs());
                    }
                }
            }
            f.sample(k);
        }
        let r = f.report();
        assert!(worst < 60_000, "the tick wandered {worst} ns");
        assert!((r.drift_ppm - 300.0).abs() < 3.0, "{r:?}");
        assert!(r.exceeded().is_none());
        assert_eq!(r.windows_rejected, 0, "{r:?}");
        assert_eq!(r.timestamps, "kernel");
    }

    /// Windows with a late loop or a burst are rejected and do not bias the fit.
    #[test]
    fn late_and_bursty_windows_are_rejected() {
        let mut f = ClockFollower::new(FollowerSpec::target(1e-3, false, 1000.0));
        for k in 1..3000u64 {
            let bad_window = (k / 100) % 3 == 1;
            let late = bad_window && k % 3 == 0;
            // In the bad windows the arrivals look 300 µs late.
            let offset = 400_000 + if bad_window { 300_000 } else { 0 } - (k as i64) * 100;
            f.arrival(Arrival {
                offset_ns: offset,
                at_ns: k as i64 * 1_000_000 + offset,
                loop_late: late,
                after_gap: false,
                read_time: true,
            });
            f.sample(k);
        }
        let r = f.report();
        assert_eq!(r.windows_rejected, 10, "{r:?}");
        assert_eq!(r.rejected_loop_late, 10, "{r:?}");
        assert_eq!(r.windows_used, 19, "{r:?}");
        assert!((r.drift_ppm + 100.0).abs() < 2.0, "{r:?}");
        assert_eq!(r.timestamps, "read");
        // A burst: two arrivals 0.1 ms apart rejects its window.
        let mut f = ClockFollower::new(FollowerSpec::target(1e-3, false, 1000.0));
        for k in 1..=100u64 {
            let at = if k == 50 {
                49 * 1_000_000 + 100_000
            } else {
                k as i64 * 1_000_000
            };
            f.arrival(Arrival {
                offset_ns: 0,
                at_ns: at,
                ..Arrival::default()
            });
            f.sample(k);
        }
        assert_eq!(f.report().windows_rejected, 1);
        assert_eq!(f.report().rejected_burst, 1);
    }

    /// A triggered peer (its answer a fixed time after the command, whatever the grid):
    /// measured, 0 ppm; followed as if it free-ran (a misconfiguration), its answer cannot be
    /// moved to half a period and the follower's own slew is read as a drift beyond the bound.
    /// A peer 3000 ppm fast exceeds a bound of 1000 ppm.
    #[test]
    fn a_triggered_peer_does_not_drift_and_a_wrong_rate_is_caught() {
        for follow in [false, true] {
            let mut f = ClockFollower::new(FollowerSpec::target(1e-3, follow, 1000.0));
            for k in 1..3000u64 {
                let offset = 40_000 + (k % 7) as i64 * 1000 + f.shift_ns();
                f.arrival(Arrival {
                    offset_ns: offset,
                    at_ns: k as i64 * 1_000_000 + offset,
                    ..Arrival::default()
                });
                f.sample(k);
            }
            let r = f.report();
            if follow {
                assert!(r.exceeded().is_some(), "{r:?}");
            } else {
                assert_eq!(f.shift_ns(), 0);
                assert!(r.drift_ppm.abs() < 1.0, "{r:?}");
            }
        }
        let mut f = ClockFollower::new(FollowerSpec::target(1e-3, false, 1000.0));
        for k in 1..3000u64 {
            let offset = 500_000 - k as i64 * 3000;
            f.arrival(Arrival {
                offset_ns: offset,
                at_ns: k as i64 * 1_000_000 + offset,
                ..Arrival::default()
            });
            f.sample(k);
        }
        let r = f.report();
        assert!((r.drift_ppm + 3000.0).abs() < 1.0, "{r:?}");
        assert!(r.exceeded().is_some());
    }
}
