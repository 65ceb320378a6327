//! The console and the HTML reports in a real browser: Debian's headless Chromium driven over
//! WebDriver (chromedriver) by a minimal client of the W3C protocol written here (std TCP and
//! serde_json). The tests skip, with a message, where `chromium` or `chromedriver` is absent
//! (`.ci/run` installs them as root: `apt-get install -y chromium chromium-driver`).
//!
//! Screenshots: `DSS_SCREENSHOTS=DIR` writes `console.png` and `report.png` into DIR (the ones
//! in docs/ were made so).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

mod support;

use support::{dss, example, free_tcp_port as free_port, free_udp_port};

fn find(names: &[&str]) -> Option<PathBuf> {
    names.iter().map(PathBuf::from).find(|p| p.exists())
}

fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Value {
    let mut c = TcpStream::connect(("127.0.0.1", port)).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let b = body.map(|v| v.to_string()).unwrap_or_default();
    write!(
        c,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{b}",
        b.len()
    )
    .unwrap();
    // Read the head, then exactly Content-Length bytes (chromedriver keeps the connection).
    let mut out = Vec::new();
    let mut buf = [0u8; 65536];
    let head_end = loop {
        if let Some(i) = out.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        let n = c.read(&mut buf).unwrap();
        if n == 0 {
            break out.len();
        }
        out.extend_from_slice(&buf[..n]);
    };
    let head = String::from_utf8_lossy(&out[..head_end]).to_ascii_lowercase();
    let length = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok());
    if let Some(len) = length {
        while out.len() < head_end + len {
            let n = c.read(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf[..n]);
        }
    } else if !head.contains("transfer-encoding: chunked") {
        let _ = c.read_to_end(&mut out);
    } else {
        while !out.ends_with(b"0\r\n\r\n") {
            let n = c.read(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf[..n]);
        }
    }
    let body = String::from_utf8_lossy(&out[head_end..]).to_string();
    let body = if head.contains("transfer-encoding: chunked") {
        dechunk(&body)
    } else {
        body
    };
    serde_json::from_str(&body).unwrap_or(Value::Null)
}

fn dechunk(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some((len, tail)) = rest.split_once("\r\n") {
        let n = usize::from_str_radix(len.trim(), 16).unwrap_or(0);
        if n == 0 || tail.len() < n {
            break;
        }
        out.push_str(&tail[..n]);
        rest = tail[n..].trim_start_matches("\r\n");
    }
    out
}

/// A headless Chromium session over chromedriver.
struct Browser {
    driver: Child,
    port: u16,
    session: String,
}

