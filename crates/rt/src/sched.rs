//! Real-time scheduling of the calling thread: `SCHED_FIFO` priority, CPU pinning, locked memory
//! and a 1 ns timer slack — each where the system permits it, with a clear warning where it does
//! not (the test still runs, with worse timing).
//!
//! * `SCHED_FIFO` at `priority` (1–99): the thread preempts every normal thread on its CPU. Needs
//!   root, `CAP_SYS_NICE` or an `RLIMIT_RTPRIO` (`ulimit -r`) at least `priority`. Linux throttles
//!   real-time threads to `/proc/sys/kernel/sched_rt_runtime_us` per second (95 % by default),
//!   which keeps a runaway loop from locking the machine.
//! * CPU pinning (`sched_setaffinity`): the thread stays on one CPU (cache, no migrations). Best
//!   with that CPU kept free of other work (`isolcpus`, or simply an idle machine).
//! * `mlockall(MCL_CURRENT)`: every page the process has mapped when the loop starts — its
//!   buffers, the ring to the logger, the loop thread's whole stack — is made resident and stays
//!   so: no page fault on the real-time path. Later allocations (the logging thread's) are not
//!   locked: they are not on the real-time path, and with `MCL_FUTURE` a low `RLIMIT_MEMLOCK`
//!   could make one of them fail mid-test. Process-wide. Needs `CAP_IPC_LOCK` or a large enough
//!   `RLIMIT_MEMLOCK` (`ulimit -l`).
//! * `PR_SET_TIMERSLACK` = 1 ns: normal threads have their timed sleeps rounded up by 50 µs so the
//!   kernel can batch wake-ups; the loop needs them exact.
//!
//! # Reference
//! Linux man-pages: sched(7), sched_setscheduler(2), sched_setaffinity(2), mlockall(2),
//! prctl(2) `PR_SET_TIMERSLACK`.

use serde::Serialize;

/// What to ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ThreadSetup {
    /// `SCHED_FIFO` priority (1–99); 0 = do not ask.
    pub priority: u8,
    /// CPU to pin the thread to; `None` = do not pin.
    pub cpu: Option<usize>,
    /// `mlockall` the process.
    pub lock_memory: bool,
}

/// What was granted.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ThreadReport {
    /// `SCHED_FIFO` priority granted (None: normal scheduling).
    pub priority: Option<u8>,
    /// CPU the thread is pinned to.
    pub cpu: Option<usize>,
    /// Memory locked.
    pub memory_locked: bool,
    /// Timer slack set to 1 ns.
    pub timer_slack_1ns: bool,
    /// What could not be done, and what to do about it.
    pub warnings: Vec<String>,
}

/// Number of CPUs online.
pub fn online_cpus() -> usize {
    // SAFETY: sysconf takes a name constant only.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    if n > 0 { n as usize } else { 1 }
}

fn errno() -> std::io::Error {
    std::io::Error::last_os_error()
}

/// Keep the calling thread off `cpu` (the real-time loop's): its affinity becomes every other
/// online CPU. With a non-preemptible kernel (`PREEMPT_NONE`, common on servers and VMs) a thread
/// in a long system call — the logger writing its file — delays a real-time thread waiting to run
/// on the same CPU until the call yields, for milliseconds; off that CPU it cannot. Returns false
/// (and changes nothing) when there is no other CPU or the call fails.
pub fn avoid_cpu(cpu: usize) -> bool {
    let n = online_cpus();
    if n < 2 || cpu >= libc::CPU_SETSIZE as usize {
        return false;
    }
    // SAFETY: a zeroed cpu_set_t is a valid empty set; indices are below CPU_SETSIZE;
    // sched_setaffinity(0, …) applies to the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for c in (0..n.min(libc::CPU_SETSIZE as usize)).filter(|&c| c != cpu) {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
    }
}

/// Make the calling thread yield to the real-time loop: `SCHED_IDLE` (it runs only when no
/// normal or real-time thread wants its CPU, and a waking normal thread preempts it at once), or
/// where that is refused nice 19; and, where `loop_cpu` is given and there is another CPU, kept
/// off the loop's CPU ([`avoid_cpu`]). For the threads that serve the live console, which must
/// never slow the loop. Returns what was granted.
pub fn yield_to_loop(loop_cpu: Option<usize>) -> Background {
    // SAFETY: a zeroed sched_param (priority 0, the only one SCHED_IDLE takes); pid 0 = the
    // calling thread.
    let idle = unsafe {
        let param: libc::sched_param = std::mem::zeroed();
        libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) == 0
    };
    // SAFETY: setpriority on the calling thread (who = 0: with PRIO_PROCESS the calling thread
    // on Linux); no pointers.
    let nice = !idle && unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) } == 0;
    let off_cpu = loop_cpu.is_some_and(avoid_cpu);
    Background {
        idle,
        nice,
        off_cpu,
    }
}

