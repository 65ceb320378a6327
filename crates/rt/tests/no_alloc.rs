//! The real-time loop allocates nothing: a counting global allocator keeps a count per thread, and
//! the loop reads its own thread's count at its first and its last test sample (the runner's
//! `alloc_probe`). Everything from the sample's wait to the next measurement — the engine's sample,
//! the safety checks, the command's datagram, the row pushed to the logger, heartbeats, the link's
//! receive path — runs on that thread.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;

struct Counting;

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the thread-local may already be gone while a thread is being torn down.
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_on_this_thread() -> u64 {
    COUNT.with(|c| c.get())
}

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