/// The browser tests take turns (two Chromiums and a real-time loop on a small machine).
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Browser {
    /// `None` (with a message) where Chromium or chromedriver is absent.
    fn start() -> Option<Browser> {
        let chromium = find(&["/usr/bin/chromium", "/usr/bin/chromium-browser"]);
        let driver = find(&["/usr/bin/chromedriver"]);
        let (Some(chromium), Some(driver)) = (chromium, driver) else {
            eprintln!(
                "SKIPPED: chromium and chromedriver not found (apt-get install -y chromium chromium-driver)"
            );
            return None;
        };
        let port = free_port();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                // No network beyond loopback: an unreachable proxy and no name resolution.
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1500,1100",
                         "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=127.0.0.1",
                         "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1"]
            }
        }}});
        let r = http(port, "POST", "/session", Some(&caps));
        let session = r["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {r}"))
            .to_string();
        Some(Browser {
            driver: child,
            port,
            session,
        })
    }

    fn cmd(&self, method: &str, what: &str, body: Option<Value>) -> Value {
        let path = format!("/session/{}/{what}", self.session);
        http(self.port, method, &path, body.as_ref())["value"].clone()
    }

    fn open(&self, url: &str) {
        self.cmd("POST", "url", Some(json!({ "url": url })));
    }

    fn js(&self, script: &str) -> Value {
        self.cmd(
            "POST",
            "execute/sync",
            Some(json!({"script": script, "args": []})),
        )
    }

    fn js_async(&self, script: &str) -> Value {
        self.cmd(
            "POST",
            "execute/async",
            Some(json!({"script": script, "args": []})),
        )
    }

    /// Polls `script` (returning a boolean) until true or `secs` pass.
    fn wait(&self, script: &str, secs: f64) -> bool {
        let t0 = Instant::now();
        while t0.elapsed().as_secs_f64() < secs {
            if self.js(script) == Value::Bool(true) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        false
    }

    fn screenshot(&self, name: &str) {
        let Ok(dir) = std::env::var("DSS_SCREENSHOTS") else {
            return;
        };
        let b64 = self.cmd("GET", "screenshot", None);
        let bytes = base64(b64.as_str().unwrap_or(""));
        std::fs::write(Path::new(&dir).join(name), bytes).unwrap();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = http(
            self.port,
            "DELETE",
            &format!("/session/{}", self.session),
            None,
        );
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

fn base64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter_map(val) {
        acc = (acc << 6) | c;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

/// Every panel of the page drawn, each canvas with ink on it.
const ALL_PANELS_DRAWN: &str = "const want = Number(document.body.dataset.expectedPanels);\
  const cs = [...document.querySelectorAll('canvas.dss-panel')];\
  const inked = cs.filter(c => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;\
    let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] < 200 || d[i+1] < 200 || d[i+2] < 200) n++; return n > 500; });\
  return want > 0 && Number(document.body.dataset.panels) === want && cs.length === want && inked.length === want;";

fn report_draws_every_panel(b: &Browser, file: &Path, shot: Option<&str>) {
    let url = format!("file://{}", file.canonicalize().unwrap().display());
    b.open(&url);
    assert!(
        b.wait(
            &format!("return (function(){{{ALL_PANELS_DRAWN}}})()"),
            30.0
        ),
        "{}: not every panel drawn: {}",
        file.display(),
        b.js("return [document.body.dataset.panels, document.body.dataset.expectedPanels]")
    );
    // Zoom works: a drag on the first panel changes its view and redraws it.
    let before = b.js("return document.querySelector('canvas.dss-panel').dataset.drawn");
    b.js("const c = document.querySelector('canvas.dss-panel'); const r = c.getBoundingClientRect();\
          const ev = (t, x, y) => c.dispatchEvent(new MouseEvent(t, {clientX: r.left + x, clientY: r.top + y, bubbles: true}));\
          ev('mousedown', 150, 60); ev('mousemove', 300, 150); ev('mouseup', 300, 150);");
    let after = b.js("return document.querySelector('canvas.dss-panel').dataset.drawn");
    assert_ne!(before, after, "the panel did not redraw after a zoom");
    if let Some(name) = shot {
        b.screenshot(name);
    }
}

#[test]
fn reports_open_from_file_urls_offline_and_draw_every_panel() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(b) = Browser::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    let out = dss()
        .args([
            "simulate",
            "-q",
            "--no-plots",
            "--html",
            "--set",
            "duration=10",
            "--out",
        ])
        .arg(&sim)
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report_draws_every_panel(&b, &sim.join("report.html"), Some("report.png"));
    let sw = dir.path().join("sweep");
    let out = dss()
        .args([
            "sweep",
            "-q",
            "--no-plots",
            "--html",
            "--n",
            "3",
            "--schemes",
            "lsc",
            "--set",
            "duration=5",
            "--out",
        ])
        .arg(&sw)
        .arg(example("enokida2016.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report_draws_every_panel(&b, &sw.join("sweep.html"), None);
    // The map shows the value of the cell under the pointer.
    let hover = b.js("const c = document.querySelector('canvas.dss-panel'); const r = c.getBoundingClientRect();\
        c.dispatchEvent(new MouseEvent('mousemove', {clientX: r.left + r.width * 0.4, clientY: r.top + r.height * 0.5, bubbles: true}));\
        return c.parentNode.querySelector('.dss-info').textContent;");
    assert!(
        hover.as_str().unwrap_or("").contains("max |e|"),
        "no hover value: {hover}"
    );
    let rep = dir.path().join("reproduce");
    let out = dss()
        .args([
            "reproduce",
            "-q",
            "--no-plots",
            "--html",
            "--set",
            "duration=10",
            "--out",
        ])
        .arg(&rep)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report_draws_every_panel(&b, &rep.join("report.html"), None);
    // The text report's table is there, beside the paper.
    assert_eq!(
        b.js(
            "return [...document.querySelectorAll('th')].some(t => t.textContent.includes('paper'))"
        ),
        json!(true)
    );
}

/// `dss rig serve --once` on `port`, relaxed for a loaded machine.
fn serve(port: u16) -> Child {
    dss()
        .args([
            "rig",
            "serve",
            "--once",
            "--priority",
            "0",
            "--set",
            "realtime.watchdog=1.0",
        ])
        .args(["--set", "realtime.session_timeout=5.0", "--listen"])
        .arg(format!("127.0.0.1:{port}"))
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn the_console_streams_a_loopback_test_and_stops_it_with_the_token_only() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(b) = Browser::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let rig_port = free_udp_port();
    let mut rig = serve(rig_port);
    std::thread::sleep(Duration::from_millis(500));
    let cport = free_port();
    let mut run = dss()
        .args(["run", "--no-plots", "-q", "--console"])
        .arg(format!("127.0.0.1:{cport}"))
        // The test starts once the page is connected: a loaded machine cannot end it unseen.
        .args(["--console-linger", "2", "--console-wait", "120"])
        .args(["--set", "duration=30", "--set", "ground_motion.scale=0.3"])
        .args(["--set", "realtime.priority=0"])
        .args([
            "--set",
            "safety.max_lateness=10",
            "--set",
            "safety.link_loss=1000000",
        ])
        .args([
            "--set",
            "safety.spike_force=1e9",
            "--set",
            "safety.spike_displacement=1",
        ])
        .args([
            "--set",
            "safety.velocity=100",
            "--set",
            "safety.tracking_error=1",
        ])
        .args([
            "--set",
            "realtime.watchdog=1.0",
            "--set",
            "realtime.max_rtt=1.0",
        ])
        .args([
            "--set",
            "realtime.latency_probe=0.2",
            "--set",
            "realtime.max_wake_lateness=1.0",
        ])
        .arg("--rig")
        .arg(format!("udp://127.0.0.1:{rig_port}"))
        .arg("--out")
        .arg(&out)
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The token is on the first line of stderr.
    let mut stderr = run.stderr.take().unwrap();
    let mut first = Vec::new();
    let mut byte = [0u8; 1];
    while stderr.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
        first.push(byte[0]);
    }
    let first = String::from_utf8_lossy(&first).to_string();
    let token = first
        .split("STOP token: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no token in {first:?}"))
        .trim()
        .to_string();
    let log = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let sink = log.clone();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = stderr.read(&mut buf) {
            if n == 0 {
                break;
            }
            sink.lock()
                .unwrap()
                .push_str(&String::from_utf8_lossy(&buf[..n]));
        }
    });
    b.open(&format!("http://127.0.0.1:{cport}/"));
    // Data arrive and the plots draw while the test runs.
    assert!(
        b.wait(
            "return Number(document.body.dataset.frames || 0) > 10 && document.getElementById('phase').textContent === 'test' \
             && ['c_x','c_e','c_loop','c_acc','c_u'].every(id => Number(document.getElementById(id).dataset.points) > 20) \
             && document.body.dataset.interlocks === '5' && Number(document.getElementById('c_hist').dataset.points) > 100",
            60.0
        ),
        "no live data: {}; dss run: {:?}",
        b.js("return [document.body.dataset.frames, document.getElementById('phase').textContent]"),
        log.lock().unwrap()
    );
    b.screenshot("console.png");
    // Each interlock's limit and margin: the stroke row names its key and shows a margin.
    let stroke = b.js("return document.getElementById('interlocks').rows[1].textContent");
    let stroke = stroke.as_str().unwrap();
    assert!(
        stroke.contains("safety.stroke") && stroke.contains("120 mm") && stroke.contains('%'),
        "{stroke}"
    );
    // Without the token the page is read-only and the server refuses STOP.
    assert_eq!(
        b.js("return document.getElementById('stop').disabled"),
        json!(true)
    );
    let refused = b.js_async(
        "const done = arguments[arguments.length - 1]; fetch('/stop', {method: 'POST'}).then(r => done(r.status));",
    );
    assert_eq!(refused, json!(403));
    let wrong = b.js_async(
        "const done = arguments[arguments.length - 1]; fetch('/stop', {method: 'POST', headers: {'X-DSS-Token': 'nope'}}).then(r => done(r.status));",
    );
    assert_eq!(wrong, json!(403));
    assert!(
        run.try_wait().unwrap().is_none(),
        "the test ended on a refused STOP"
    );
    // With the token: the controlled stop.
    b.js(&format!(
        "const t = document.getElementById('token'); t.value = '{token}'; t.dispatchEvent(new Event('input'));\
         document.getElementById('stop').click();"
    ));
    assert!(b.wait("return document.body.dataset.stopStatus === '200'", 10.0));
    assert!(b.wait("return !!document.body.dataset.outcome", 30.0));
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = run.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "dss run did not stop"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let _ = rig.kill();
    let _ = rig.wait();
    assert_eq!(
        status.code(),
        Some(4),
        "a controlled stop is 'aborted', exit 4"
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["outcome"]["kind"], "aborted",
        "{}",
        summary["outcome"]
    );
    // The log is complete: every row as wide as the header, and it holds the stop's samples.
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let phase = header.iter().position(|h| *h == "phase").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!(rows.iter().any(|r| r[phase] == "0") && rows.last().unwrap()[phase] == "1");
}

