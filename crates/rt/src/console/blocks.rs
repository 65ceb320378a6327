//! The console's cost to the loop, measured **in one run** (`dss run --console-blocks S`, a
//! diagnostic option, hidden from `--help`): the console's streaming is switched on and off in
//! alternating blocks of `S` seconds of test time (block 0 on, block 1 off, …) and the loop's
//! figures are kept per block, so that the on and off states meet the same machine, the same
//! load and the same stalls, a few seconds apart.
//!
//! * **Off** means the console streams nothing: the tap sends no rows, the frames' thread encodes
//!   and publishes no frames, the event streams write nothing (their reader idles). The tap's
//!   per-row histogram and peaks (a few atomics on the logging thread) go on in both states.
//! * The switch is made on the logging thread when it sees the first row of a block (its `t_s`),
//!   a few milliseconds after the loop ran it; the first [`GUARD_S`] of every block (at most a
//!   quarter of it) are left out of the lateness figures, so that the console's last frames of
//!   an on block do not count against the off block after it.
//! * Per block: the wake-up lateness (`lateness_s`) and the command's time after its deadline
//!   (`compute_s`) of every test row, the deadlines missed (`compute_s` beyond the budget that
//!   `summary.json` reports), and the **loop thread's own CPU time per step**: its run time from
//!   `/proc/self/task/TID/schedstat` (nanoseconds, the scheduler's clock of that thread alone;
//!   the thread found by its name `dss-rt-loop`) over the block's wall time, times the sample
//!   time. A stall of the VM lengthens lateness but not the thread's CPU time.
//! * [`Blocks::report`] pairs each on block with the off block after it and gives the paired
//!   differences (on − off) of missed deadlines, lateness p99 and CPU per step: their median and
//!   range, and in how many pairs the on block was worse.
//!
//! The loop itself runs the same code in both states; what differs is the console's threads
//! (at `SCHED_IDLE`, off the loop's CPU where there is another) and its reader.

use std::time::Instant;

/// Lateness figures skip this much of the start of every block (or a quarter of it if less).
pub const GUARD_S: f64 = 0.1;

/// One block of test time, its state and the loop's figures over it.
#[derive(Debug, Clone)]
struct Block {
    index: u64,
    on: bool,
    /// Test rows seen.
    rows: u64,
    /// `lateness_s` and `compute_s` of the rows after the guard.
    lateness: Vec<f64>,
    compute: Vec<f64>,
    /// Loop thread's run time (ns) and the wall clock when the block began.
    cpu0: Option<u64>,
    wall0: Instant,
    /// The same at its end (the first row of the next block, or the end of the test).
    cpu1: Option<u64>,
    wall1: Option<Instant>,
}

/// The block measurement (see the module's documentation): fed every row on the logging thread.
#[derive(Debug)]
pub struct Blocks {
    block_s: f64,
    sample_time: f64,
    blocks: Vec<Block>,
    loop_cpu: LoopCpu,
}

impl Blocks {
    /// Blocks of `block_s` seconds of a test at `sample_time`; `None` for a block shorter than
    /// ten samples or not finite.
    pub fn new(block_s: f64, sample_time: f64) -> Option<Blocks> {
        (block_s.is_finite() && sample_time > 0.0 && block_s >= 10.0 * sample_time).then(|| {
            Blocks {
                block_s,
                sample_time,
                blocks: Vec::new(),
                loop_cpu: LoopCpu::default(),
            }
        })
    }

    /// The block length (s).
    pub fn block_s(&self) -> f64 {
        self.block_s
    }

    /// One row of the log: its time `t` (s), `phase` (0: the test), `lateness_s` and
    /// `compute_s`. Whether the console streams now (rows outside the test: yes).
    pub fn row(&mut self, t: f64, phase: f64, lateness: f64, compute: f64) -> bool {
        if phase != 0.0 || !t.is_finite() {
            self.close();
            return true;
        }
        let index = (t / self.block_s).floor().max(0.0) as u64;
        if self.blocks.last().is_none_or(|b| b.index != index) {
            self.close();
            let rows = (self.block_s / self.sample_time).ceil() as usize + 1;
            self.blocks.push(Block {
                index,
                on: index % 2 == 0,
                rows: 0,
                lateness: Vec::with_capacity(rows),
                compute: Vec::with_capacity(rows),
                cpu0: self.loop_cpu.read(),
                wall0: Instant::now(),
                cpu1: None,
                wall1: None,
            });
        }
        let guard = GUARD_S.min(self.block_s / 4.0);
        let Some(b) = self.blocks.last_mut() else {
            return true;
        };
        b.rows += 1;
        if t - index as f64 * self.block_s >= guard {
            b.lateness.push(lateness);
            b.compute.push(compute);
        }
        b.on
    }

