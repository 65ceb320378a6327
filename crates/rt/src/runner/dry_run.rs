//! The dry run: every check before the rig moves, and the session with it.
//!
//! In order: the log's room ([`crate::preflight`]), the offline rehearsal on the description's
//! virtual rig, this machine's wake-up lateness, the session (the link's own checks:
//! [`LabLink::session_checks`]), the round trip measured from a thread scheduled as the loop
//! will be, the initial offsets, the limits and the scheduling granted. Ctrl-C ends it at once,
//! before the rig is started.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use dss::TestConfig;
use dss::engine::{ch, metrics};

use super::RunOptions;
use super::RunReport;
use super::log::{interrupted, without_test};
use crate::RtError;
use crate::config::RtSettings;
use crate::links::{self, LabLink};
use crate::logger::{Columns, LogFile};
use crate::preflight::{storage_check, wake_check};
use crate::protocol::ByeReason;
use crate::sched::{self, ThreadReport};
use crate::summary::{Check, DryRun, LinkSummary, RigSummary};

/// How the dry run ended (one per run: its size does not matter).
#[allow(clippy::large_enum_variant)]
pub(crate) enum DryRunEnd {
    /// The run ends here: a dry run, a failed check, Ctrl-C.
    Report(RunReport),
    /// The checks passed: the test may start.
    Passed(Passed),
}

/// A dry run that passed: the session with the rig, open, and what was found.
pub(crate) struct Passed {
    pub link: Box<dyn LabLink>,
    pub rig_summary: RigSummary,
    pub dry_run: DryRun,
    pub warnings: Vec<String>,
    /// The log, created (and reserved) by the storage check.
    pub log_file: Option<LogFile>,
}

fn link_summary(link: &dyn LabLink) -> LinkSummary {
    LinkSummary {
        stats: *link.stats(),
        rtt_s: link.rtt().quantiles(),
        // Measured over the test only.
        peer_clock: None,
    }
}

/// The dry run of a test of `n` samples whose log (`csv`, with every channel: `columns`) goes
/// into `opts.out_dir`.
///
/// # Errors
/// The session could not be opened (no answer, refused).
pub(crate) fn dry_run(
    cfg: &TestConfig,
    settings: &RtSettings,
    opts: &RunOptions,
    columns: &Columns,
    n: usize,
    csv: &Path,
) -> Result<DryRunEnd, RtError> {
    let ts = cfg.sample_time;
    let mut checks = Vec::new();
    let mut warnings = Vec::new();
    // The log's room first: a test that cannot be recorded is not run.
    let (storage, log_file) = storage_check(opts, settings, columns, n, ts, csv);
    checks.push(storage);
    if settings.realtime.rehearse {
        checks.push(rehearse(cfg, settings));
    }
    let stop: &AtomicBool = &opts.stop;
    if settings.realtime.latency_probe > 0.0 && !stop.load(Ordering::Relaxed) {
        checks.push(wake_check(settings, ts, stop, &mut warnings));
    }
    let no_rig = RigSummary {
        address: opts.rig.to_string(),
        ..RigSummary::default()
    };
    // The log file created for the reservation is not left behind by a run that ends here.
    let drop_log = |log_file: &Option<LogFile>| {
        if log_file.is_some() {
            let _ = std::fs::remove_file(csv);
        }
    };
    if stop.load(Ordering::Relaxed) {
        drop_log(&log_file);
        let r = interrupted(opts, no_rig, checks, LinkSummary::default(), warnings)?;
        return Ok(DryRunEnd::Report(r));
    }
    let mut link = match links::connect_until(opts.rig, settings, ts, stop) {
        Ok(Some(r)) => r,
        Ok(None) => {
            drop_log(&log_file);
            let r = interrupted(opts, no_rig, checks, LinkSummary::default(), warnings)?;
            return Ok(DryRunEnd::Report(r));
        }
        Err(e) => {
            drop_log(&log_file);
            return Err(e);
        }
    };
    let rig_summary = link.rig_summary();
    let (granted, answered) = round_trip(link.as_mut(), settings, stop);
    if stop.load(Ordering::Relaxed) {
        link.close(ByeReason::Aborted, "interrupted during the dry run", 0.5);
        drop_log(&log_file);
        let l = link_summary(link.as_ref());
        let r = interrupted(opts, rig_summary, checks, l, warnings)?;
        return Ok(DryRunEnd::Report(r));
    }
    checks.extend(link.session_checks(settings));
    checks.extend(peer_checks(link.as_ref(), settings, ts, answered));
    checks.push(scheduling_check(granted, &mut warnings));
    let dry_run = DryRun {
        passed: checks.iter().all(|c| c.ok),
        checks,
    };
    if opts.dry_run || !dry_run.passed {
        link.close(ByeReason::DryRun, "dry run ended", 0.5);
        let l = link_summary(link.as_ref());
        drop_log(&log_file);
        let r = without_test(opts, None, None, rig_summary, dry_run, l, warnings);
        return Ok(DryRunEnd::Report(r));
    }
    Ok(DryRunEnd::Passed(Passed {
        link,
        rig_summary,
        dry_run,
        warnings,
        log_file,
    }))
}

