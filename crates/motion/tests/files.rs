//! Parser and loader tests on the small synthetic files in `tests/data/` (none of them is a real
//! record), including malformed ones.

use std::path::{Path, PathBuf};

use dss_motion::{
    AccelUnit, Format, GroundMotionSpec, LoadOptions, MotionError, Origin, TextOptions,
    detect_format, load, read_at2, read_text,
};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("data")
        .join(name)
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
    }
}

#[test]
fn text_two_columns_with_header_dt_and_units() {
    let o = TextOptions {
        column: 2,
        units: Some(AccelUnit::CentimetresPerSecond2),
        ..TextOptions::default()
    };
    let g = read_text(data("two_columns_cms2.txt"), &o).unwrap();
    assert_eq!(g.dt, 0.01);
    close(&g.acc, &[0.0, -0.2, 0.4, -0.05, 0.0]);
    assert_eq!(g.name, "two_columns_cms2");
    // `load` finds the units in the header.
    let l = load(
        data("two_columns_cms2.txt"),
        &LoadOptions {
            column: 1,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    close(&l.acc, &[0.0, 0.1, -0.3, 0.25, 0.0]);
}

#[test]
fn text_time_column_csv_and_hash_comments() {
    let g = load(
        data("time_column.csv"),
        &LoadOptions {
            column: 2,
            time_column: Some(1),
            units: Some(AccelUnit::G),
            scale: 0.5,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    assert!((g.dt - 0.005).abs() < 1e-15);
    close(
        &g.acc,
        &[0.0, 0.005 * 9.80665, -0.01 * 9.80665, 0.0075 * 9.80665, 0.0],
    );
    let h = load(data("one_column_hash.dat"), &LoadOptions::default()).unwrap();
    assert_eq!(h.dt, 0.02);
    close(&h.acc, &[0.1, 0.2, 0.3, 0.4]);
}

#[test]
fn peer_at2_new_and_old_and_sniffed() {
    let g = read_at2(data("new_form.AT2")).unwrap();
    assert_eq!(g.len(), 8);
    assert_eq!(g.dt, 0.005);
    assert!((g.acc[3] - 0.03 * 9.80665).abs() < 1e-12);
    assert!(g.source.contains("SYNTHETIC TEST 01/01/00"));
    let o = read_at2(data("old_form.at2")).unwrap();
    assert_eq!((o.len(), o.dt), (5, 0.01));
    let path = data("new_form_no_extension");
    let content = std::fs::read_to_string(&path).unwrap();
    assert_eq!(detect_format(&path, &content), Format::PeerAt2);
    let s = load(&path, &LoadOptions::default()).unwrap();
    assert_eq!(s.acc, g.acc);
    // A PEER file's DT cannot be overridden by a different dt.
    let e = load(
        data("new_form.AT2"),
        &LoadOptions {
            dt: Some(0.01),
            ..LoadOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("contradicts"), "{e}");
    let forced = load(
        data("new_form.AT2"),
        &LoadOptions {
            dt: Some(0.01),
            force_dt: true,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    assert_eq!(forced.dt, 0.01);
    assert_eq!(forced.reading.unwrap().dt_from, Origin::Forced);
}

#[test]
fn spec_keys_force_a_contradicting_dt_or_units() {
    #[derive(serde::Deserialize)]
    struct Config {
        ground_motion: GroundMotionSpec,
    }
    let base = data("");
    let load_spec = |text: &str| {
        toml::from_str::<Config>(text)
            .map_err(|e| e.to_string())
            .and_then(|c| c.ground_motion.load(&base).map_err(|e| e.to_string()))
    };
    // The header states cm/s2 and dt = 0.01 s.
    let e =
        load_spec(r#"ground_motion = { file = "two_columns_cms2.txt", dt = 0.02 }"#).unwrap_err();
    assert!(
        e.contains("contradicts") && e.contains("force_dt = true"),
        "{e}"
    );
    let g = load_spec(
        r#"ground_motion = { file = "two_columns_cms2.txt", dt = 0.02, force_dt = true }"#,
    )
    .unwrap();
    assert_eq!(g.dt, 0.02);
    let e =
        load_spec(r#"ground_motion = { file = "two_columns_cms2.txt", units = "g" }"#).unwrap_err();
    assert!(
        e.contains("contradict") && e.contains("force_units = true"),
        "{e}"
    );
    let g = load_spec(
        r#"ground_motion = { file = "two_columns_cms2.txt", units = "g", force_units = true }"#,
    )
    .unwrap();
    let r = g.reading.unwrap();
    assert_eq!((r.units, r.units_from), (AccelUnit::G, Origin::Forced));
    assert_eq!((r.dt_s, r.dt_from), (0.01, Origin::Header));
    // Forcing nothing, or a key that applies to files only.
    let e = load_spec(r#"ground_motion = { file = "two_columns_cms2.txt", force_dt = true }"#)
        .unwrap_err();
    assert!(e.contains("needs the time step"), "{e}");
    let e =
        load_spec(r#"ground_motion = { builtin = "default", force_units = true }"#).unwrap_err();
    assert!(e.contains("applies to a file"), "{e}");
    let e =
        load_spec(r#"ground_motion = { file = "time_column.csv", column = 1, time_column = 1 }"#)
            .unwrap_err();
    assert!(e.contains("time column"), "{e}");
    // A built-in says so.
    let g = load_spec(r#"ground_motion = { builtin = "pulse" }"#).unwrap();
    assert_eq!(g.reading.unwrap().dt_from, Origin::Builtin);
}

fn err_text(name: &str, o: &LoadOptions) -> String {
    let e = load(data(name), o).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(name), "message must name the file: {msg}");
    msg
}

#[test]
fn malformed_files_name_file_line_and_expectation() {
    let d = LoadOptions::default();
    let m = err_text("bad_number_line5.txt", &d);
    assert!(
        m.contains("line 5") && m.contains("\"3.O\"") && m.contains("expected"),
        "{m}"
    );
    let m = err_text("ragged_line5.txt", &d);
    assert!(
        m.contains("line 5") && m.contains("ragged") && m.contains("line 2"),
        "{m}"
    );
    let m = err_text(
        "empty.txt",
        &LoadOptions {
            units: Some(AccelUnit::G),
            ..d.clone()
        },
    );
    assert!(m.contains("empty"), "{m}");
    let m = err_text("nan_line4.txt", &d);
    assert!(m.contains("line 4") && m.contains("finite"), "{m}");
    let m = err_text("no_dt.txt", &d);
    assert!(m.contains("no time step") && m.contains("dt"), "{m}");
    let m = err_text("missing_header.AT2", &d);
    assert!(m.contains("line 4") && m.contains("NPTS="), "{m}");
    let m = err_text("truncated.AT2", &d);
    assert!(m.contains("NPTS = 10") && m.contains("after 5"), "{m}");
    let m = err_text(
        "time_column.csv",
        &LoadOptions {
            column: 2,
            time_column: Some(1),
            ..d.clone()
        },
    );
    assert!(m.contains("units") && m.contains("cm/s2"), "{m}");
    let e = load(data("does_not_exist.txt"), &d).unwrap_err();
    assert!(matches!(e, MotionError::Io { .. }), "{e}");
    assert!(e.to_string().contains("does_not_exist.txt"));
}

#[test]
fn spec_from_toml() {
    #[derive(serde::Deserialize)]
    struct Config {
        ground_motion: GroundMotionSpec,
    }
    let base = data("");
    let c: Config = toml::from_str(
        r#"ground_motion = { file = "two_columns_cms2.txt", column = 2, units = "gal", scale = 0.5, dt = 0.01 }"#,
    )
    .unwrap();
    let g = c.ground_motion.load(&base).unwrap();
    close(&g.acc, &[0.0, -0.1, 0.2, -0.025, 0.0]);

    let c: Config = toml::from_str(r#"ground_motion = { builtin = "default" }"#).unwrap();
    assert_eq!(c.ground_motion, GroundMotionSpec::default());
    let c: Config =
        toml::from_str(r#"ground_motion = { builtin = "pulse", pga = 1.0, duration = 10.0 }"#)
            .unwrap();
    let g = c.ground_motion.load(&base).unwrap();
    assert!((g.pga() - 1.0).abs() < 1e-12);
    assert!((g.duration() - 10.0).abs() < 1e-9);

    for (bad, needle) in [
        (
            r#"ground_motion = { builtin = "default", colour = 3 }"#,
            "colour",
        ),
        (
            r#"ground_motion = { file = "a.txt", builtin = "default" }"#,
            "not both",
        ),
        (r#"ground_motion = { column = 2 }"#, "missing the source"),
        (
            r#"ground_motion = { builtin = "default", units = "g" }"#,
            "applies to a file",
        ),
        (
            r#"ground_motion = { file = "a.txt", units = "furlong" }"#,
            "accepted spellings",
        ),
        (
            r#"ground_motion = { file = "a.txt", scale = 0.3, pga = 2.0 }"#,
            "not both",
        ),
        (r#"ground_motion = { file = "a.txt", seed = 3 }"#, "seed"),
    ] {
        let e = toml::from_str::<Config>(bad).err().unwrap().to_string();
        assert!(e.contains(needle), "{bad}: {e}");
    }
    let unknown = GroundMotionSpec::builtin("kobe-ish")
        .load(&base)
        .unwrap_err();
    assert!(unknown.to_string().contains("\"default\""), "{unknown}");
}

#[test]
fn spec_round_trips_through_toml() {
    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct Config {
        ground_motion: GroundMotionSpec,
    }
    for text in [
        r#"ground_motion = { builtin = "default", seed = 7, pga = 2.0 }"#,
        r#"ground_motion = { file = "x/kobe.txt", column = 1, units = "cm/s2", scale = 0.3, dt = 0.005 }"#,
    ] {
        let c: Config = toml::from_str(text).unwrap();
        let back: Config = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
        assert_eq!(c, back);
    }
}
