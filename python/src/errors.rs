//! Python exceptions, one class per kind of error, carrying dss's own message and, where dss
//! knows them, the `file`, `line` and `key` as attributes.

use dss::DssError;
use dss::config::ConfigError;
use dss_analysis::error::AnalysisError as AnalysisErr;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    dss,
    Error,
    PyException,
    "Base class of dss's errors (attributes `file`, `line`, `key`: where dss knows them, else None)."
);
create_exception!(
    dss,
    DescriptionError,
    Error,
    "A bad test description: TOML syntax, an unknown key, a missing or unphysical value, a bad override."
);
create_exception!(
    dss,
    RecordError,
    Error,
    "A bad record: a ground motion or an identification record that cannot be read or is not physical."
);
create_exception!(
    dss,
    DesignError,
    Error,
    "The design refused the description's estimated models (e.g. an improper or singular model)."
);
create_exception!(
    dss,
    AnalysisError,
    Error,
    "An analysis could not be made: an option out of range, a description it cannot model, a numerical failure."
);
create_exception!(
    dss,
    UnstableTestError,
    Error,
    "A virtual test did not complete (diverged, lost tracking, hit a rig limit, a sensor fault), raised where the caller asks for it (`check=True`); `outcome` and `summary` hold the details."
);

/// Add the classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("DescriptionError", py.get_type::<DescriptionError>())?;
    m.add("RecordError", py.get_type::<RecordError>())?;
    m.add("DesignError", py.get_type::<DesignError>())?;
    m.add("AnalysisError", py.get_type::<AnalysisError>())?;
    m.add("UnstableTestError", py.get_type::<UnstableTestError>())?;
    Ok(())
}

/// Where an error points: file, line, key.
#[derive(Default)]
struct Place {
    file: Option<String>,
    line: Option<u64>,
    key: Option<String>,
}

/// The first line number in a text such as `, line 57` or `TOML parse error at line 3, column 1`.
fn line_in(text: &str) -> Option<u64> {
    let i = text.find("line ")?;
    let digits: String = text[i + 5..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

fn config_place(e: &ConfigError) -> Place {
    match e {
        ConfigError::Io { file, .. } => Place {
            file: Some(file.clone()),
            ..Place::default()
        },
        ConfigError::Parse { file, msg } => Place {
            file: Some(file.clone()),
            line: line_in(msg),
            key: None,
        },
        ConfigError::Invalid { file, at, key, .. } => Place {
            file: Some(file.clone()),
            line: line_in(at),
            key: Some(key.clone()),
        },
        ConfigError::Override { arg, .. } | ConfigError::OverridePath { arg, .. } => Place {
            key: arg.split('=').next().map(|k| k.trim().to_string()),
            ..Place::default()
        },
    }
}

fn make<T: pyo3::type_object::PyTypeInfo>(py: Python<'_>, msg: String, place: Place) -> PyErr {
    let err = PyErr::new::<T, _>(msg);
    let value = err.value(py);
    let _ = value.setattr("file", place.file);
    let _ = value.setattr("line", place.line);
    let _ = value.setattr("key", place.key);
    err
}

/// A description's error.
pub fn config(py: Python<'_>, e: &ConfigError) -> PyErr {
    make::<DescriptionError>(py, e.to_string(), config_place(e))
}

/// An error of the `dss` crate.
pub fn dss(py: Python<'_>, e: &DssError) -> PyErr {
    let msg = e.to_string();
    match e {
        DssError::Config(c) => config(py, c),
        DssError::Motion(m) => {
            let line = line_in(&m.to_string());
            make::<RecordError>(
                py,
                msg,
                Place {
                    line,
                    ..Place::default()
                },
            )
        }
        DssError::Design(_) => make::<DesignError>(py, msg, Place::default()),
        DssError::Io { path, .. } => make::<Error>(
            py,
            msg,
            Place {
                file: Some(path.clone()),
                ..Place::default()
            },
        ),
        _ => make::<Error>(py, msg, Place::default()),
    }
}

/// An error of `dss-analysis`.
pub fn analysis(py: Python<'_>, e: &AnalysisErr) -> PyErr {
    match e {
        AnalysisErr::Dss(d) => dss(py, d),
        AnalysisErr::Data { path, msg } => make::<RecordError>(
            py,
            e.to_string(),
            Place {
                file: Some(path.clone()),
                line: line_in(msg),
                key: None,
            },
        ),
        AnalysisErr::Option { key, .. } => make::<AnalysisError>(
            py,
            e.to_string(),
            Place {
                key: Some(key.clone()),
                ..Place::default()
            },
        ),
        AnalysisErr::Io { path, .. } => make::<Error>(
            py,
            e.to_string(),
            Place {
                file: Some(path.clone()),
                ..Place::default()
            },
        ),
        _ => make::<AnalysisError>(py, e.to_string(), Place::default()),
    }
}

/// A ground motion's error.
pub fn motion(py: Python<'_>, e: &dss_motion::MotionError) -> PyErr {
    let msg = e.to_string();
    make::<RecordError>(
        py,
        msg.clone(),
        Place {
            line: line_in(&msg),
            ..Place::default()
        },
    )
}

/// A bad argument of a Python call (the `ValueError` of the caller's own mistake).
pub fn value(msg: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(msg.into())
}

/// The result of a JSON serialisation (never fails for dss's types).
pub fn json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyErr::new::<Error, _>(format!("JSON: {e}")))
}
