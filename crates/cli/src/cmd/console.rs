//! `--console ADDR` of `dss run` and `dss simulate`: the live operator console
//! ([`dss_rt::console`]), its address and STOP token printed at start.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use dss_rt::console::Console;

/// The console's options.
#[derive(clap::Args, Debug, Clone)]
pub struct ConsoleArgs {
    /// Serve the live console on ADDR (e.g. 127.0.0.1:8088): the signals, the phase, the
    /// interlocks, the lateness histogram, the link statistics and the outcome in a browser, and
    /// a STOP button (the controlled stop) that needs the token printed at start. Loopback only
    /// unless --console-remote; requests from other origins are refused.
    #[arg(long, value_name = "ADDR")]
    pub console: Option<SocketAddr>,
    /// Let the console listen on a non-loopback address.
    #[arg(long)]
    pub console_remote: bool,
    /// Keep the console up this many seconds after the test, so that the page shows the outcome.
    #[arg(long, default_value_t = 3.0, value_name = "S")]
    pub console_linger: f64,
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
    Ok(Some(c))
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
