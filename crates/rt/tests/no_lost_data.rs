//! No lost real-time data, over loopback: Ctrl-C during the dry run never starts the rig; a
//! folder without room for the log fails the dry run; a disk that fills up during the test stops
//! it the controlled way with a valid log and the summary in a fallback location. The last two
//! need a small filesystem of their own: a tmpfs, mounted as root (they are skipped, saying so,
//! when not root or when the mount fails).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use common::{Csv, config, options, serial, serve, timeseries};
use dss::OutcomeKind;
use dss::outcome::AbortCause;

/// The real-time tests take turns (a loaded two-core machine).
/// A tmpfs of `size` on a fresh temporary folder, unmounted on drop.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    fn mount(size: &str) -> Option<Tmpfs> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("skipped: mounting a tmpfs needs root");
            return None;
        }
        let dir = tempfile::tempdir().ok()?;
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: mount -t tmpfs failed");
            return None;
        }
        Some(Tmpfs { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg(self.dir.path())
            .status();
    }
}

#[test]
fn ctrl_c_during_the_dry_run_ends_it_at_once_and_the_rig_is_never_started() {
    let _turn = serial();
    // A dry run of a million heartbeats: minutes, unless the interrupt ends it.
    let (cfg, rt) = config(&["realtime.ping_count=1000000"]);
    let server = serve(&cfg, &rt, 1);
    let out = tempfile::tempdir().unwrap();
    let opts = options(server.addr, out.path());
    let stop = opts.stop.clone();
    let press = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(2000));
        stop.store(true, Ordering::SeqCst);
    });
    let report = dss_rt::run(&cfg, &rt, &opts, &|_, _| {}).unwrap();
    press.join().unwrap();
    server.stop.store(true, Ordering::SeqCst);
    let session = server.handle.join().unwrap();
    let s = &report.summary;
    let o = s.outcome.as_ref().expect("an outcome");
    assert_eq!(o.kind, OutcomeKind::Aborted(AbortCause::Interrupted));
    assert_eq!(s.interlock.as_deref(), Some("interrupted"));
    assert!(o.reason.contains("not started"), "{:?}", o.reason);
    assert!(s.timing.is_none() && s.stop.is_none(), "no test ran");
    assert!(
        s.link.stats.heartbeats_sent < 1_000_000,
        "the dry run was cut short ({} heartbeats)",
        s.link.stats.heartbeats_sent
    );
    assert!(!s.dry_run.passed);
    assert!(!s.dry_run.checks.iter().any(|c| c.name == "round trip"));
    // Interrupted before or during the session: either way the rig never started.
    if let Some(r) = session {
        assert!(!r.started, "the rig was started: {r:?}");
        assert_eq!(r.commands, 0);
    }
    assert!(
        !timeseries(out.path()).exists(),
        "no log of a test that did not run"
    );
    assert!(out.path().join("summary.json").exists());
}

#[test]
fn a_folder_without_room_for_the_log_fails_the_dry_run_before_the_rig_starts() {
    let _turn = serial();
    let Some(fs) = Tmpfs::mount("200k") else {
        return;
    };
    let (cfg, rt) = config(&[]);
    let server = serve(&cfg, &rt, 1);
    let out = fs.path().join("run");
    let report = dss_rt::run(&cfg, &rt, &options(server.addr, &out), &|_, _| {}).unwrap();
    let session = server.finish();
    let s = &report.summary;
    assert!(
        s.outcome.is_none() && !s.dry_run.passed,
        "the dry run failed"
    );
    let storage = s
        .dry_run
        .checks
        .iter()
        .find(|c| c.name == "storage")
        .expect("a storage check");
    assert!(!storage.ok);
    assert!(storage.detail.contains("MB free"), "{}", storage.detail);
    let why = s.dry_run.failure().expect("a failed check");
    assert!(why.contains("storage"), "{why}");
    assert!(!session.started, "the rig was started");
    assert!(!timeseries(&out).exists());
}

/// Fill the filesystem of `dir` once the log has grown past `after` bytes, and keep it full
/// (taking any space given back) until `done`.
fn fill_when_running(log: PathBuf, dir: PathBuf, after: u64, done: Arc<AtomicBool>) {
    use std::io::Write;
    while !done.load(Ordering::Relaxed) && std::fs::metadata(&log).map_or(0, |m| m.len()) < after {
        std::thread::sleep(Duration::from_millis(5));
    }
    let Ok(mut f) = std::fs::File::create(dir.join("filler")) else {
        return;
    };
    let block = vec![0u8; 4096];
    while !done.load(Ordering::Relaxed) {
        if f.write(&block).is_err() {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

#[test]
fn a_disk_that_fills_up_stops_the_test_with_a_valid_log_and_the_summary_kept() {
    let _turn = serial();
    let Some(fs) = Tmpfs::mount("16m") else {
        return;
    };
    // No reservation, so that another writer can take the log's room during the test.
    let (cfg, rt) = config(&["duration=6", "realtime.preallocate=false"]);
    let server = serve(&cfg, &rt, 1);
    let out = fs.path().join("run");
    let done = Arc::new(AtomicBool::new(false));
    let filler = {
        let (log, dir, done) = (timeseries(&out), fs.path().to_path_buf(), done.clone());
        std::thread::spawn(move || fill_when_running(log, dir, 200_000, done))
    };
    let report = dss_rt::run(&cfg, &rt, &options(server.addr, &out), &|_, _| {}).unwrap();
    done.store(true, Ordering::Relaxed);
    filler.join().unwrap();
    let session = server.finish();
    let s = &report.summary;
    let o = s.outcome.as_ref().expect("an outcome");
    assert_eq!(o.kind, OutcomeKind::Aborted(AbortCause::LogFailed), "{o:?}");
    assert_eq!(s.interlock.as_deref(), Some("log_failed"));
    let log = s.log.as_ref().unwrap();
    let err = log.error.as_deref().expect("the log's error");
    assert!(err.contains("No space left"), "{err}");
    // The test stopped the controlled way: ramped to the safe position, the rig told.
    let stop = s.stop.as_ref().unwrap();
    assert!(stop.reached, "{stop:?}");
    assert!(
        session.started && session.end.contains("bye"),
        "{session:?}"
    );
    // The log is a valid CSV of whole rows, the first ones of the test, in order.
    let csv = Csv::read(&timeseries(&out));
    let n = csv.rows.len();
    assert!(n > 100 && n < 6000, "{n} rows");
    assert_eq!(
        log.bytes,
        std::fs::metadata(timeseries(&out)).unwrap().len()
    );
    let t = csv.values("t_s");
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    // The evaluation still covers the test (the logger kept the channels in memory).
    assert!(s.evaluation.is_some());
    // summary.json went where there was room, whole.
    eprintln!(
        "log: {n} rows, {err}; summary fallback: {:?}",
        report.summary_fallback
    );
    let path = match &report.summary_fallback {
        Some(fb) => fb.path.clone().expect("a fallback file"),
        None => out.join("summary.json"),
    };
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["interlock"], "log_failed");
    if report.summary_fallback.is_some() {
        assert!(!path.starts_with(fs.path()));
        std::fs::remove_file(&path).unwrap();
    }
}