    /// Ends the open block (if any) now.
    fn close(&mut self) {
        let cpu = self.loop_cpu.read();
        if let Some(b) = self.blocks.last_mut().filter(|b| b.wall1.is_none()) {
            b.cpu1 = cpu;
            b.wall1 = Some(Instant::now());
        }
    }

    /// The figures per block and the paired differences, deadlines missed where `compute_s`
    /// exceeds `budget_s`. Blocks with fewer than 90 % of a block's rows (the last, cut by the
    /// end of the test) are left out.
    pub fn report(&mut self, budget_s: f64) -> BlocksReport {
        self.close();
        let full = 0.9 * self.block_s / self.sample_time;
        let figures: Vec<BlockFigures> = self
            .blocks
            .iter()
            .filter(|b| b.rows as f64 >= full)
            .map(|b| {
                let mut late = b.lateness.clone();
                late.sort_by(f64::total_cmp);
                let cpu = match (b.cpu0, b.cpu1, b.wall1) {
                    (Some(c0), Some(c1), Some(w1)) if w1 > b.wall0 => {
                        let wall = (w1 - b.wall0).as_secs_f64();
                        Some(c1.saturating_sub(c0) as f64 * 1e-9 / wall * self.sample_time)
                    }
                    _ => None,
                };
                BlockFigures {
                    index: b.index,
                    on: b.on,
                    rows: b.rows,
                    missed_deadlines: b.compute.iter().filter(|&&c| c > budget_s).count() as u64,
                    lateness_p50_s: quantile(&late, 0.5),
                    lateness_p99_s: quantile(&late, 0.99),
                    lateness_max_s: late.last().copied().unwrap_or(f64::NAN),
                    loop_cpu_per_step_s: cpu,
                }
            })
            .collect();
        // Each on block with the off block right after it.
        let pairs: Vec<(&BlockFigures, &BlockFigures)> = figures
            .windows(2)
            .filter(|w| w[0].on && !w[1].on && w[1].index == w[0].index + 1)
            .map(|w| (&w[0], &w[1]))
            .collect();
        let diff = |f: &dyn Fn(&BlockFigures) -> Option<f64>| -> Spread {
            Spread::of(
                pairs
                    .iter()
                    .filter_map(|(on, off)| Some(f(on)? - f(off)?))
                    .collect(),
            )
        };
        BlocksReport {
            block_s: self.block_s,
            guard_s: GUARD_S.min(self.block_s / 4.0),
            deadline_budget_s: budget_s,
            pairs: pairs.len(),
            missed_on_minus_off: diff(&|b| Some(b.missed_deadlines as f64)),
            lateness_p99_on_minus_off_s: diff(&|b| Some(b.lateness_p99_s)),
            loop_cpu_per_step_on_minus_off_s: diff(&|b| b.loop_cpu_per_step_s),
            on: StateTotals::of(figures.iter().filter(|b| b.on)),
            off: StateTotals::of(figures.iter().filter(|b| !b.on)),
            blocks: figures,
        }
    }
}

/// The `q` quantile of sorted values (nearest rank); NaN for none.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// The loop's figures over one block.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BlockFigures {
    /// Block number (block k covers test time k·S to (k+1)·S).
    pub index: u64,
    /// Whether the console streamed.
    pub on: bool,
    /// Test rows in the block.
    pub rows: u64,
    /// Rows (after the guard) whose `compute_s` exceeds the budget.
    pub missed_deadlines: u64,
    /// Wake-up lateness quantiles and maximum (after the guard).
    pub lateness_p50_s: f64,
    /// See [`lateness_p50_s`](Self::lateness_p50_s).
    pub lateness_p99_s: f64,
    /// See [`lateness_p50_s`](Self::lateness_p50_s).
    pub lateness_max_s: f64,
    /// The loop thread's CPU time per step (`None`: its clock could not be read).
    pub loop_cpu_per_step_s: Option<f64>,
}

/// Paired differences: how many, their median, smallest and largest, and in how many the on
/// block's figure was the larger.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Spread {
    /// Pairs with both figures.
    pub n: usize,
    /// Median (NaN for none).
    pub median: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Pairs with a positive difference (the on block worse).
    pub on_worse: usize,
}