/// What [`yield_to_loop`] granted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Background {
    /// `SCHED_IDLE`.
    pub idle: bool,
    /// nice 19 (where `SCHED_IDLE` was refused).
    pub nice: bool,
    /// Kept off the loop's CPU.
    pub off_cpu: bool,
}

/// The calling thread's scheduling policy (`libc::SCHED_OTHER`, `SCHED_IDLE`, `SCHED_FIFO`, …).
pub fn policy() -> i32 {
    // SAFETY: pid 0 = the calling thread; no pointers.
    unsafe { libc::sched_getscheduler(0) }
}

/// The calling thread's CPU affinity, to put back later.
pub struct SavedAffinity(libc::cpu_set_t);

impl SavedAffinity {
    /// Read the calling thread's affinity (None if the call fails).
    pub fn save() -> Option<Self> {
        // SAFETY: a zeroed cpu_set_t is a valid out-buffer of the size given.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            (libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) == 0)
                .then_some(SavedAffinity(set))
        }
    }

    /// Give the calling thread this affinity again.
    pub fn restore(&self) {
        // SAFETY: a valid cpu_set_t of the size given.
        unsafe {
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &self.0);
        }
    }
}

/// Apply `setup` to the calling thread.
pub fn apply(setup: &ThreadSetup) -> ThreadReport {
    let mut r = ThreadReport::default();
    // SAFETY: prctl with PR_SET_TIMERSLACK takes an unsigned long; no pointers.
    let slack = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    r.timer_slack_1ns = slack == 0;
    if slack != 0 {
        r.warnings.push(format!(
            "timer slack could not be set to 1 ns ({}): sleeps may overshoot by up to 50 µs",
            errno()
        ));
    }
    if let Some(cpu) = setup.cpu {
        let n = online_cpus();
        if cpu >= libc::CPU_SETSIZE as usize || cpu >= n {
            r.warnings.push(format!(
                "CPU {cpu} does not exist (this machine has {n} online, 0 to {}): the loop is not pinned",
                n.saturating_sub(1)
            ));
        } else {
            // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET indexes within it
            // (checked above); sched_setaffinity(0, …) applies to the calling thread.
            let ok = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
            };
            if ok {
                r.cpu = Some(cpu);
            } else {
                r.warnings.push(format!(
                    "could not pin the loop to CPU {cpu} ({}): it may migrate between CPUs",
                    errno()
                ));
            }
        }
    }
    if setup.lock_memory {
        // SAFETY: mlockall takes flags only.
        let ok = unsafe { libc::mlockall(libc::MCL_CURRENT) } == 0;
        r.memory_locked = ok;
        if !ok {
            r.warnings.push(format!(
                "memory could not be locked (mlockall: {}): a page fault may stall the loop; \
                 grant CAP_IPC_LOCK or raise `ulimit -l`",
                errno()
            ));
        }
    }
    if setup.priority > 0 {
        let prio = i32::from(setup.priority.min(99));
        let param = libc::sched_param {
            sched_priority: prio,
        };
        // SAFETY: pthread_self() is the calling thread; `param` is a valid sched_param.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            r.priority = Some(prio as u8);
        } else {
            r.warnings.push(format!(
                "real-time priority not permitted (SCHED_FIFO {prio}: {}): the loop runs with \
                 normal scheduling and its timing will suffer under load; run as root, grant \
                 CAP_SYS_NICE (setcap cap_sys_nice+ep) or raise `ulimit -r` to {prio}",
                std::io::Error::from_raw_os_error(rc)
            ));
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_cpu_is_a_warning_not_an_error() {
        let r = std::thread::spawn(|| {
            apply(&ThreadSetup {
                priority: 0,
                cpu: Some(100_000),
                lock_memory: false,
            })
        })
        .join()
        .unwrap();
        assert_eq!(r.cpu, None);
        assert!(r.warnings.iter().any(|w| w.contains("does not exist")));
        assert_eq!(r.priority, None);
    }

    #[test]
    fn pinning_to_cpu_0_works_or_says_why() {
        let r = std::thread::spawn(|| {
            apply(&ThreadSetup {
                priority: 0,
                cpu: Some(0),
                lock_memory: false,
            })
        })
        .join()
        .unwrap();
        assert!(r.cpu == Some(0) || !r.warnings.is_empty());
    }
}
