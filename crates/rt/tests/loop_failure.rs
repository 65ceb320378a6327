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
    // A run that a stall of this VM stopped before the bug struck (a lost link at 0.4 s once,
    // with 36 missed deadlines) is tried again, up to three times, saying so.
    let (err, session) = (1..=3)
        .find_map(|attempt| {
            CALLS.store(0, Ordering::Relaxed);
            let dir = tempfile::tempdir().unwrap();
            let server = serve(&cfg, &rt, 1);
            let mut opts = options(server.addr, dir.path());
            opts.alloc_probe = Some(probe_that_panics);
            let result = dss_rt::run(&cfg, &rt, &opts, &|_, _| {});
            let session = server.finish();
            match result {
                Err(e) => Some((e, session)),
                Ok(r) if starved(&r) && attempt < 3 => {
                    eprintln!(
                        "attempt {attempt}: {:?} before the bug, starved; again",
                        r.summary.outcome
                    );
                    None
                }
                Ok(r) => panic!("the loop's panic was not returned: {:?}", r.summary.outcome),
            }
        })
        .expect("the last attempt returns or fails");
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