/// `dss run`'s relaxations of a loaded test machine (as in the console test above), against the
/// rig on `rig_port`, for `duration` s.
fn run_against(rig_port: u16, duration: u32, out: &Path) -> Child {
    dss()
        .args(["run", "--no-plots", "-q"])
        .args(["--set", &format!("duration={duration}")])
        .args([
            "--set",
            "realtime.priority=0",
            "--set",
            "safety.max_lateness=10",
        ])
        .args([
            "--set",
            "safety.link_loss=1000000",
            "--set",
            "safety.spike_force=1e9",
        ])
        .args([
            "--set",
            "safety.spike_displacement=1",
            "--set",
            "safety.velocity=100",
        ])
        .args([
            "--set",
            "safety.tracking_error=1",
            "--set",
            "realtime.watchdog=1.0",
        ])
        .args([
            "--set",
            "realtime.max_rtt=1.0",
            "--set",
            "realtime.latency_probe=0.2",
        ])
        .args(["--set", "realtime.max_wake_lateness=1.0"])
        .arg("--rig")
        .arg(format!("udp://127.0.0.1:{rig_port}"))
        .arg("--out")
        .arg(out)
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn the_rig_console_shows_the_rig_side_and_its_stop_brings_the_rig_to_rest() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(b) = Browser::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let rig_port = free_udp_port();
    let cport = free_port();
    let mut rig = dss()
        .args(["rig", "serve", "--once", "--priority", "0"])
        .args([
            "--set",
            "realtime.watchdog=1.0",
            "--set",
            "realtime.session_timeout=5.0",
        ])
        .arg("--listen")
        .arg(format!("127.0.0.1:{rig_port}"))
        .arg("--console")
        .arg(format!("127.0.0.1:{cport}"))
        .args(["--console-linger", "10"])
        .arg(example("realtime-loopback.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = rig.stderr.take().unwrap();
    let mut first = Vec::new();
    let mut byte = [0u8; 1];
    while stderr.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
        first.push(byte[0]);
    }
    let first = String::from_utf8_lossy(&first).to_string();
    let token = first
        .split("STOP token: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no token in {first:?}"))
        .trim()
        .to_string();
    b.open(&format!("http://127.0.0.1:{cport}/"));
    assert!(b.wait(
        "return document.body.dataset.phase === 'waiting for a controller'",
        30.0
    ));
    let mut run = run_against(rig_port, 30, &dir.path().join("run"));
    // The commands received, the rig's response, the loop and the tick lateness draw.
    assert!(
        b.wait(
            "return document.body.dataset.phase === 'test' \
             && ['c_ux','c_err','c_loop','c_f'].every(id => Number(document.getElementById(id).dataset.points) > 20) \
             && Number(document.getElementById('c_hist').dataset.points) > 100",
            90.0
        ),
        "no live data: {}",
        b.js("return [document.body.dataset.frames, document.body.dataset.phase]")
    );
    assert_eq!(
        b.js("return document.getElementById('watchdog').textContent"),
        json!("armed")
    );
    assert!(
        b.js("return document.getElementById('link').textContent")
            .as_str()
            .unwrap()
            .contains("received")
    );
    b.screenshot("rig-console.png");
    // Read-only without the token.
    assert_eq!(
        b.js("return document.getElementById('stop').disabled"),
        json!(true)
    );
    let refused = b.js_async(
        "const done = arguments[arguments.length - 1]; fetch('/stop', {method: 'POST'}).then(r => done(r.status));",
    );
    assert_eq!(refused, json!(403));
    assert!(
        run.try_wait().unwrap().is_none(),
        "a refused STOP stopped the test"
    );
    // With it: the rig ramps to rest; the session's end is listed on the page.
    b.js(&format!(
        "const t = document.getElementById('token'); t.value = '{token}'; t.dispatchEvent(new Event('input'));\
         document.getElementById('stop').click();"
    ));
    assert!(b.wait("return document.body.dataset.stopStatus === '200'", 10.0));
    assert!(
        b.wait("return document.body.dataset.sessions === '1'", 60.0),
        "the session's end did not show"
    );
    let table = b.js("return document.getElementById('sessions').textContent");
    assert!(
        table.as_str().unwrap().contains("ramped to rest"),
        "{table}"
    );
    let t0 = Instant::now();
    let code = loop {
        if let Some(s) = run.try_wait().unwrap() {
            break s.code();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "dss run did not stop"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(matches!(code, Some(3..=5)), "{code:?}");
    // `dss rig serve --once` exits with its session's outcome: stopped from its console, the
    // session is aborted (exit 4), as `dss run` on the other side is told in the Bye.
    let status = rig.wait().unwrap();
    assert_eq!(status.code(), Some(4));
}
