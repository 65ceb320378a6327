//! The real-time parts of a test description: the `[realtime]`, `[safety]` and `[faults]` tables,
//! read from the same TOML file as the rest of the test (which `dss::TestConfig` reads), with the
//! same `--set key.path=value` overrides.
//!
//! ```toml
//! [realtime]
//! priority = 80            # SCHED_FIFO priority of the loop thread (1–99; 0: do not ask)
//! cpu = "last"             # pin the loop to a CPU: an index, "last" (default) or "none"
//! lock_memory = true       # mlockall the process
//! spin = 100e-6            # s of busy-wait before each deadline
//! receive_guard = 50e-6    # s before the next instant by which a measurement must be in
//! heartbeat_interval = 0.1 # s
//! connect_timeout = 2.0    # s to open the session and to start
//! retry_interval = 0.05    # s between resends of Hello, Start, Bye
//! ping_count = 200         # heartbeats of the dry run's link check
//! max_rtt = 0.0004         # s: the dry run fails if the round trip's 99th percentile is above
//!                          #    (keep it below tick_phase·T − receive_guard: 450 µs at 1 kHz)
//! rehearse = true          # dry run: rehearse the test offline and check its peaks against [safety]
//! truth_channels = true    # ask a virtual rig for its noise-free x_p, f_p (recorded as *_true)
//! missing = "extrapolate"  # a measurement not in time: the line through the last two, or "hold"
//! log_buffer = 30.0        # s of samples the ring buffer to the logging thread holds
//! preallocate = true       # dry run: reserve the whole log's space on disk (fallocate)
//! latency_probe = 1.0      # dry run: s of measuring this machine's wake-up lateness (0: skip)
//! # max_wake_lateness      # dry run fails if that lateness's p99 is above (s; default: one T)
//! # the rig server (dss rig serve):
//! tick_phase = 0.5         # fraction of T after t_k at which the rig applies command k
//! watchdog = 0.05          # s without a command after which the rig trips and ramps to rest
//! session_timeout = 2.0    # s of silence after which the rig gives a session up
//! ```
//!
//! `[safety]`: see [`crate::safety`]; `[faults]`: see [`crate::faults`]; `[link]` (the protocol,
//! and the raw profile's layout): see [`crate::raw`]. Every key may be left
//! out (the values above are the defaults). Unknown keys are errors.

use std::path::{Path, PathBuf};

use dss::TestConfig;
use serde::{Deserialize, Serialize};

use crate::RtError;
use crate::faults::FaultSpec;
use crate::raw::RawSpec;
use crate::safety::SafetySpec;
use crate::sched::{ThreadSetup, online_cpus};
use crate::server::ServerOptions;
use crate::udp_rig::{Missing, UdpRigOptions};

/// The longest timeout, interval or settling time (s) the tables accept: one hour.
pub const MAX_WAIT_S: f64 = 3600.0;

/// The top-level tables that belong to `dss-rt`.
pub const TABLES: [&str; 4] = ["realtime", "safety", "faults", "link"];

/// Which CPU the loop is pinned to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CpuChoice {
    /// This CPU.
    Index(usize),
    /// `"last"` or `"none"`.
    Named(String),
}

impl Default for CpuChoice {
    fn default() -> Self {
        CpuChoice::Named("last".into())
    }
}

impl CpuChoice {
    /// The CPU index, or None for no pinning.
    pub fn resolve(&self) -> Option<usize> {
        match self {
            CpuChoice::Index(i) => Some(*i),
            CpuChoice::Named(s) if s == "last" => Some(online_cpus().saturating_sub(1)),
            CpuChoice::Named(_) => None,
        }
    }
}