/// The round trip, measured from a thread scheduled as the loop will be, one exchange at a time
/// so that Ctrl-C is seen at once: what the system granted, and how many were answered.
fn round_trip(
    link: &mut dyn LabLink,
    settings: &RtSettings,
    stop: &AtomicBool,
) -> (ThreadReport, u32) {
    let mut setup = settings.thread_setup();
    setup.lock_memory = false;
    let count = settings.realtime.ping_count.max(1);
    std::thread::scope(|s| {
        s.spawn(|| {
            let r = sched::apply(&setup);
            let mut answered = 0;
            for _ in 0..count {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                answered += link.ping(1, 0.05);
            }
            (r, answered)
        })
        .join()
        .unwrap_or_default()
    })
}

/// The offline rehearsal: `dss simulate` on the description's virtual rig; its peaks against the
/// safety limits.
fn rehearse(cfg: &TestConfig, settings: &RtSettings) -> Check {
    let mut c = cfg.clone();
    c.reference.enabled = false;
    let name = "rehearsal".to_string();
    let sim = match dss::simulate(&c, &mut |_, _| {}) {
        Ok(s) => s,
        Err(e) => {
            return Check {
                name,
                ok: false,
                detail: format!("the offline rehearsal failed: {e}"),
            };
        }
    };
    let s = &sim.summary;
    let r = &sim.outcome.record;
    let u = r.column(ch::U);
    let ts = cfg.sample_time;
    let v_u = u
        .windows(5)
        .map(|w| ((w[4] - w[0]) / (4.0 * ts)).abs())
        .fold(0.0_f64, f64::max);
    let x = r.column(ch::X_P);
    let v_x = x
        .windows(5)
        .map(|w| ((w[4] - w[0]) / (4.0 * ts)).abs())
        .fold(0.0_f64, f64::max);
    let sp = &settings.safety;
    let mut problems = Vec::new();
    if !s.outcome.is_completed() {
        problems.push(format!(
            "it stopped: {} ({})",
            s.outcome.headline(),
            s.outcome.reason
        ));
    }
    let peak_u = metrics::max_abs(u);
    // The stroke with the braking distance, as the command interlock sees it.
    let reach = u
        .windows(2)
        .map(|w| {
            let v = (w[1] - w[0]) / ts;
            let out = if w[1] * v > 0.0 { v.abs() } else { 0.0 };
            w[1].abs() + out * out / (2.0 * settings.safety.ramp_acceleration) + out * ts
        })
        .fold(0.0_f64, f64::max);
    for (what, value, limit, unit, scale) in [
        ("|x_p|", s.peak_x_p_m, sp.stroke, "mm", 1e3),
        ("|u| with its braking distance", reach, sp.stroke, "mm", 1e3),
        ("|f_p|", s.peak_f_p_N, sp.force, "kN", 1e-3),
        ("|u̇|", v_u, sp.velocity, "m/s", 1.0),
        ("|ẋ_p|", v_x, sp.velocity, "m/s", 1.0),
        ("|e|", s.max_abs_error_m, sp.tracking_error, "mm", 1e3),
    ] {
        if value > limit {
            problems.push(format!(
                "peak {what} = {:.3} {unit} would trip the limit {:.3} {unit}",
                value * scale,
                limit * scale
            ));
        }
    }
    let detail = format!(
        "offline on the described rig ({} samples): peak |x_p| {:.1} mm, |u| {:.1} mm ({:.1} with braking; limit {:.1}), |f_p| {:.2} kN (limit {:.2}), |u̇| {:.3} m/s, |ẋ_p| {:.3} m/s (limit {}), max |e| {:.2} mm (limit {:.1}){}",
        s.steps,
        1e3 * s.peak_x_p_m,
        1e3 * peak_u,
        1e3 * reach,
        1e3 * sp.stroke,
        1e-3 * s.peak_f_p_N,
        1e-3 * sp.force,
        v_u,
        v_x,
        sp.velocity,
        1e3 * s.max_abs_error_m,
        1e3 * sp.tracking_error,
        if problems.is_empty() {
            String::new()
        } else {
            format!(": {}", problems.join("; "))
        }
    );
    Check {
        name,
        ok: problems.is_empty(),
        detail,
    }
}

