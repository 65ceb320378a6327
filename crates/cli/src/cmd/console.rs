//! `--console ADDR` of `dss run`, `dss simulate` and `dss rig serve`: the live operator console
//! ([`dss_rt::console`], the rig's side [`dss_rt::console::rig`]), its address and STOP token
//! printed at start.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use dss_rt::console::Console;
use dss_rt::console::rig::RigConsole;

/// The console's options.
#[derive(clap::Args, Debug, Clone)]
pub struct ConsoleArgs {
    /// Serve the live console on ADDR (e.g. 127.0.0.1:8088): the signals, the phase, the
    /// interlocks and their margins, the lateness histogram, the link statistics and the outcome
    /// in a browser (for `dss rig serve`: the commands received against the rig's response, the
    /// watchdog, the faults injected), and a STOP button (the controlled stop; on the rig's side
    /// the rig ramps to rest) that needs the token printed at start. Loopback only unless
    /// --console-remote; requests from other origins are refused. The console's threads run at
    /// SCHED_IDLE and, for `dss run`, off the loop's CPU (realtime.cpu).
    #[arg(long, value_name = "ADDR")]
    pub console: Option<SocketAddr>,
    /// Let the console listen on a non-loopback address.
    #[arg(long)]
    pub console_remote: bool,
    /// Keep the console up this many seconds after the test, so that the page shows the outcome.
    #[arg(long, default_value_t = 3.0, value_name = "S")]
    pub console_linger: f64,
    /// Before the test starts, wait up to this many seconds for a page to connect to the
    /// console (0: start at once). A rehearsal or a test in a loaded lab does not begin unseen.
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub console_wait: f64,
}

impl ConsoleArgs {
    fn wait(&self, wait: impl Fn(Duration) -> bool) {
        if self.console_wait > 0.0 {
            eprintln!(
                "console: waiting up to {} s for a page to connect",
                self.console_wait
            );
            if !wait(Duration::from_secs_f64(self.console_wait.min(3600.0))) {
                eprintln!("console: no page connected; starting anyway");
            }
        }
    }
}

/// Starts the console if asked and prints where it is and the STOP token (on stderr, so that stdout stays the results).
pub fn start(
    args: &ConsoleArgs,
    stop: Arc<AtomicBool>,
    sample_time: f64,
    title: &str,
) -> anyhow::Result<Option<Console>> {
    let Some(addr) = args.console else {
        return Ok(None);
    };
    let c = Console::start(addr, args.console_remote, stop, sample_time, title)?;
    eprintln!("console: http://{}/  STOP token: {}", c.addr(), c.token());
    args.wait(|d| c.wait_for_viewer(d));
    Ok(Some(c))
}

/// The rig's console of `dss rig serve`, if asked; prints where it is and the STOP token.
pub fn start_rig(
    args: &ConsoleArgs,
    stop: Arc<AtomicBool>,
    sample_time: f64,
    title: &str,
) -> anyhow::Result<Option<RigConsole>> {
    let Some(addr) = args.console else {
        return Ok(None);
    };
    let c = RigConsole::start(addr, args.console_remote, stop, sample_time, title)?;
    eprintln!("console: http://{}/  STOP token: {}", c.addr(), c.token());
    args.wait(|d| c.wait_for_viewer(d));
    Ok(Some(c))
}

/// The rig's console after the last session: lingers, reports dropped samples.
pub fn finish_rig(console: Option<RigConsole>, args: &ConsoleArgs) {
    if let Some(c) = console {
        c.close(Duration::from_secs_f64(
            args.console_linger.clamp(0.0, 600.0),
        ));
        if c.dropped() > 0 {
            eprintln!(
                "console: {} sample(s) dropped (the page fell behind; the rig did not)",
                c.dropped()
            );
        }
    }
}

/// Shows the outcome on the page and lingers.
pub fn finish(console: Option<Console>, args: &ConsoleArgs, outcome: &serde_json::Value) {
    if let Some(c) = console {
        c.finish(outcome);
        c.close(Duration::from_secs_f64(
            args.console_linger.clamp(0.0, 600.0),
        ));
        if c.dropped() > 0 {
            eprintln!(
                "console: {} frame(s) dropped (the page fell behind; the test did not)",
                c.dropped()
            );
        }
    }
}
