//! `dss identify` on records as a lab brings them: units in the header, a bad `t_s` column, a band
//! beyond the Nyquist frequency, an impossible fit. The record is made by `dss rig identify-test`
//! (30 s of the paper's white noise on the virtual rig) and then rewritten by each test into a
//! temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `cmd`, killing it (and failing) if it has not ended after a generous guard against a
/// hang; this is not a timing assertion, a healthy run takes seconds.
fn run_guarded(mut cmd: Command) -> Output {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > Duration::from_secs(600) {
            let _ = child.kill();
            panic!("dss identify did not end within 10 minutes: it hangs");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The identification record of the paper's rig, `dir/record.csv` (t_s,u_m,x_p_m,f_p_N).
fn record(dir: &Path) -> PathBuf {
    let p = dir.join("record.csv");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let o = dss()
        .args(["rig", "identify-test", "--duration", "30", "--out"])
        .arg(&p)
        .arg(cfg)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    p
}

/// `dss identify FILE --out DIR --no-plots` plus `extra`.
fn identify(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = dss();
    c.arg("identify")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--no-plots")
        .args(extra);
    run_guarded(c)
}

fn identification(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("identification.json")).unwrap())
        .unwrap()
}

/// Rewrites the data rows of `text`: `f(k, fields)` gives the new row (`None` drops it), and
/// `header` replaces the column-name line.
fn rewrite(
    text: &str,
    header: Option<&str>,
    mut f: impl FnMut(usize, &[f64]) -> Option<String>,
) -> String {
    let mut out = String::new();
    let mut k = 0;
    let mut seen_header = false;
    for line in text.lines() {
        if line.starts_with('#') {
            out.push_str(line);
        } else if !seen_header {
            seen_header = true;
            out.push_str(header.unwrap_or(line));
        } else {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            let row = f(k, &v);
            k += 1;
            match row {
                Some(r) => out.push_str(&r),
                None => continue,
            }
        }
        out.push('\n');
    }
    out
}

#[test]
fn identify_honours_units_checks_time_and_refuses_what_it_cannot_fit() {
    let dir = tempfile::tempdir().unwrap();
    let si = record(dir.path());
    let text = std::fs::read_to_string(&si).unwrap();

    // The record in SI, as written.
    let out_si = dir.path().join("si");
    let o = identify(&si, &out_si, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v_si = identification(&out_si);

    // The same record in mm and kN, with a time column in ms: the same identification.
    let mm = dir.path().join("mm.csv");
    std::fs::write(
        &mm,
        rewrite(&text, Some("t_ms,u_mm,x_p_mm,f_p_kN"), |_, v| {
            Some(format!(
                "{},{:e},{:e},{:e}",
                v[0] * 1e3,
                v[1] * 1e3,
                v[2] * 1e3,
                v[3] * 1e-3
            ))
        }),
    )
    .unwrap();
    // The record's metadata (sample time, the rig's command interpolation) travels with it.
    let meta = si.with_extension("json");
    if meta.exists() {
        std::fs::copy(&meta, mm.with_extension("json")).unwrap();
    }
    let out_mm = dir.path().join("mm");
    let o = identify(&mm, &out_mm, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v_mm = identification(&out_mm);
    for (group, key) in [
        ("transfer", "a_per_s"),
        ("transfer", "tau_s"),
        ("specimen", "mass_kg"),
        ("specimen", "stiffness_N_m"),
        ("specimen", "damping_N_s_m"),
    ] {
        let a = v_si[group][key]["value"].as_f64().unwrap();
        let b = v_mm[group][key]["value"].as_f64().unwrap();
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{group}.{key}: {a} vs {b}");
    }
    let k = v_mm["specimen"]["stiffness_N_m"]["value"].as_f64().unwrap();
    assert!((k - 158.4e3).abs() < 0.02 * 158.4e3, "k_p = {k}");
    // Read without conversion (mm taken for m) it would be 1e6 times smaller: check the units were
    // applied, not ignored.
    assert!(k > 1e5);

    // An unknown unit names the column.
    let inch = dir.path().join("inch.csv");
    std::fs::write(
        &inch,
        rewrite(&text, Some("t_s,u_m,x_p_in,f_p_N"), |_, v| {
            Some(format!("{},{:e},{:e},{:e}", v[0], v[1], v[2], v[3]))
        }),
    )
    .unwrap();
    let o = identify(&inch, &dir.path().join("inch"), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("column `x_p_in` (column 3): unknown unit `in`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_bad_time_column_a_band_beyond_nyquist_and_impossible_fits_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let si = record(dir.path());
    let text = std::fs::read_to_string(&si).unwrap();
    let header_lines = text.lines().take_while(|l| l.starts_with('#')).count();

    // One sample missing: the first bad row is named.
    let gap = dir.path().join("gap.csv");
    std::fs::write(
        &gap,
        rewrite(&text, None, |k, v| {
            (k != 1000).then(|| format!("{},{:e},{:e},{:e}", v[0], v[1], v[2], v[3]))
        }),
    )
    .unwrap();
    let out = dir.path().join("gap");
    let o = identify(&gap, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    // Row k = 1001 is now on the line where row 1000 was.
    let line = header_lines + 1 + 1000 + 1;
    let e = stderr(&o);
    assert!(
        e.contains(&format!("line {line}: t_s = 1.001 s, expected 1 s")),
        "{e}"
    );
    assert!(!out.join("identified.toml").exists());

    // A header that states another sample time than the t_s column's.
    let wrong = dir.path().join("wrong-ts.csv");
    std::fs::write(&wrong, format!("# sample_time_s = 0.0005\n{text}")).unwrap();
    let o = identify(&wrong, &dir.path().join("wrong-ts"), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("sample_time_s = 0.0005 s"),
        "{}",
        stderr(&o)
    );

    // A band that reaches the Nyquist frequency (it used to spin at 100 % CPU).
    let out = dir.path().join("nyquist");
    let o = identify(&si, &out, &["--band-transfer", "0.5:500"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("Nyquist frequency 500 Hz"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("identified.toml").exists());
    // An inverted band is a usage mistake of the same kind.
    let o = identify(&si, &out, &["--band-specimen", "20:0.5"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));

    // The force with the wrong sign: the specimen fit has k_p < 0 and m_p < 0.
    let neg = dir.path().join("negative.csv");
    std::fs::write(
        &neg,
        rewrite(&text, None, |_, v| {
            Some(format!("{},{:e},{:e},{:e}", v[0], v[1], v[2], -v[3]))
        }),
    )
    .unwrap();
    let out = dir.path().join("negative");
    let o = identify(&neg, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("refused") && e.contains("k_p = -"), "{e}");
    assert!(!out.join("identified.toml").exists());

    // A displacement that does not belong to the command (another test's, here: reversed in
    // time): the coherence is low and nothing is fitted.
    let xs: Vec<f64> = text
        .lines()
        .skip(header_lines + 1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    let n = xs.len();
    let mixed = dir.path().join("mixed.csv");
    std::fs::write(
        &mixed,
        rewrite(&text, None, |k, v| {
            Some(format!(
                "{},{:e},{:e},{:e}",
                v[0],
                v[1],
                xs[n - 1 - k],
                v[3]
            ))
        }),
    )
    .unwrap();
    let out = dir.path().join("mixed");
    let o = identify(&mixed, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("coherence of u, x_p") && e.contains("below 0.5"),
        "{e}"
    );
    assert!(!out.join("identified.toml").exists());
}