/// The `[realtime]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeSpec {
    /// SCHED_FIFO priority (0: do not ask).
    #[serde(default = "d_priority")]
    pub priority: u8,
    /// CPU pinning.
    #[serde(default)]
    pub cpu: CpuChoice,
    /// mlockall.
    #[serde(default = "d_true")]
    pub lock_memory: bool,
    /// Busy-wait before each deadline (s).
    #[serde(default = "d_spin")]
    pub spin: f64,
    /// Guard before the next instant (s).
    #[serde(default = "d_guard")]
    pub receive_guard: f64,
    /// Heartbeat interval (s).
    #[serde(default = "d_heartbeat")]
    pub heartbeat_interval: f64,
    /// Time to open the session and to start (s).
    #[serde(default = "d_connect")]
    pub connect_timeout: f64,
    /// Resend interval (s).
    #[serde(default = "d_retry")]
    pub retry_interval: f64,
    /// Heartbeats of the dry run.
    #[serde(default = "d_ping")]
    pub ping_count: u32,
    /// Largest acceptable 99th-percentile round trip (s).
    #[serde(default = "d_max_rtt")]
    pub max_rtt: f64,
    /// Rehearse offline in the dry run.
    #[serde(default = "d_true")]
    pub rehearse: bool,
    /// Ask for a virtual rig's noise-free channels.
    #[serde(default = "d_true")]
    pub truth_channels: bool,
    /// What stands in for a measurement that did not arrive in time.
    #[serde(default)]
    pub missing: Missing,
    /// Seconds of samples the log ring buffer holds.
    #[serde(default = "d_log")]
    pub log_buffer: f64,
    /// Reserve the whole log's space before the test (`fallocate`).
    #[serde(default = "d_true")]
    pub preallocate: bool,
    /// Seconds of wake-up lateness measured in the dry run (0: none).
    #[serde(default = "d_probe")]
    pub latency_probe: f64,
    /// The dry run fails if the measured wake-up lateness's 99th percentile is above this (s);
    /// `None`: one sample time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wake_lateness: Option<f64>,
    /// Rig server: tick phase (fraction of T).
    #[serde(default = "d_phase")]
    pub tick_phase: f64,
    /// Rig server: watchdog (s).
    #[serde(default = "d_watchdog")]
    pub watchdog: f64,
    /// Rig server: session timeout (s).
    #[serde(default = "d_session")]
    pub session_timeout: f64,
}

fn d_priority() -> u8 {
    80
}
fn d_true() -> bool {
    true
}
fn d_spin() -> f64 {
    100e-6
}
fn d_guard() -> f64 {
    50e-6
}
fn d_heartbeat() -> f64 {
    0.1
}
fn d_connect() -> f64 {
    2.0
}
fn d_retry() -> f64 {
    0.05
}
fn d_ping() -> u32 {
    200
}
fn d_max_rtt() -> f64 {
    400e-6
}
fn d_log() -> f64 {
    30.0
}
fn d_probe() -> f64 {
    1.0
}
fn d_phase() -> f64 {
    0.5
}
fn d_watchdog() -> f64 {
    0.05
}
fn d_session() -> f64 {
    2.0
}

impl Default for RealtimeSpec {
    fn default() -> Self {
        Self {
            priority: d_priority(),
            cpu: CpuChoice::default(),
            lock_memory: true,
            spin: d_spin(),
            receive_guard: d_guard(),
            heartbeat_interval: d_heartbeat(),
            connect_timeout: d_connect(),
            retry_interval: d_retry(),
            ping_count: d_ping(),
            max_rtt: d_max_rtt(),
            rehearse: true,
            truth_channels: true,
            missing: Missing::Extrapolate,
            log_buffer: d_log(),
            preallocate: true,
            latency_probe: d_probe(),
            max_wake_lateness: None,
            tick_phase: d_phase(),
            watchdog: d_watchdog(),
            session_timeout: d_session(),
        }
    }
}

/// Everything `dss-rt` reads from a description.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtSettings {
    /// `[realtime]`.
    #[serde(default)]
    pub realtime: RealtimeSpec,
    /// `[safety]`.
    #[serde(default)]
    pub safety: SafetySpec,
    /// `[faults]`.
    #[serde(default)]
    pub faults: FaultSpec,
    /// `[link]`: the protocol of the link to the rig, and the raw profile's layout.
    #[serde(default)]
    pub link: RawSpec,
}

impl RtSettings {
    /// Check every value against the test (`ts` = its sample time); errors name the key.
    pub fn validate(&self, origin: &str, ts: f64) -> Result<(), RtError> {
        self.validate_realtime(ts)
            .map_err(|e| RtError::config(origin, e.key, e.reason))?;
        self.server_options(ts).validate(origin)?;
        self.safety.validate(origin)?;
        self.link
            .validate()
            .map_err(|e| RtError::config(origin, e.key, e.reason))?;
        dss_check::in_range("safety.settle", self.safety.settle, 0.0, MAX_WAIT_S)
            .map_err(|e| RtError::config(origin, e.key, e.reason))?;
        self.faults.validate(origin)
    }

