//! The real-time loop (its own thread) as a small state machine.
//!
//! ```text
//!          start ok                 stop condition / last sample
//!   ──► Test ─────────────────────────────────────► Stopping ──► Done
//!       │ per sample: checks → Stepper → u[k]        │ per sample: the ramp's u[k]
//!       │                                            │ to the safe position, held
//!       └── start failed / Ctrl-C before start ──────┴────────────► Done (session closed)
//! ```
//!
//! Every sample, whatever the phase: wait for the deadline t_k ([`RealTimeClock`]), run the
//! phase's step, log the row (the test's channels, then the loop's timing and the link's
//! counters: [`super::EXTRA`]), take the measurement of t_{k+1}. The row goes into the lock-free
//! ring to the logging thread — which is also where an observer of the rows (their `phase` and
//! `interlock` columns included) can watch the test without touching the loop
//! ([`super::log::RowObserver`]). Nothing here allocates or locks after the start.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use dss::config::DivergenceLimits;
use dss::controller::Controller;
use dss::engine::{Stepper, ch};
use dss::outcome::TrackingFigure;
use dss_rig::{Measurement, RigStatus};
use dss_structure::RealTimeStructure;

use super::outcome::{End, end_outcome};
use crate::clock::{RealTimeClock, Wake, now_ns};
use crate::config::RtSettings;
use crate::histogram::Histogram;
use crate::links::LabLink;
use crate::ramp::Ramp;
use crate::safety::{Interlock, Safety};
use crate::sched::{self, ThreadReport};
use crate::summary::StopReport;
use crate::udp_rig::Reception;

/// What the loop hands back.
pub(crate) struct LoopOutput {
    pub thread: ThreadReport,
    pub end: End,
    pub stopped_at_s: Option<f64>,
    pub test_samples: u64,
    pub samples: u64,
    pub lateness: Histogram,
    pub sleep: Histogram,
    pub compute: Histogram,
    pub budget_s: f64,
    pub missed_deadlines: u64,
    pub overruns: u64,
    pub rig_deadline_misses: u64,
    pub overflows: u64,
    pub stop: Option<StopReport>,
    pub allocations: Option<u64>,
    pub wall_time_s: f64,
    pub tracking: TrackingFigure,
}

/// What the loop works with.
pub(crate) struct LoopInput<'a> {
    pub numerical: &'a mut dyn RealTimeStructure,
    pub controller: &'a mut dyn Controller,
    pub link: &'a mut dyn LabLink,
    pub ground: &'a [f64],
    pub limits: &'a DivergenceLimits,
    pub settings: &'a RtSettings,
    pub producer: rtrb::Producer<f64>,
    pub width: usize,
    pub stop: &'a AtomicBool,
    pub log_failed: &'a AtomicBool,
    pub progress: &'a AtomicUsize,
    pub alloc_probe: Option<fn() -> u64>,
}

/// The phase of the loop.
enum Phase {
    /// Samples of the test: the measurement's checks, the engine's sample, the command.
    Test,
    /// The controlled stop: the ramp to the safe position, then held there for `settle`.
    Stopping(Stopping),
    /// The last sample has been logged.
    Done,
}

/// The state of the controlled stop.
struct Stopping {
    ramp: Ramp,
    /// The sample at which it began.
    from_k: u64,
    /// Samples after which it ends whether or not the ramp got there.
    bound: u64,
    /// Samples held at the safe position so far.
    settled: u64,
}

/// The allocation counter's readings at the first and last test sample (tests).
#[derive(Default)]
struct AllocWindow {
    probe: Option<fn() -> u64>,
    first: Option<u64>,
    last: Option<u64>,
}

impl AllocWindow {
    fn read(&mut self, k: u64) {
        if let Some(p) = self.probe {
            if k == 1 {
                self.first = Some(p());
            } else if k > 1 {
                self.last = Some(p());
            }
        }
    }

    fn count(&self) -> Option<u64> {
        Some(self.last? - self.first?)
    }
}

/// What one sample did, for its row.
struct SampleLog {
    /// Logged `phase`: 0 a test sample whose command went out, 1 the controlled stop.
    phase: f64,
    interlock: u32,
}

