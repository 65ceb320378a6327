//! The real-time loop allocates nothing: a counting global allocator keeps a count per thread, and
//! the loop reads its own thread's count at its first and its last test sample (the runner's
//! `alloc_probe`). Everything from the sample's wait to the next measurement — the engine's sample,
//! the safety checks, the command's datagram, the row pushed to the logger, heartbeats, the link's
//! receive path — runs on that thread.

mod common;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use common::*;
use counting_alloc::allocations_on_this_thread;

#[test]
fn the_loop_allocates_nothing_per_sample() {
    // With faults, so that the receive path's every branch runs: drops, duplicates, reordering,
    // corruption, late datagrams.
    let (cfg, rt) = config(&[
        "duration=1.5",
        "faults.drop=0.02",
        "faults.duplicate=0.02",
        "faults.reorder=0.02",
        "faults.corrupt=0.02",
        "faults.delay=0.0008",
        "faults.delay_fraction=0.02",
        "realtime.heartbeat_interval=0.01",
    ]);
    let dir = tempfile::tempdir().unwrap();
    let server = serve(&cfg, &rt, 1);
    let mut opts = options(server.addr, dir.path());
    opts.alloc_probe = Some(allocations_on_this_thread);
    let report = dss_rt::run(&cfg, &rt, &opts, &|_, _| {}).unwrap();
    let session = server.finish();
    let s = &report.summary;
    assert!(
        s.outcome.as_ref().unwrap().is_completed(),
        "{:?}",
        s.outcome
    );
    let st = &s.link.stats;
    assert!(
        st.duplicates > 0 && st.corrupt + st.malformed > 0 && st.late > 0,
        "{st:?}"
    );
    assert!(st.heartbeat_acks >= 100, "{st:?}");
    assert!(session.faults.dropped > 0);
    let allocations = s.timing.as_ref().unwrap().allocations_in_loop;
    assert_eq!(allocations, Some(0), "allocations in the loop");
}
