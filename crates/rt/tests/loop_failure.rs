//! A real-time loop that panics mid-test: the rig is told how the test ended in the Bye, typed
//! (aborted, loop failed, at about the sample reached, with the panic's message), as every
//! other end is; `dss_rt::run` returns the failure.

mod common;

use std::sync::atomic::{AtomicU64, Ordering};

use common::*;

static CALLS: AtomicU64 = AtomicU64::new(0);

/// The runner's allocation probe, read by the loop once per test sample: it panics at the
/// 500th (t ≈ 0.5 s), as a bug in the loop would.
fn probe_that_panics() -> u64 {
    if CALLS.fetch_add(1, Ordering::Relaxed) == 500 {
        panic!("a bug in the loop");
    }
    0
}

#[test]
fn a_panicking_loop_tells_the_rig_a_typed_outcome() {
    let (cfg, rt) = config(&["duration=2"]);
    let dir = tempfile::tempdir().unwrap();
    let server = serve(&cfg, &rt, 1);
    let mut opts = options(server.addr, dir.path());
    opts.alloc_probe = Some(probe_that_panics);
    let err = dss_rt::run(&cfg, &rt, &opts, &|_, _| {}).unwrap_err();
    let session = server.finish();
    assert!(err.to_string().contains("a bug in the loop"), "{err}");
    let o = session
        .outcome
        .expect("the Bye told the rig a typed outcome");
    assert_eq!(o.exit_status(), dss::outcome::exit::ABORTED, "{o:?}");
    assert_eq!(
        o.kind,
        dss::outcome::OutcomeKind::Aborted(dss::outcome::AbortCause::LoopFailed),
        "{o:?}"
    );
    assert!(o.reason.contains("a bug in the loop"), "{}", o.reason);
    let at = o.stopped_at_s().unwrap();
    assert!((0.2..=1.0).contains(&at), "stopped at {at} s");
}