/// The loop's state between samples.
struct Loop<'a> {
    link: &'a mut dyn LabLink,
    stepper: Stepper<'a>,
    safety: Safety,
    settings: &'a RtSettings,
    ground: &'a [f64],
    stop: &'a AtomicBool,
    log_failed: &'a AtomicBool,
    ts: f64,
    n: u64,
    settle: u64,
    row: Vec<f64>,
    /// Width of the test's part of a row.
    wr: usize,
    /// The measurement of the current sample.
    rx: Reception,
    last_u: f64,
    prev_u: f64,
    phase: Phase,
    stop_report: StopReport,
    alloc: AllocWindow,
    out: LoopOutput,
}

impl LoopOutput {
    /// Nothing run yet: the loop's thread as scheduled, its deadline budget (s).
    fn new(thread: ThreadReport, budget_s: f64) -> Self {
        LoopOutput {
            thread,
            end: End::Completed,
            stopped_at_s: None,
            test_samples: 0,
            samples: 0,
            lateness: Histogram::new(),
            sleep: Histogram::new(),
            compute: Histogram::new(),
            budget_s,
            missed_deadlines: 0,
            overruns: 0,
            rig_deadline_misses: 0,
            overflows: 0,
            stop: None,
            allocations: None,
            wall_time_s: 0.0,
            tracking: TrackingFigure::default(),
        }
    }
}

/// The real-time loop (its own thread).
pub(crate) fn realtime_loop(inp: LoopInput<'_>) -> LoopOutput {
    let LoopInput {
        numerical,
        controller,
        link,
        ground,
        limits,
        settings,
        mut producer,
        width,
        stop,
        log_failed,
        progress,
        alloc_probe,
    } = inp;
    let thread = sched::apply(&settings.thread_setup());
    let ts = link.sample_time();
    let mut out = LoopOutput::new(thread, link.tick_phase() * ts);
    // The rig is told the typed outcome (aborted: start-failed, or interrupted).
    let not_started = |out: &mut LoopOutput, link: &mut dyn LabLink, end: End| {
        link.end(&end_outcome(&end, None, 0.0), 0.5);
        out.end = end;
    };
    let stepper = match Stepper::new(numerical, controller, limits, ts, ground) {
        Ok(s) => s,
        Err(e) => {
            not_started(&mut out, link, End::StartFailed(e.to_string()));
            return out;
        }
    };
    let started = Instant::now();
    if stop.load(Ordering::Relaxed) {
        // Ctrl-C after the dry run but before the start: the rig is never started.
        out.stopped_at_s = Some(0.0);
        not_started(&mut out, link, End::Interlock(Interlock::Interrupted));
        return out;
    }
    let m0 = match link.start() {
        Ok(m) => m,
        Err(e) => {
            not_started(&mut out, link, End::StartFailed(e.to_string()));
            return out;
        }
    };
    let origin = link.origin_ns();
    let clock = RealTimeClock::starting_at(origin, settings.realtime.spin);
    let sp = &settings.safety;
    let wr = stepper.width();
    let mut lp = Loop {
        link,
        stepper,
        safety: Safety::new(sp, ts),
        settings,
        ground,
        stop,
        log_failed,
        ts,
        n: ground.len() as u64,
        settle: (sp.settle / ts).round() as u64,
        row: vec![0.0; width],
        wr,
        rx: Reception {
            measurement: m0,
            fresh: true,
            consecutive_missed: 0,
            sample: 0,
        },
        last_u: 0.0,
        prev_u: 0.0,
        phase: Phase::Test,
        stop_report: StopReport::default(),
        alloc: AllocWindow {
            probe: alloc_probe,
            ..AllocWindow::default()
        },
        out,
    };
    let period = ts * 1e9;
    let budget_ns = (lp.out.budget_s * 1e9) as i64;
    let mut k: u64 = 0;
    loop {
        let deadline = origin + (k as f64 * period).round() as i64 + lp.link.clock_offset_ns();
        let wake = clock.wait_until_ns(deadline);
        lp.timing(&wake, period);
        let log = lp.sample(k, &wake);
        let now = now_ns();
        let compute_ns = now - deadline;
        lp.out.compute.record(compute_ns);
        if log.phase == 0.0 && compute_ns > budget_ns {
            lp.out.missed_deadlines += 1;
        }
        lp.log_row(&log, &wake, compute_ns, &mut producer);
        progress.store(k.min(lp.n) as usize, Ordering::Relaxed);
        if matches!(lp.phase, Phase::Done) {
            break;
        }
        lp.receive(k + 1);
        k += 1;
    }
    lp.finish(k, started)
}

