//! The live console's threads yield to the real-time loop (issue 13 §1, "the console never slows
//! the loop"): every thread of the console runs at `SCHED_IDLE` (nice 19 where that is refused),
//! and the threads that work while
//! the test runs (the frames' encoder, the event stream's connection) keep off the loop's CPU
//! once the console is told it (`Console::keep_off_cpu`), where the machine has another CPU.
//! Its own test binary: the threads are found by name in `/proc/self/task`, and no other
//! console may run in the process.

use std::io::Write;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use dss_rt::console::Console;
use dss_rt::sched;

/// (thread id, name) of this process's threads whose name starts with `console-`.
fn console_threads() -> Vec<(i32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
        let Some(tid) = e.file_name().to_str().and_then(|s| s.parse::<i32>().ok()) else {
            continue;
        };
        let name = std::fs::read_to_string(e.path().join("comm")).unwrap_or_default();
        let name = name.trim().to_string();
        if name.starts_with("console-") {
            out.push((tid, name));
        }
    }
    out
}

fn policy_of(tid: i32) -> i32 {
    // SAFETY: no pointers; a thread id of this process.
    unsafe { libc::sched_getscheduler(tid) }
}

/// The nice value of a thread (0: the calling one).
fn nice_of(tid: i32) -> i32 {
    // SAFETY: no pointers; a thread id of this process.
    unsafe { libc::getpriority(libc::PRIO_PROCESS, tid as libc::id_t) }
}

/// `SCHED_IDLE`, or where a sandbox refuses it the fallback, nice 19 (which tells only when the
/// test itself does not run at nice 19).
fn yields(tid: i32) -> bool {
    policy_of(tid) == libc::SCHED_IDLE || (nice_of(tid) == 19 && nice_of(0) != 19)
}

fn may_run_on(tid: i32, cpu: usize) -> bool {
    // SAFETY: a zeroed cpu_set_t is a valid out-buffer of the size given.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        assert_eq!(
            libc::sched_getaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
            0
        );
        libc::CPU_ISSET(cpu, &set)
    }
}

#[test]
fn the_console_threads_run_idle_and_off_the_loop_cpu() {
    let stop = Arc::new(AtomicBool::new(false));
    let c = Console::start("127.0.0.1:0".parse().unwrap(), false, stop, 1e-3, "t").unwrap();
    let loop_cpu = sched::online_cpus() - 1;
    c.keep_off_cpu(Some(loop_cpu));
    let a = c.addr();
    // A page's event stream, kept open.
    let mut viewer = TcpStream::connect(a).unwrap();
    write!(viewer, "GET /events HTTP/1.1\r\nHost: {a}\r\n\r\n").unwrap();
    assert!(c.wait_for_viewer(Duration::from_secs(10)));
    let off = sched::online_cpus() >= 2;
    let t0 = Instant::now();
    loop {
        let threads = console_threads();
        let names: Vec<&str> = threads.iter().map(|(_, n)| n.as_str()).collect();
        let all_there = ["console-http", "console-frames", "console-conn"]
            .iter()
            .all(|n| names.contains(n));
        let idle = threads.iter().all(|&(tid, _)| yields(tid));
        let away = threads
            .iter()
            .filter(|(_, n)| n != "console-http")
            .all(|&(tid, _)| !off || !may_run_on(tid, loop_cpu));
        if all_there && idle && away {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "console threads {:?}: policies {:?} (SCHED_IDLE = {}), on the loop's CPU {loop_cpu}: {:?}",
            names,
            threads
                .iter()
                .map(|&(t, _)| policy_of(t))
                .collect::<Vec<_>>(),
            libc::SCHED_IDLE,
            threads
                .iter()
                .map(|&(t, _)| may_run_on(t, loop_cpu))
                .collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The test's own thread (the loop's side) is left as it was.
    assert_ne!(sched::policy(), libc::SCHED_IDLE);
    c.close(Duration::ZERO);
}
