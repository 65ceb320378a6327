//! The dry run's checks of this machine, before the rig moves: room for the whole log on the
//! output directory's filesystem (and its space reserved), and the wake-up lateness of the loop's
//! thread (`docs/architecture.md`, "No lost real-time data").
//!
//! # Reference
//! POSIX `statvfs`; Linux man-pages fallocate(2) (`FALLOC_FL_KEEP_SIZE`); the "cyclictest"
//! measurement method (Gleixner, T., *cyclictest*, rt-tests).

use std::fs::File;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::clock;
use crate::config::RtSettings;
use crate::logger::{self, Columns, LogFile, Reservation};
use crate::ramp::Ramp;
use crate::runner::RunOptions;
use crate::sched;
use crate::summary::Check;

/// Room for the whole log beside the summary and figures: a quarter more than the log's bound,
/// and 1 MB.
fn storage_needed(log_bytes: u64) -> u64 {
    log_bytes
        .saturating_add(log_bytes / 4)
        .saturating_add(1 << 20)
}

/// Bytes free to an unprivileged user, and free inodes, on the filesystem of `dir`
/// (`statvfs`).
// The fields are u32 on some 32-bit targets.
#[allow(clippy::useless_conversion)]
fn free_space(dir: &Path) -> std::io::Result<(u64, u64)> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes())
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    // SAFETY: a zeroed statvfs is a valid out-buffer; `c` is a NUL-terminated path.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok((
        u64::from(st.f_bavail).saturating_mul(u64::from(st.f_frsize)),
        u64::from(st.f_favail),
    ))
}

/// The output directory can hold the whole log: it exists (or is created) and is writable, its
/// filesystem has room for the log's bound (rows of the test and of a controlled stop from the
/// end of the stroke × [`logger::row_bytes_bound`]) and a margin, and — for a test, where the filesystem can —
/// the log's space is reserved ([`LogFile::create`]); the file is handed back for the test.
pub(crate) fn storage_check(
    opts: &RunOptions,
    settings: &RtSettings,
    columns: &Columns,
    n: usize,
    ts: f64,
    csv: &Path,
) -> (Check, Option<LogFile>) {
    let name = "storage".to_string();
    let dir = &opts.out_dir;
    let fail = |detail: String| {
        (
            Check {
                name: name.clone(),
                ok: false,
                detail,
            },
            None,
        )
    };
    if let Err(e) = std::fs::create_dir_all(dir) {
        return fail(format!(
            "cannot create the output directory {}: {e}",
            dir.display()
        ));
    }
    // Writable: a probe file written, synced and removed.
    let probe = dir.join(format!(".dss-write-probe-{}", std::process::id()));
    let written = File::create(&probe).and_then(|mut f| {
        use std::io::Write;
        f.write_all(b"dss\n")?;
        f.sync_all()
    });
    let _ = std::fs::remove_file(&probe);
    if let Err(e) = written {
        return fail(format!("cannot write into {}: {e}", dir.display()));
    }
    let sp = &settings.safety;
    let settle = (sp.settle / ts).round() as u64;
    // A controlled stop from the end of the stroke, at rest (one moving fast takes longer, but
    // its extra samples fit in the margin; a log that outgrows it fails the controlled way).
    let stop_rows = [sp.stroke, -sp.stroke]
        .iter()
        .map(|&from| {
            Ramp::bound_samples(
                from,
                0.0,
                sp.safe_position,
                sp.ramp_velocity,
                sp.ramp_acceleration,
                ts,
            )
        })
        .max()
        .unwrap_or(0)
        + settle
        + 10;
    let rows = (n as u64).saturating_add(stop_rows);
    let row = logger::row_bytes_bound(columns, rows);
    let header = columns
        .schema
        .names()
        .map(|n| n.len() as u64 + 1)
        .sum::<u64>();
    let log = rows.saturating_mul(row).saturating_add(header);
    let need = storage_needed(log);
    let mb = |b: u64| b as f64 / 1e6;
    let (free, inodes) = match free_space(dir) {
        Ok(f) => f,
        Err(e) => {
            return fail(format!(
                "cannot read the free space of {}: {e}",
                dir.display()
            ));
        }
    };
    let estimate = format!(
        "the log needs at most {:.1} MB ({rows} rows of at most {row} bytes), {:.1} MB with the summary and figures; {:.1} MB free on the filesystem of {}",
        mb(log),
        mb(need),
        mb(free),
        dir.display()
    );
    if free < need || inodes < 8 {
        return fail(format!(
            "{estimate}{}: free space or choose another --out",
            if inodes < 8 { ", no free inodes" } else { "" }
        ));
    }
    if opts.dry_run {
        return (
            Check {
                name,
                ok: true,
                detail: format!("{estimate}; writable"),
            },
            None,
        );
    }
    let reserve = if settings.realtime.preallocate {
        log
    } else {
        0
    };
    match LogFile::create(csv, reserve) {
        Ok((file, r)) => {
            let how = match r {
                Reservation::Reserved(b) => {
                    format!("{:.1} MB reserved for {}", mb(b), csv.display())
                }
                Reservation::NotAsked => "no space reserved (realtime.preallocate = false)".into(),
                Reservation::Unsupported(e) => {
                    format!(
                        "the filesystem cannot reserve space ({e}): only the free space was checked"
                    )
                }
            };
            (
                Check {
                    name,
                    ok: true,
                    detail: format!("{estimate}; {how}"),
                },
                Some(file),
            )
        }
        Err(e) => {
            let _ = std::fs::remove_file(csv);
            fail(format!(
                "{estimate}; reserving {:.1} MB for {} failed: {e}",
                mb(log),
                csv.display()
            ))
        }
    }
}