impl Loop<'_> {
    /// The wake-up's lateness into the loop's figures.
    fn timing(&mut self, wake: &Wake, period: f64) {
        self.out.lateness.record(wake.lateness_ns);
        if wake.slept {
            self.out.sleep.record(wake.sleep_latency_ns);
        }
        if wake.lateness_ns > period as i64 {
            self.out.overruns += 1;
        }
    }

    /// Sample k in the current phase; the phase moves on when the test stops or ends.
    fn sample(&mut self, k: u64, wake: &Wake) -> SampleLog {
        let mut log = SampleLog {
            phase: 1.0,
            interlock: 0,
        };
        let mut sent = false;
        let mut row_filled = false;
        if matches!(self.phase, Phase::Test) {
            self.alloc.read(k);
            row_filled = true;
            let (stop, computed) = self.test_sample(k, wake);
            match stop {
                Some(end) => {
                    if !computed {
                        measurement_only(
                            &mut self.row[..self.wr],
                            k as f64 * self.ts,
                            &self.rx.measurement,
                            f64::NAN,
                        );
                    }
                    log.interlock = end.interlock_number();
                    self.out.end = end;
                    self.out.stopped_at_s = Some(k as f64 * self.ts);
                    self.out.test_samples = k;
                    self.begin_stop(k);
                }
                None if k + 1 == self.n => {
                    sent = true;
                    log.phase = 0.0;
                    self.out.end = End::Completed;
                    self.out.test_samples = k + 1;
                    self.begin_stop(k + 1);
                }
                None => {
                    sent = true;
                    log.phase = 0.0;
                    self.stepper.advance();
                }
            }
        }
        if !sent {
            self.stop_sample(k, row_filled);
        }
        log
    }

    /// A sample of the test: the interlocks on the measurement, the engine's sample, the
    /// command's checks, the command sent. Returns why the test stops here (if it does) and
    /// whether the engine computed the sample's channels.
    fn test_sample(&mut self, k: u64, wake: &Wake) -> (Option<End>, bool) {
        let rx = self.rx;
        let stop = if self.stop.load(Ordering::Relaxed) {
            Some(End::Interlock(Interlock::Interrupted))
        } else if self.log_failed.load(Ordering::Relaxed) {
            Some(End::Interlock(Interlock::LogFailed))
        } else if let Some(i) = self.safety.check_lateness(wake.lateness_ns as f64 * 1e-9) {
            Some(End::Interlock(i))
        } else if self.link.peer_closed() {
            Some(End::Interlock(Interlock::RigClosed))
        } else if let Some(c) = self.link.peer_clock().filter(|c| c.exceeded().is_some()) {
            Some(End::Interlock(Interlock::ClockDrift {
                ppm: c.drift_ppm,
                limit: c.max_drift_ppm,
            }))
        } else {
            self.safety
                .check_measurement(&rx.measurement, rx.fresh, rx.consecutive_missed)
                .map(End::Interlock)
        };
        if stop.is_some() {
            return (stop, false);
        }
        let truth = self.link.last_truth();
        let ki = k as usize;
        let s = self.stepper.sample(
            ki,
            self.ground[ki],
            &rx.measurement,
            truth.as_ref(),
            &mut self.row[..self.wr],
        );
        let stop = if let Some(o) = s.stop {
            Some(End::Stopped(o))
        } else if let Some(i) = self.safety.check_command(s.output.u, s.output.e) {
            Some(End::Interlock(i))
        } else if self.link.send_command(k, s.output.u).is_err() {
            Some(End::Interlock(Interlock::SendFailed))
        } else {
            self.prev_u = self.last_u;
            self.last_u = s.output.u;
            None
        };
        (stop, true)
    }

    /// Into the controlled stop from sample `from_k`: the ramp from the last command (with its
    /// velocity) to the safe position.
    fn begin_stop(&mut self, from_k: u64) {
        let sp = &self.settings.safety;
        let ts = self.ts;
        let v0 = (self.last_u - self.prev_u) / ts;
        let (to, vmax, amax) = (sp.safe_position, sp.ramp_velocity, sp.ramp_acceleration);
        let ramp = Ramp::new(self.last_u, v0, to, vmax, amax, ts);
        let bound = Ramp::bound_samples(self.last_u, v0, to, vmax, amax, ts) + self.settle + 10;
        self.stop_report = StopReport {
            from_m: self.last_u,
            from_velocity_m_s: v0,
            to_m: to,
            started_at_s: from_k as f64 * ts,
            ..StopReport::default()
        };
        self.phase = Phase::Stopping(Stopping {
            ramp,
            from_k,
            bound,
            settled: 0,
        });
        self.out.allocations = self.alloc.count();
    }

    /// A sample of the controlled stop (from its first sample on): the ramp's command; the
    /// phase becomes `Done` once the command has been held at the safe position for `settle`
    /// (or the stop's bound has passed).
    fn stop_sample(&mut self, k: u64, row_filled: bool) {
        let Phase::Stopping(st) = &mut self.phase else {
            return;
        };
        if k < st.from_k {
            return;
        }
        let u = st.ramp.step();
        let _ = self.link.send_command(k, u);
        let v = ((u - self.last_u) / self.ts).abs();
        self.stop_report.peak_velocity_m_s = self.stop_report.peak_velocity_m_s.max(v);
        self.prev_u = self.last_u;
        self.last_u = u;
        if row_filled {
            // The sample at which the stop began: the command sent is the ramp's first.
            self.row[ch::U] = u;
        } else {
            measurement_only(
                &mut self.row[..self.wr],
                k as f64 * self.ts,
                &self.rx.measurement,
                u,
            );
        }
        let mut finished = false;
        if st.ramp.done() {
            if self.stop_report.ramp_s == 0.0 {
                self.stop_report.ramp_s = (k + 1 - st.from_k) as f64 * self.ts;
                self.stop_report.reached = true;
            }
            st.settled += 1;
            finished = st.settled > self.settle;
        }
        if finished || k >= st.from_k + st.bound {
            self.phase = Phase::Done;
        }
    }

    /// The row of the sample, with the loop's timing and the link's counters, into the ring.
    fn log_row(
        &mut self,
        log: &SampleLog,
        wake: &Wake,
        compute_ns: i64,
        producer: &mut rtrb::Producer<f64>,
    ) {
        let st = self.link.stats();
        let rx = &self.rx;
        let extra = [
            log.phase,
            wake.lateness_ns as f64 * 1e-9,
            if wake.slept {
                wake.sleep_latency_ns as f64 * 1e-9
            } else {
                f64::NAN
            },
            compute_ns as f64 * 1e-9,
            f64::from(u8::from(rx.fresh)),
            rx.sample as f64,
            f64::from(rx.consecutive_missed),
            st.missed_samples as f64,
            st.late as f64,
            st.duplicates as f64,
            st.out_of_order as f64,
            st.rejected() as f64,
            self.link
                .last_rtt_ns()
                .map_or(f64::NAN, |r| r as f64 * 1e-9),
            f64::from(log.interlock),
        ];
        let wr = self.wr;
        self.row[wr..wr + extra.len()].copy_from_slice(&extra);
        let width = self.row.len();
        match producer.write_chunk_uninit(width) {
            Ok(chunk) => {
                chunk.fill_from_iter(self.row.iter().copied());
            }
            Err(_) => self.out.overflows += 1,
        }
    }

    /// Keep the session alive and take the measurement of sample k (until its deadline).
    fn receive(&mut self, k: u64) {
        self.link.heartbeat_if_due(now_ns());
        let until = self.link.receive_deadline_ns(k);
        self.rx = self.link.wait_measurement(k, until);
        if self.rx.fresh
            && self
                .rx
                .measurement
                .status
                .contains(RigStatus::DEADLINE_MISS)
        {
            self.out.rig_deadline_misses += 1;
        }
    }

    /// After the last sample (k): the session closed, the figures handed back.
    fn finish(mut self, k: u64, started: Instant) -> LoopOutput {
        self.out.samples = k + 1;
        self.out.wall_time_s = started.elapsed().as_secs_f64();
        self.out.tracking = self.stepper.tracking();
        // The rig is told the test's typed outcome (the one `summary.json` reports).
        let last_s = self.out.test_samples.saturating_sub(1) as f64 * self.link.sample_time();
        let outcome = end_outcome(&self.out.end, self.out.stopped_at_s, last_s);
        self.stop_report.rig_acknowledged = self.link.end(&outcome, 0.5);
        self.out.stop = Some(self.stop_report);
        self.out
    }
}

/// Fill the test channels of a sample that was not computed: NaN but for t, x_p, f_p, u, status.
fn measurement_only(row: &mut [f64], t: f64, m: &Measurement, u: f64) {
    row.fill(f64::NAN);
    row[ch::T] = t;
    row[ch::X_P] = m.x_p;
    row[ch::F_P] = m.f_p;
    row[ch::U] = u;
    row[ch::STATUS] = f64::from(m.status.0);
}