impl Spread {
    fn of(mut d: Vec<f64>) -> Spread {
        d.retain(|v| v.is_finite());
        d.sort_by(f64::total_cmp);
        let median = match d.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => d[n / 2],
            n => 0.5 * (d[n / 2 - 1] + d[n / 2]),
        };
        Spread {
            n: d.len(),
            median,
            min: d.first().copied().unwrap_or(f64::NAN),
            max: d.last().copied().unwrap_or(f64::NAN),
            on_worse: d.iter().filter(|&&v| v > 0.0).count(),
        }
    }
}

/// The sums over the blocks of one state.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StateTotals {
    /// Blocks.
    pub blocks: usize,
    /// Test rows.
    pub rows: u64,
    /// Deadlines missed.
    pub missed_deadlines: u64,
    /// The largest lateness of any of its blocks.
    pub lateness_max_s: f64,
    /// The median over its blocks of the CPU per step.
    pub loop_cpu_per_step_median_s: f64,
}

impl StateTotals {
    fn of<'a>(blocks: impl Iterator<Item = &'a BlockFigures>) -> StateTotals {
        let (mut n, mut rows, mut missed, mut max) = (0, 0, 0, f64::NAN);
        let mut cpu = Vec::new();
        for b in blocks {
            n += 1;
            rows += b.rows;
            missed += b.missed_deadlines;
            max = max.max(b.lateness_max_s);
            cpu.extend(b.loop_cpu_per_step_s);
        }
        StateTotals {
            blocks: n,
            rows,
            missed_deadlines: missed,
            lateness_max_s: max,
            loop_cpu_per_step_median_s: Spread::of(cpu).median,
        }
    }
}

/// What [`Blocks::report`] found (`console_blocks.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct BlocksReport {
    /// Block length (s).
    pub block_s: f64,
    /// The start of every block left out of the lateness figures (s).
    pub guard_s: f64,
    /// A deadline is missed when `compute_s` exceeds this (s).
    pub deadline_budget_s: f64,
    /// Pairs (an on block and the off block after it).
    pub pairs: usize,
    /// Paired differences of missed deadlines.
    pub missed_on_minus_off: Spread,
    /// Paired differences of the lateness p99 (s).
    pub lateness_p99_on_minus_off_s: Spread,
    /// Paired differences of the loop thread's CPU time per step (s).
    pub loop_cpu_per_step_on_minus_off_s: Spread,
    /// Sums over the on blocks.
    pub on: StateTotals,
    /// Sums over the off blocks.
    pub off: StateTotals,
    /// Every full block.
    pub blocks: Vec<BlockFigures>,
}

impl BlocksReport {
    /// A few lines for the terminal.
    pub fn lines(&self) -> Vec<String> {
        let us = |v: f64| v * 1e6;
        vec![
            format!(
                "console blocks: {} pairs of {} s (on, then off; first {} s of each left out of lateness)",
                self.pairs, self.block_s, self.guard_s
            ),
            format!(
                "  on : {} blocks, {} missed deadlines, max lateness {:.0} us, loop CPU/step median {:.2} us",
                self.on.blocks,
                self.on.missed_deadlines,
                us(self.on.lateness_max_s),
                us(self.on.loop_cpu_per_step_median_s)
            ),
            format!(
                "  off: {} blocks, {} missed deadlines, max lateness {:.0} us, loop CPU/step median {:.2} us",
                self.off.blocks,
                self.off.missed_deadlines,
                us(self.off.lateness_max_s),
                us(self.off.loop_cpu_per_step_median_s)
            ),
            format!(
                "  on - off per pair: missed median {} [{} .. {}] (on worse in {}/{}); lateness p99 median {:.1} us [{:.1} .. {:.1}]; loop CPU/step median {:.3} us [{:.3} .. {:.3}] (on worse in {}/{})",
                self.missed_on_minus_off.median,
                self.missed_on_minus_off.min,
                self.missed_on_minus_off.max,
                self.missed_on_minus_off.on_worse,
                self.missed_on_minus_off.n,
                us(self.lateness_p99_on_minus_off_s.median),
                us(self.lateness_p99_on_minus_off_s.min),
                us(self.lateness_p99_on_minus_off_s.max),
                us(self.loop_cpu_per_step_on_minus_off_s.median),
                us(self.loop_cpu_per_step_on_minus_off_s.min),
                us(self.loop_cpu_per_step_on_minus_off_s.max),
                self.loop_cpu_per_step_on_minus_off_s.on_worse,
                self.loop_cpu_per_step_on_minus_off_s.n,
            ),
        ]
    }
}

/// The real-time loop thread's run time, read from `/proc/self/task/TID/schedstat` (its first
/// field: nanoseconds on the CPU), the thread found by its name once.
#[derive(Debug, Default)]
struct LoopCpu {
    tid: Option<String>,
}