    /// `[realtime]`: every number finite, of its sign and in its range (see the module
    /// documentation and docs/configuration.md).
    fn validate_realtime(&self, ts: f64) -> Result<(), dss_check::Invalid> {
        let r = &self.realtime;
        let k = dss_check::Keys::new("realtime");
        k.int_in_range("priority", r.priority, 0, 99)?;
        if let CpuChoice::Named(s) = &r.cpu {
            if s != "last" && s != "none" {
                return Err(k.invalid(
                    "cpu",
                    format!("must be a CPU index, \"last\" or \"none\", got \"{s}\""),
                ));
            }
        }
        for (key, v) in [
            ("heartbeat_interval", r.heartbeat_interval),
            ("connect_timeout", r.connect_timeout),
            ("retry_interval", r.retry_interval),
            ("watchdog", r.watchdog),
            ("session_timeout", r.session_timeout),
        ] {
            k.above_at_most(key, v, 0.0, MAX_WAIT_S)?;
        }
        k.above_at_most("max_rtt", r.max_rtt, 0.0, 1.0)?;
        for (key, v) in [("spin", r.spin), ("receive_guard", r.receive_guard)] {
            k.at_least_below(key, v, 0.0, ts)
                .map_err(|e| k.invalid(key, format!("below the sample time: {}", e.reason)))?;
        }
        k.int_in_range("ping_count", r.ping_count, 1, 1_000_000)?;
        k.positive("log_buffer", r.log_buffer)?;
        dss_check::sample_count("realtime.log_buffer", r.log_buffer, ts)?;
        k.above_at_most("tick_phase", r.tick_phase, 0.0, 1.0)?;
        if r.tick_phase >= 1.0 {
            return Err(k.invalid(
                "tick_phase",
                format!("must lie in (0, 1), got {}", r.tick_phase),
            ));
        }
        k.in_range("latency_probe", r.latency_probe, 0.0, 60.0)
            .map_err(|e| {
                k.invalid(
                    "latency_probe",
                    format!("a time from 0 (no measurement) to 60 s: {}", e.reason),
                )
            })?;
        if let Some(v) = r.max_wake_lateness {
            k.positive("max_wake_lateness", v)?;
        }
        if r.watchdog < ts {
            return Err(k.invalid(
                "watchdog",
                format!("must be at least one sample ({ts} s), got {}", r.watchdog),
            ));
        }
        Ok(())
    }

    /// The loop thread's scheduling.
    pub fn thread_setup(&self) -> ThreadSetup {
        ThreadSetup {
            priority: self.realtime.priority,
            cpu: self.realtime.cpu.resolve(),
            lock_memory: self.realtime.lock_memory,
        }
    }

    /// The controller end's link options at sample time `ts`.
    pub fn link_options(&self, ts: f64) -> UdpRigOptions {
        let r = &self.realtime;
        UdpRigOptions {
            sample_time: ts,
            connect_timeout: r.connect_timeout,
            retry_interval: r.retry_interval,
            receive_guard: r.receive_guard,
            heartbeat_interval: r.heartbeat_interval,
            link_loss: self.safety.link_loss,
            want_truth: r.truth_channels,
            missing: r.missing,
            client: format!("dss run ({})", env!("CARGO_PKG_VERSION")),
        }
    }

    /// The rig server's options at sample time `ts`.
    pub fn server_options(&self, ts: f64) -> ServerOptions {
        let r = &self.realtime;
        ServerOptions {
            tick_phase: r.tick_phase,
            watchdog_samples: ((r.watchdog / ts).round() as u32).max(1),
            session_timeout: r.session_timeout,
            safe_position: self.safety.safe_position,
            ramp_velocity: self.safety.ramp_velocity,
            ramp_acceleration: self.safety.ramp_acceleration,
            faults: self.faults.clone(),
        }
    }
}

/// Read a test description and its real-time tables, applying `--set` overrides to both.
pub fn load(path: &Path, overrides: &[String]) -> Result<(TestConfig, RtSettings), RtError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RtError::Io {
        what: format!("{origin}: cannot read"),
        source: e,
    })?;
    let base = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    from_toml(&text, &origin, &base, overrides)
}

/// The real-time tables of a description; the other keys belong to `dss::TestConfig`.
#[derive(Deserialize)]
struct RtTables {
    #[serde(default)]
    realtime: RealtimeSpec,
    #[serde(default)]
    safety: SafetySpec,
    #[serde(default)]
    faults: FaultSpec,
    #[serde(default)]
    link: RawSpec,
}