/// The round trip, the initial offsets and the limits.
fn peer_checks(link: &dyn LabLink, settings: &RtSettings, ts: f64, answered: u32) -> Vec<Check> {
    let sp = &settings.safety;
    let rt = &settings.realtime;
    let mut out = Vec::new();
    let count = rt.ping_count.max(1);
    let q = link.rtt().quantiles();
    let budget = link.tick_phase() * ts - rt.receive_guard;
    let allowance = link.rtt_allowance();
    let ok = answered == count && q.p99 <= rt.max_rtt + allowance;
    out.push(Check {
        name: "round trip".into(),
        ok,
        detail: format!(
            "{answered}/{count} heartbeats answered; round trip p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (limit realtime.max_rtt = {:.0} µs{}; the rig's tick leaves {:.0} µs{})",
            1e6 * q.p50,
            1e6 * q.p99,
            1e6 * q.max,
            1e6 * rt.max_rtt,
            if allowance > 0.0 {
                format!(
                    " + {:.0} µs: a free-running target answers at its next tick",
                    1e6 * allowance
                )
            } else {
                String::new()
            },
            1e6 * budget,
            if allowance == 0.0 && q.p99 >= budget {
                ": commands will reach the rig after its tick"
            } else {
                ""
            }
        ),
    });
    out.push(match link.rest() {
        Some(m) => Check {
            name: "initial offsets".into(),
            ok: m.x_p.abs() <= sp.max_offset_displacement
                && m.f_p.abs() <= sp.max_offset_force
                && m.status.is_ok(),
            detail: format!(
                "at rest x_p = {:.4} mm (limit ±{:.3}), f_p = {:.2} N (limit ±{:.1}), status {}",
                1e3 * m.x_p,
                1e3 * sp.max_offset_displacement,
                m.f_p,
                sp.max_offset_force,
                m.status
            ),
        },
        None => Check {
            name: "initial offsets".into(),
            ok: true,
            detail: format!(
                "the {} link reports no measurement at rest: the first measurement of the test is checked instead (limits ±{:.3} mm, ±{:.1} N)",
                link.protocol(),
                1e3 * sp.max_offset_displacement,
                sp.max_offset_force
            ),
        },
    });
    out.push(match link.peer_limits() {
        Some((stroke, force)) => {
            let watchdog = link.rig_summary().watchdog_samples;
            Check {
                name: "limits".into(),
                ok: sp.stroke <= stroke && sp.force <= force && sp.safe_position.abs() < stroke,
                detail: format!(
                    "safety.stroke ±{:.1} mm within the rig's ±{:.1} mm, safety.force ±{:.2} kN within its ±{:.2} kN, safe position {:.1} mm; the rig trips after {} samples without a command",
                    1e3 * sp.stroke,
                    1e3 * stroke,
                    1e-3 * sp.force,
                    1e-3 * force,
                    1e3 * sp.safe_position,
                    watchdog
                ),
            }
        }
        None => Check {
            name: "limits".into(),
            ok: sp.safe_position.abs() < sp.stroke,
            detail: format!(
                "the {} link does not report the rig's limits: dss's own apply (safety.stroke ±{:.1} mm, safety.force ±{:.2} kN, safe position {:.1} mm); the rig's controller must keep its own",
                link.protocol(),
                1e3 * sp.stroke,
                1e-3 * sp.force,
                1e3 * sp.safe_position
            ),
        },
    });
    out
}

/// What the system granted the thread that measured the round trip (as the loop will ask:
/// memory is not locked there).
fn scheduling_check(r: ThreadReport, warnings: &mut Vec<String>) -> Check {
    warnings.extend(r.warnings.iter().cloned());
    Check {
        name: "scheduling".into(),
        ok: true,
        detail: format!(
            "SCHED_FIFO {}, CPU {}{}",
            r.priority.map_or("not granted".into(), |p| p.to_string()),
            r.cpu.map_or("not pinned".into(), |c| c.to_string()),
            if r.warnings.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.warnings.join("; "))
            }
        ),
    }
}