/// The name the runner gives the loop's thread.
const LOOP_THREAD: &str = "dss-rt-loop";

impl LoopCpu {
    fn read(&mut self) -> Option<u64> {
        if self.tid.is_none() {
            self.tid = find_thread(LOOP_THREAD);
        }
        let tid = self.tid.as_ref()?;
        let text = std::fs::read_to_string(format!("/proc/self/task/{tid}/schedstat")).ok()?;
        text.split_whitespace().next()?.parse().ok()
    }
}

/// The id of this process's thread named `name`.
fn find_thread(name: &str) -> Option<String> {
    std::fs::read_dir("/proc/self/task")
        .ok()?
        .flatten()
        .find(|e| {
            std::fs::read_to_string(e.path().join("comm")).is_ok_and(|c| c.trim_end() == name)
        })
        .map(|e| e.file_name().to_string_lossy().into_owned())
}

/// The run time (ns) of the calling thread by the same clock as the loop thread's (`schedstat`),
/// for tests.
pub fn this_thread_cpu_ns() -> Option<u64> {
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    let text = std::fs::read_to_string(format!("/proc/self/task/{tid}/schedstat")).ok()?;
    text.split_whitespace().next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of `secs` of test at 1 kHz in blocks of 1 s: lateness 50 µs, or 900 µs every tenth
    /// row of an on block from its 300th, and `compute_s` the lateness plus 10 µs.
    fn feed(b: &mut Blocks, secs: f64) -> Vec<bool> {
        let n = (secs / 1e-3).round() as u64;
        (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let on_block = (k / 1000) % 2 == 0;
                let late = if on_block && k % 10 == 0 && k % 1000 >= 300 {
                    900e-6
                } else {
                    50e-6
                };
                b.row(t, 0.0, late, late + 10e-6)
            })
            .collect()
    }

    #[test]
    fn blocks_alternate_and_pairs_show_the_difference() {
        let mut b = Blocks::new(1.0, 1e-3).unwrap();
        let states = feed(&mut b, 6.5);
        // Block 0 on, 1 off, …: the state follows the row's time.
        assert!(states[0] && states[999] && !states[1000] && !states[1999] && states[2000]);
        // The controlled stop streams again and closes the last block.
        assert!(b.row(6.5, 1.0, 0.0, 0.0));
        let r = b.report(500e-6);
        // Six full blocks (the half block at the end is left out): three pairs.
        assert_eq!(r.blocks.len(), 6);
        assert_eq!(r.pairs, 3);
        assert_eq!((r.on.blocks, r.off.blocks), (3, 3));
        // On blocks: every tenth row from the 300th is late (70 per block); off blocks: none.
        assert_eq!(r.on.missed_deadlines, 210);
        assert_eq!(r.off.missed_deadlines, 0);
        assert_eq!(r.missed_on_minus_off.median, 70.0);
        assert_eq!(r.missed_on_minus_off.on_worse, 3);
        assert!((r.lateness_p99_on_minus_off_s.median - 850e-6).abs() < 1e-12);
        assert!((r.on.lateness_max_s - 900e-6).abs() < 1e-12);
        assert_eq!(r.on.rows, 3000);
        // The guard: the first 0.1 s of each block is not in the lateness figures.
        assert!(r.blocks.iter().all(|f| f.rows == 1000));
        assert_eq!(b.blocks[0].lateness.len(), 900);
        assert!(r.lines().len() == 4 && r.lines()[3].contains("on worse in 3/3"));
    }

    #[test]
    fn a_block_too_short_is_refused_and_outside_the_test_the_console_streams() {
        assert!(Blocks::new(0.005, 1e-3).is_none());
        assert!(Blocks::new(f64::NAN, 1e-3).is_none());
        let mut b = Blocks::new(1.5, 1e-3).unwrap();
        assert!(b.row(f64::NAN, 0.0, 0.0, 0.0));
        assert!(b.row(0.0, 1.0, 0.0, 0.0));
        assert!(b.report(5e-4).blocks.is_empty());
    }

    #[test]
    fn a_thread_cpu_clock_advances_with_work() {
        let Some(c0) = this_thread_cpu_ns() else {
            // No schedstat on this kernel: nothing to check here.
            return;
        };
        let mut x = 0u64;
        let t0 = Instant::now();
        while t0.elapsed().as_millis() < 30 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        let c1 = this_thread_cpu_ns().unwrap();
        assert!(c1 > c0, "{c0} -> {c1}");
        assert_eq!(find_thread("no-such-thread-name"), None);
    }
}