/// The machine's wake-up lateness, measured as the loop will wait (same scheduling, same spin)
/// for `realtime.latency_probe` s: fails when its 99th percentile is above
/// `realtime.max_wake_lateness` (default one sample time: the loop could not keep up); warns when
/// wake-ups would miss the command's deadline or trip `safety.max_lateness`.
pub(crate) fn wake_check(
    settings: &RtSettings,
    ts: f64,
    stop: &AtomicBool,
    warnings: &mut Vec<String>,
) -> Check {
    let rt = &settings.realtime;
    let mut setup = settings.thread_setup();
    setup.lock_memory = false;
    let samples = (rt.latency_probe / ts).ceil().max(1.0) as u64;
    let period = (ts * 1e9).round() as i64;
    let probe = std::thread::scope(|s| {
        s.spawn(|| {
            sched::apply(&setup);
            clock::probe(period, samples, rt.spin, stop)
        })
        .join()
        .ok()
    });
    let Some(p) = probe else {
        return Check {
            name: "wake-up latency".into(),
            ok: false,
            detail: "the measurement thread failed".into(),
        };
    };
    wake_verdict(settings, ts, &p, warnings)
}

/// Judge a wake-up measurement (see [`wake_check`]).
fn wake_verdict(
    settings: &RtSettings,
    ts: f64,
    p: &clock::Probe,
    warnings: &mut Vec<String>,
) -> Check {
    let rt = &settings.realtime;
    let q = p.lateness.quantiles();
    let sleep = p.sleep.quantiles();
    let limit = rt.max_wake_lateness.unwrap_or(ts);
    let budget = rt.tick_phase * ts;
    let us = |s: f64| 1e6 * s;
    let late = p.lateness.count_above((budget * 1e9) as u64);
    let ok = q.p99 <= limit;
    let mut problems = Vec::new();
    if !ok {
        problems.push(format!(
            "1 % of the wake-ups are more than {:.0} µs late, beyond realtime.max_wake_lateness = {:.0} µs{}: this machine cannot hold the sample time",
            us(q.p99),
            us(limit),
            if rt.max_wake_lateness.is_none() { " (one sample time)" } else { "" }
        ));
    }
    if late > 0 {
        problems.push(format!(
            "{late} of {} wake-ups came after the command's deadline (tick_phase·T = {:.0} µs): the rig would hold those commands",
            p.samples,
            us(budget)
        ));
    }
    if q.max > settings.safety.max_lateness {
        problems.push(format!(
            "the latest wake-up ({:.0} µs) would stop the test as lost real time (safety.max_lateness = {:.0} µs)",
            us(q.max),
            us(settings.safety.max_lateness)
        ));
    }
    let mut detail = format!(
        "{} deadlines {:.0} µs apart, waited for as the loop will (spin {:.0} µs): lateness p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; sleep latency p99 {:.1} µs",
        p.samples,
        us(ts),
        us(rt.spin),
        us(q.p50),
        us(q.p99),
        us(q.p999),
        us(q.max),
        us(sleep.p99)
    );
    if !problems.is_empty() {
        let mut advice = vec![
            "a real-time kernel (PREEMPT_RT)".to_string(),
            "an isolated CPU for the loop (isolcpus=N nohz_full=N on the kernel command line, realtime.cpu = N)".to_string(),
            "SCHED_FIFO (realtime.priority, as root or with CAP_SYS_NICE)".to_string(),
        ];
        if sleep.p99 > rt.spin {
            advice.push(format!(
                "a longer realtime.spin (the sleeps return {:.0} µs late at p99, spin is {:.0} µs)",
                us(sleep.p99),
                us(rt.spin)
            ));
        }
        advice.push("a longer sample time".to_string());
        let text = format!(
            "{}; to do better: {}",
            problems.join("; "),
            advice.join(", ")
        );
        if ok {
            warnings.push(format!("wake-up latency: {text}"));
        }
        detail = format!("{detail}: {text}");
    }
    Check {
        name: "wake-up latency".into(),
        ok,
        detail,
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::histogram::Histogram;
    use crate::runner::log_columns;

    fn settings() -> RtSettings {
        RtSettings::default()
    }

    fn probe_of(lateness_ns: &[i64], sleep_ns: &[i64]) -> clock::Probe {
        let mut p = clock::Probe {
            lateness: Histogram::new(),
            sleep: Histogram::new(),
            samples: lateness_ns.len() as u64,
        };
        for &l in lateness_ns {
            p.lateness.record(l);
        }
        for &l in sleep_ns {
            p.sleep.record(l);
        }
        p
    }

    #[test]
    fn a_machine_that_wakes_in_time_passes_quietly() {
        let mut warnings = Vec::new();
        let p = probe_of(&[2_000; 1000], &[30_000; 1000]);
        let c = wake_verdict(&settings(), 1e-3, &p, &mut warnings);
        assert!(c.ok, "{}", c.detail);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert!(c.detail.contains("p99 2.0 µs"), "{}", c.detail);
    }

    #[test]
    fn a_machine_late_by_more_than_a_sample_fails_and_says_what_to_change() {
        let mut warnings = Vec::new();
        // 5 % of the wake-ups 3 ms late at T = 1 ms, sleeps returning 300 µs late (spin 100 µs).
        let mut late = vec![5_000; 950];
        late.extend([3_000_000; 50]);
        let p = probe_of(&late, &[300_000; 1000]);
        let c = wake_verdict(&settings(), 1e-3, &p, &mut warnings);
        assert!(!c.ok);
        for want in [
            "cannot hold the sample time",
            "PREEMPT_RT",
            "isolcpus",
            "realtime.spin",
            "longer sample time",
            "50 of 1000 wake-ups came after the command's deadline",
        ] {
            assert!(c.detail.contains(want), "{want}: {}", c.detail);
        }
        // A failure is the check's; it is not repeated as a warning.
        assert!(warnings.is_empty());
        // The threshold is a key: a lab that accepts this lateness says so.
        let mut s = settings();
        s.realtime.max_wake_lateness = Some(0.01);
        s.safety.max_lateness = 0.01;
        let c = wake_verdict(&s, 1e-3, &p, &mut warnings);
        assert!(c.ok, "{}", c.detail);
        assert_eq!(warnings.len(), 1, "still a warning: {warnings:?}");
        assert!(warnings[0].contains("deadline"));
    }

    #[test]
    fn a_rare_late_wake_up_that_would_trip_max_lateness_is_a_warning() {
        let mut warnings = Vec::new();
        let mut late = vec![5_000; 999];
        late.push(8_000_000); // one 8 ms stall: beyond safety.max_lateness = 5 ms
        let p = probe_of(&late, &[]);
        let c = wake_verdict(&settings(), 1e-3, &p, &mut warnings);
        assert!(c.ok, "{}", c.detail);
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].contains("safety.max_lateness"),
            "{}",
            warnings[0]
        );
    }

    fn storage(dir: &Path, n: usize, dry_run: bool) -> (Check, Option<LogFile>) {
        let opts = RunOptions {
            rig: "127.0.0.1:9".parse().unwrap(),
            out_dir: dir.to_path_buf(),
            dry_run,
            figures: false,
            stop: Arc::new(AtomicBool::new(false)),
            alloc_probe: None,
        };
        let (columns, _) = log_columns(
            dss::engine::Layout {
                dofs: 2,
                storeys: 2,
            },
            dss::engine::Computed {
                sigma: true,
                truth: true,
            },
            1e-3,
        );
        storage_check(
            &opts,
            &settings(),
            &columns,
            n,
            1e-3,
            &dir.join("timeseries.csv"),
        )
    }

    #[test]
    fn the_log_is_given_room_before_the_test_or_the_dry_run_fails() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        // A dry run creates the folder and checks, but writes no log.
        let (c, f) = storage(&dir, 40_000, true);
        assert!(c.ok && f.is_none(), "{}", c.detail);
        assert!(dir.is_dir() && std::fs::read_dir(&dir).unwrap().next().is_none());
        // A test gets its log file, its space reserved where the filesystem can.
        let (c, f) = storage(&dir, 40_000, false);
        assert!(c.ok && f.is_some(), "{}", c.detail);
        assert!(dir.join("timeseries.csv").exists());
        assert!(
            c.detail.contains("reserved") || c.detail.contains("cannot reserve"),
            "{}",
            c.detail
        );
        // No filesystem has room for 10¹⁵ samples.
        let (c, f) = storage(&dir, 1_000_000_000_000_000, false);
        assert!(!c.ok && f.is_none());
        assert!(c.detail.contains("MB free"), "{}", c.detail);
        // A folder that cannot be created.
        let file = tmp.path().join("a-file");
        std::fs::write(&file, "").unwrap();
        let (c, _) = storage(&file.join("out"), 10, true);
        assert!(!c.ok && c.detail.contains("cannot create"), "{}", c.detail);
    }
}