/// Like [`load`], from text (`origin` names it in messages; relative paths resolve against
/// `base_dir`). The overrides edit the text once (see `dss::config::Description`), so that
/// errors in either part name the file's line or the `--set` they came from.
pub fn from_toml(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<(TestConfig, RtSettings), RtError> {
    let dss_err = |e: dss::config::ConfigError| RtError::Dss(e.into());
    let doc = dss::config::Description::parse(text, origin, overrides).map_err(dss_err)?;
    let tables: RtTables = doc.deserialize().map_err(dss_err)?;
    let settings = RtSettings {
        realtime: tables.realtime,
        safety: tables.safety,
        faults: tables.faults,
        link: tables.link,
    };
    let cfg = TestConfig::from_description(&doc, base_dir).map_err(dss_err)?;
    settings
        .validate(origin, cfg.sample_time)
        .map_err(|e| match e {
            RtError::Config { origin, key, msg } => RtError::Config {
                origin: format!("{origin}{}", doc.at(&key)),
                key,
                msg,
            },
            other => other,
        })?;
    Ok((cfg, settings))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> String {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
        std::fs::read_to_string(p).unwrap()
    }

    #[test]
    fn tables_and_overrides_split_between_dss_and_rt() {
        let text = format!(
            "{}\n[safety]\nstroke = 0.1\n\n[realtime]\npriority = 0\ncpu = \"none\"\n\n[faults]\ndrop = 0.01\nsensor = [{{ kind = \"nan\", at = 1.0 }}]\n",
            example()
        );
        let (cfg, rt) = from_toml(
            &text,
            "t.toml",
            Path::new("."),
            &[
                "safety.force=20e3".into(),
                "controller.beta=80".into(),
                "faults.seed=9".into(),
            ],
        )
        .unwrap();
        assert_eq!(cfg.controller.beta, 80.0);
        assert_eq!(rt.safety.stroke, 0.1);
        assert_eq!(rt.safety.force, 20e3);
        assert_eq!(rt.realtime.priority, 0);
        assert_eq!(rt.realtime.cpu.resolve(), None);
        assert_eq!(rt.faults.drop, 0.01);
        assert_eq!(rt.faults.seed, 9);
        assert_eq!(rt.faults.sensor.len(), 1);
    }

    #[test]
    fn defaults_without_tables_and_errors_name_keys() {
        let (_, rt) = from_toml(&example(), "t.toml", Path::new("."), &[]).unwrap();
        assert_eq!(rt, RtSettings::default());
        let e = from_toml(
            &example(),
            "t.toml",
            Path::new("."),
            &["safety.strok=1".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("strok"), "{e}");
        let e = from_toml(
            &example(),
            "t.toml",
            Path::new("."),
            &["realtime.spin=0.01".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("realtime.spin"), "{e}");
    }

    /// The commented tables of `examples/realtime-loopback.toml` are the defaults they claim.
    #[test]
    fn the_documented_defaults_are_the_defaults() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/realtime-loopback.toml");
        let text = std::fs::read_to_string(p).unwrap();
        let start = text.find("# [realtime]").expect("the commented tables");
        let (head, tables) = text.split_at(start);
        let uncommented: String = tables
            .lines()
            .map(|l| {
                l.strip_prefix("# ")
                    .or_else(|| l.strip_prefix('#'))
                    .unwrap_or(l)
            })
            .collect::<Vec<_>>()
            .join("\n");
        let (_, rt) = from_toml(
            &format!("{head}\n{uncommented}\n"),
            "example",
            Path::new("."),
            &[],
        )
        .unwrap();
        assert_eq!(rt.realtime, RealtimeSpec::default());
        assert_eq!(rt.safety, SafetySpec::default());
        assert_eq!(rt.faults.seed, 7);
        assert_eq!(rt.faults.sensor.len(), 1);
        // And without them the file is a plain dss description.
        assert!(TestConfig::from_toml(&text, "example", Path::new("."), &[]).is_ok());
    }

    #[test]
    fn line_numbers_of_dss_errors_survive_the_blanking() {
        // A real-time table in the middle of the file, before the error; `rig.sample_time`
        // given, so that dss itself keeps the file's line numbers.
        let text = example()
            .replace("[rig]\n", "[rig]\nsample_time = 0.001\n")
            .replace("[controller]", "[safety]\nstroke = 0.1\n\n[controller]")
            .replace("beta = 100.0", "beta = \"fast\"");
        let line = text
            .lines()
            .position(|l| l.contains("beta = \"fast\""))
            .unwrap()
            + 1;
        let e = from_toml(&text, "t.toml", Path::new("."), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("line {line}")), "line {line}: {e}");
    }

    /// Every number of `[realtime]`, `[safety]` and `[faults]` refuses NaN, the wrong sign and
    /// values out of range, naming its key and the `--set` it came from.
    #[test]
    fn every_numeric_key_is_checked_and_named() {
        let cases: &[(&str, &str)] = &[
            ("realtime.priority=100", "realtime.priority"),
            ("realtime.spin=nan", "realtime.spin"),
            ("realtime.spin=-1e-6", "realtime.spin"),
            ("realtime.receive_guard=0.001", "realtime.receive_guard"),
            (
                "realtime.heartbeat_interval=0",
                "realtime.heartbeat_interval",
            ),
            ("realtime.connect_timeout=nan", "realtime.connect_timeout"),
            ("realtime.connect_timeout=1e300", "realtime.connect_timeout"),
            ("realtime.retry_interval=-0.05", "realtime.retry_interval"),
            ("realtime.ping_count=0", "realtime.ping_count"),
            ("realtime.max_rtt=inf", "realtime.max_rtt"),
            ("realtime.max_rtt=2", "realtime.max_rtt"),
            ("realtime.log_buffer=nan", "realtime.log_buffer"),
            ("realtime.log_buffer=1e9", "realtime.log_buffer"),
            ("realtime.tick_phase=1", "realtime.tick_phase"),
            ("realtime.tick_phase=nan", "realtime.tick_phase"),
            ("realtime.watchdog=0.0001", "realtime.watchdog"),
            ("realtime.session_timeout=nan", "realtime.session_timeout"),
            ("safety.stroke=nan", "safety.stroke"),
            ("safety.force=-1", "safety.force"),
            ("safety.velocity=0", "safety.velocity"),
            ("safety.tracking_error=inf", "safety.tracking_error"),
            ("safety.link_loss=0", "safety.link_loss"),
            ("safety.max_lateness=nan", "safety.max_lateness"),
            ("safety.stuck_samples=1", "safety.stuck_samples"),
            ("safety.stuck_motion=-1", "safety.stuck_motion"),
            ("safety.spike_displacement=0", "safety.spike_displacement"),
            ("safety.spike_force=nan", "safety.spike_force"),
            ("safety.safe_position=0.2", "safety.safe_position"),
            ("safety.ramp_velocity=nan", "safety.ramp_velocity"),
            ("safety.ramp_acceleration=-1", "safety.ramp_acceleration"),
            ("safety.settle=-1", "safety.settle"),
            ("safety.settle=1e300", "safety.settle"),
            (
                "safety.max_offset_displacement=nan",
                "safety.max_offset_displacement",
            ),
            ("safety.max_offset_force=0", "safety.max_offset_force"),
            ("faults.after=-1", "faults.after"),
            ("faults.drop=nan", "faults.drop"),
            ("faults.drop=1.5", "faults.drop"),
            ("faults.delay=2", "faults.delay"),
            ("faults.delay_fraction=-0.1", "faults.delay_fraction"),
            ("faults.duplicate=nan", "faults.duplicate"),
            ("faults.reorder=2", "faults.reorder"),
            ("faults.corrupt=-1", "faults.corrupt"),
            ("faults.stop_answering=nan", "faults.stop_answering"),
            (
                "faults.sensor=[{ kind = \"nan\", at = -1.0 }]",
                "faults.sensor[0].at",
            ),
        ];
        for (set, key) in cases {
            let err = match from_toml(&example(), "t.toml", Path::new("."), &[set.to_string()]) {
                Ok(_) => panic!("--set {set} was accepted"),
                Err(e) => e.to_string(),
            };
            assert!(err.contains(key), "--set {set}: no `{key}` in: {err}");
            assert!(
                err.contains("--set"),
                "--set {set}: the --set is not named: {err}"
            );
        }
    }

    #[test]
    fn a_bad_value_in_a_real_time_table_names_its_line() {
        let text = format!("{}\n[safety]\nstroke = 0.1\nforce = -3.0\n", example());
        let line = text.lines().position(|l| l == "force = -3.0").unwrap() + 1;
        let e = from_toml(&text, "t.toml", Path::new("."), &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("t.toml, line {line}")),
            "line {line}: {e}"
        );
        assert!(e.contains("safety.force"), "{e}");
    }
}
