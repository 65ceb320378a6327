//! Real time: the monotonic clock, absolute-deadline sleeping with a final spin, and
//! [`RealTimeClock`], the [`dss::clock::Clock`] of real-time tests.
//!
//! A sample's deadline is an absolute instant of `CLOCK_MONOTONIC` (origin + k·T, computed in
//! integer nanoseconds, so deadlines never drift). The loop sleeps with
//! `clock_nanosleep(TIMER_ABSTIME)` until `spin` before the deadline — an absolute sleep is immune
//! to the time spent computing, unlike a relative one — and busy-waits the rest, so that the
//! scheduler's wake-up latency (tens of µs on a VM) is hidden as long as it is below `spin`. The
//! *lateness* of a sample is the time between its deadline and the moment the loop really
//! proceeds; the *sleep latency* is how late the sleep itself returned (against deadline − spin),
//! the figure to size `spin` with.
//!
//! # Reference
//! IEEE Std 1003.1 (POSIX), `clock_nanosleep` with `TIMER_ABSTIME`; the "cyclictest" measurement
//! method of the Linux real-time community (Gleixner, T., *cyclictest*, rt-tests).

use std::sync::atomic::{AtomicBool, Ordering};

use dss::clock::Clock;

use crate::histogram::Histogram;

/// Now, on `CLOCK_MONOTONIC` (ns).
#[inline]
pub fn now_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

fn timespec(ns: i64) -> libc::timespec {
    libc::timespec {
        tv_sec: ns.div_euclid(1_000_000_000),
        tv_nsec: ns.rem_euclid(1_000_000_000),
    }
}

/// Sleep until the absolute instant `t_ns` of `CLOCK_MONOTONIC` (returns at once if it has passed;
/// resumes after signals).
pub fn sleep_until_ns(t_ns: i64) {
    let ts = timespec(t_ns);
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            return;
        }
    }
}

/// What a wait for a deadline measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Wake {
    /// How late the loop proceeded past the deadline (ns, ≥ 0).
    pub lateness_ns: i64,
    /// How late the sleep returned past deadline − spin (ns; ≤ 0 when no sleep was needed).
    pub sleep_latency_ns: i64,
    /// Whether the loop slept at all (false when the deadline was within `spin` or past).
    pub slept: bool,
}

/// Waits for absolute deadlines: sleep to `spin` before, then busy-wait.
#[derive(Clone, Copy, Debug)]
pub struct RealTimeClock {
    origin_ns: i64,
    spin_ns: i64,
    /// t = 0 is fixed by the first wait (see [`RealTimeClock::at_first_wait`]).
    pending: bool,
}

impl RealTimeClock {
    /// A clock whose t = 0 is now, busy-waiting the last `spin` seconds before each deadline.
    pub fn new(spin: f64) -> Self {
        Self::starting_at(now_ns(), spin)
    }

    /// A clock whose t = 0 is the monotonic instant `origin_ns`.
    pub fn starting_at(origin_ns: i64, spin: f64) -> Self {
        Self {
            origin_ns,
            spin_ns: (spin.max(0.0) * 1e9).round() as i64,
            pending: false,
        }
    }

    /// A clock whose t = 0 is the instant of its first [`Clock::wait_until`] call — for
    /// `dss::engine::run` with a [`crate::UdpRig`], which starts the rig (and so fixes the rig's
    /// t = 0) just before its first wait.
    pub fn at_first_wait(spin: f64) -> Self {
        Self {
            pending: true,
            ..Self::starting_at(0, spin)
        }
    }

    /// The monotonic instant of t = 0 (ns).
    pub fn origin_ns(&self) -> i64 {
        self.origin_ns
    }

    /// Wait until the absolute instant `deadline_ns`.
    #[inline]
    pub fn wait_until_ns(&self, deadline_ns: i64) -> Wake {
        let wake_at = deadline_ns - self.spin_ns;
        let mut slept = false;
        let mut sleep_latency_ns = 0;
        if now_ns() < wake_at {
            sleep_until_ns(wake_at);
            slept = true;
            sleep_latency_ns = now_ns() - wake_at;
        }
        let mut now = now_ns();
        while now < deadline_ns {
            std::hint::spin_loop();
            now = now_ns();
        }
        Wake {
            lateness_ns: now - deadline_ns,
            sleep_latency_ns,
            slept,
        }
    }

    /// Deadline of t seconds after the origin (ns).
    pub fn deadline_ns(&self, t: f64) -> i64 {
        self.origin_ns + (t * 1e9).round() as i64
    }
}

impl Clock for RealTimeClock {
    fn wait_until(&mut self, t: f64) -> f64 {
        if self.pending {
            self.pending = false;
            self.origin_ns = now_ns() - (t * 1e9).round() as i64;
        }
        self.wait_until_ns(self.deadline_ns(t)).lateness_ns as f64 * 1e-9
    }
    fn now(&self) -> f64 {
        (now_ns() - self.origin_ns) as f64 * 1e-9
    }
}

/// What [`probe`] measured.
#[derive(Clone, Debug)]
pub struct Probe {
    /// How late each deadline was reached ([`Wake::lateness_ns`]).
    pub lateness: Histogram,
    /// How late each sleep returned ([`Wake::sleep_latency_ns`], the samples that slept).
    pub sleep: Histogram,
    /// Samples waited for.
    pub samples: u64,
}

/// The machine's wake-up lateness as the loop sees it: wait for `samples` absolute deadlines
/// `period_ns` apart with a [`RealTimeClock`] spinning the last `spin` s, doing nothing else (the
/// cyclictest method), on the calling thread and with its scheduling. Returns early, with what
/// it has, when `stop` is set (checked once per sample).
pub fn probe(period_ns: i64, samples: u64, spin: f64, stop: &AtomicBool) -> Probe {
    // The first deadline one period away, so that the first wait is a real one.
    let clock = RealTimeClock::starting_at(now_ns() + period_ns, spin);
    let mut p = Probe {
        lateness: Histogram::new(),
        sleep: Histogram::new(),
        samples: 0,
    };
    for k in 0..samples {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let w = clock.wait_until_ns(clock.origin_ns() + k as i64 * period_ns);
        p.lateness.record(w.lateness_ns);
        if w.slept {
            p.sleep.record(w.sleep_latency_ns);
        }
        p.samples += 1;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_reached_never_early() {
        let mut c = RealTimeClock::new(200e-6);
        let mut prev = 0.0;
        for k in 1..=20 {
            let t = k as f64 * 1e-3;
            let late = c.wait_until(t);
            let now = c.now();
            assert!(late >= 0.0);
            assert!(now >= t, "woke at {now} for {t}");
            assert!(now >= prev);
            prev = now;
        }
        // A past deadline returns at once with its lateness.
        let w = c.wait_until_ns(c.origin_ns());
        assert!(!w.slept && w.lateness_ns >= 20_000_000);
    }

    #[test]
    fn the_probe_waits_every_deadline_and_stops_when_asked() {
        let stop = AtomicBool::new(false);
        let t0 = now_ns();
        let p = probe(1_000_000, 50, 100e-6, &stop);
        let elapsed = now_ns() - t0;
        assert_eq!(p.samples, 50);
        assert_eq!(p.lateness.count(), 50);
        // 50 deadlines 1 ms apart, the first 1 ms away: at least 50 ms.
        assert!(elapsed >= 50_000_000, "{elapsed} ns");
        stop.store(true, Ordering::Relaxed);
        let p = probe(1_000_000, 1000, 100e-6, &stop);
        assert_eq!(p.samples, 0);
    }
}
