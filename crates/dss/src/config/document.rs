//! [`Description`]: the text of a test description with its `--set` overrides applied, and where
//! each value came from.
//!
//! Overrides edit the document in place (`toml_edit`, format-preserving), so that every line the
//! overrides did not touch stays as the file has it. Errors are then reported against the file:
//! a line of the file keeps its number, a value given by `--set` is named by its `--set`.
//!
//! Key paths (`--set PATH=VALUE`, and the keys that errors name) are dotted table keys with
//! array indices either as a component or in brackets: `numerical.storeys.0.damping` and
//! `numerical.storeys[0].damping` are the same key.

use std::fmt;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use toml_edit::{ArrayOfTables, DocumentMut, Item, Value};

use super::ConfigError;

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// A key of a table.
    Key(String),
    /// An index into an array (or array of tables), from 0.
    Index(usize),
}

/// A parsed key path such as `numerical.storeys[0].damping`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Step>);

impl KeyPath {
    /// Parse `a.b.0.c` or `a.b[0].c`. Keys are bare TOML keys (letters, digits, `_`, `-`); a
    /// component of digits only is an index.
    ///
    /// # Errors
    /// What is wrong with the path, for a usage error.
    pub fn parse(path: &str) -> Result<KeyPath, String> {
        if path.trim().is_empty() {
            return Err("the key path is empty".into());
        }
        let mut steps = vec![];
        for comp in path.split('.') {
            if comp.is_empty() {
                return Err(format!("empty component in the key path `{path}`"));
            }
            let (name, mut rest) = match comp.find('[') {
                Some(i) => (&comp[..i], &comp[i..]),
                None => (comp, ""),
            };
            if name.is_empty() && steps.is_empty() {
                return Err(format!(
                    "`{path}` starts with an index; it must start with a key"
                ));
            }
            if !name.is_empty() {
                if !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                {
                    return Err(format!(
                        "`{name}` in `{path}` is not a bare key (letters, digits, `_`, `-`; \
                         indices as `.0` or `[0]`)"
                    ));
                }
                if name.chars().all(|c| c.is_ascii_digit()) {
                    if steps.is_empty() {
                        return Err(format!(
                            "`{path}` starts with an index; it must start with a key"
                        ));
                    }
                    steps.push(Step::Index(parse_index(name, path)?));
                } else {
                    steps.push(Step::Key(name.to_string()));
                }
            }
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .ok_or_else(|| format!("unclosed `[` in `{path}`"))?;
                steps.push(Step::Index(parse_index(&rest[1..close], path)?));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!(
                        "unexpected `{rest}` after an index in `{path}` (use `.` between keys)"
                    ));
                }
            }
        }
        Ok(KeyPath(steps))
    }

    /// Whether `self` is `other` or lies inside it.
    pub fn starts_with(&self, other: &KeyPath) -> bool {
        self.0.len() >= other.0.len() && self.0[..other.0.len()] == other.0[..]
    }
}

fn parse_index(s: &str, path: &str) -> Result<usize, String> {
    if s.is_empty() || !s.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!("`[{s}]` in `{path}` is not an index (0, 1, …)"));
    }
    s.parse()
        .map_err(|_| format!("index `{s}` in `{path}` is too large"))
}

impl fmt::Display for KeyPath {
    /// The canonical form: `numerical.storeys[0].damping`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Step::Key(k) if i == 0 => write!(f, "{k}")?,
                Step::Key(k) => write!(f, ".{k}")?,
                Step::Index(j) => write!(f, "[{j}]")?,
            }
        }
        Ok(())
    }
}

/// A `--set PATH=VALUE` split and checked for syntax (a malformed one is a usage error).
#[derive(Debug, Clone)]
pub struct Override {
    /// The argument as given.
    pub arg: String,
    /// The key path.
    pub path: KeyPath,
    /// The value's text.
    pub raw: String,
}

impl Override {
    /// Split and check one `key.path=value`.
    ///
    /// # Errors
    /// [`ConfigError::Override`] (a usage error) when there is no `=`, the key is empty or the
    /// path is not a key path.
    pub fn parse(arg: &str) -> Result<Override, ConfigError> {
        let usage = |msg: String| ConfigError::Override {
            arg: arg.to_string(),
            msg,
        };
        let (path, raw) = arg
            .split_once('=')
            .ok_or_else(|| usage("expected key.path=value".into()))?;
        let path = KeyPath::parse(path.trim()).map_err(usage)?;
        Ok(Override {
            arg: arg.to_string(),
            path,
            raw: raw.trim().to_string(),
        })
    }

    /// The value as TOML (number, boolean, string, array, inline table), else a bare string.
    fn value(&self) -> Value {
        match self.raw.parse::<Value>() {
            Ok(v) => v,
            Err(_) => Value::from(self.raw.as_str()),
        }
    }
}

/// Where a value of the description came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// This line of the file (from 1).
    Line(usize),
    /// This `--set` argument.
    Set(String),
    /// Not written anywhere (a default), or not found.
    Unknown,
}

/// A description's text with its overrides applied, ready to deserialise.
///
/// The file's parsed document is shared (an [`Arc`]) by the descriptions made from it with
/// [`overridden`](Self::overridden): a sweep parses its base description once and applies each
/// cell's overrides to a copy of the parsed document, with the same result as
/// [`parse`](Self::parse) of the text with all the overrides.
#[derive(Debug, Clone)]
pub struct Description {
    origin: String,
    /// The file: its text and its parsed document (the spans of its values).
    file: Arc<File>,
    /// The document after the overrides (`None`: no overrides, the file's document).
    doc: Option<DocumentMut>,
    edited: String,
    overrides: Vec<Override>,
}

/// The text of a description's file and its parsed document.
#[derive(Debug)]
struct File {
    text: String,
    spans: toml_edit::Document<String>,
}

impl Description {
    /// Parse `text` (named `origin` in messages) and apply `overrides` in order.
    ///
    /// # Errors
    /// [`ConfigError::Parse`] for a TOML syntax error, [`ConfigError::Override`] for a malformed
    /// override (a usage error), [`ConfigError::OverridePath`] for one whose path does not fit
    /// the description.
    pub fn parse(text: &str, origin: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        let parsed = overrides
            .iter()
            .map(|o| Override::parse(o))
            .collect::<Result<Vec<_>, _>>()?;
        let spans =
            toml_edit::Document::parse(text.to_string()).map_err(|e| ConfigError::Parse {
                file: origin.to_string(),
                msg: e.to_string(),
            })?;
        let base = Description {
            origin: origin.to_string(),
            file: Arc::new(File {
                text: text.to_string(),
                spans,
            }),
            doc: None,
            edited: text.to_string(),
            overrides: Vec::new(),
        };
        base.with(parsed)
    }

    /// This description with `overrides` applied after its own, without parsing the file again:
    /// the same description as [`parse`](Self::parse) of the file's text with this
    /// description's overrides followed by `overrides`.
    ///
    /// # Errors
    /// [`ConfigError::Override`] for a malformed override (a usage error),
    /// [`ConfigError::OverridePath`] for one whose path does not fit the description.
    pub fn overridden(&self, overrides: &[String]) -> Result<Self, ConfigError> {
        let parsed = overrides
            .iter()
            .map(|o| Override::parse(o))
            .collect::<Result<Vec<_>, _>>()?;
        self.with(parsed)
    }

    /// This description with the parsed `more` applied after its own overrides.
    fn with(&self, more: Vec<Override>) -> Result<Self, ConfigError> {
        if more.is_empty() {
            return Ok(self.clone());
        }
        let mut doc = match &self.doc {
            Some(d) => d.clone(),
            None => self.file.spans.clone().into_mut(),
        };
        for o in &more {
            set(&mut doc, o)?;
        }
        let edited = doc.to_string();
        let mut overrides = self.overrides.clone();
        overrides.extend(more);
        Ok(Description {
            origin: self.origin.clone(),
            file: Arc::clone(&self.file),
            doc: Some(doc),
            edited,
            overrides,
        })
    }

    /// The name of the description in messages (its file).
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The text after the overrides.
    pub fn text(&self) -> &str {
        &self.edited
    }

    /// Deserialise the edited text; errors name the file's line or the `--set` that wrote the
    /// offending value.
    ///
    /// # Errors
    /// [`ConfigError::Parse`] with the serde error (type, unknown key, missing key).
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ConfigError> {
        toml::from_str(&self.edited).map_err(|e| ConfigError::Parse {
            file: self.origin.clone(),
            msg: self.describe(&e),
        })
    }

    fn describe(&self, e: &toml::de::Error) -> String {
        let msg = e.message().trim_end();
        let Some(span) = e.span() else {
            return msg.to_string();
        };
        let (line, col) = line_col(&self.edited, span.start);
        // Mapped only here: an error is rare, the map costs a longest common subsequence.
        let line_map = line_map(&self.file.text, &self.edited);
        match line_map.get(line).copied().flatten() {
            Some(l) => {
                let text = self.file.text.lines().nth(l - 1).unwrap_or("");
                format!("line {l}, column {}: {msg}\n {l:>5} | {text}", col + 1)
            }
            None => {
                let written = self.edited.lines().nth(line).unwrap_or("");
                match self.override_in_line(written) {
                    Some(o) => format!("--set {}: {msg}", o.arg),
                    None => format!("{msg} (in a value given by --set)"),
                }
            }
        }
    }

    /// The override whose last key appears in a line it wrote (the last such).
    fn override_in_line(&self, line: &str) -> Option<&Override> {
        self.overrides.iter().rev().find(|o| match o.path.0.last() {
            Some(Step::Key(k)) => line.contains(k.as_str()),
            _ => false,
        })
    }

    /// Where the value of `key` (a key path, e.g. `numerical.storeys[0].damping`) came from.
    pub fn locate(&self, key: &str) -> Origin {
        let Ok(path) = KeyPath::parse(key) else {
            return Origin::Unknown;
        };
        if let Some(o) = self
            .overrides
            .iter()
            .rev()
            .find(|o| path.starts_with(&o.path))
        {
            return Origin::Set(o.arg.clone());
        }
        let mut cur = self.file.spans.as_item();
        for s in &path.0 {
            let next = match s {
                Step::Key(k) => cur.get(k.as_str()),
                Step::Index(j) => cur.get(*j),
            };
            match next {
                Some(n) => cur = n,
                None => return Origin::Unknown,
            }
        }
        let span = match cur {
            Item::Value(v) => v.span(),
            other => other.span(),
        };
        match span {
            Some(s) => Origin::Line(line_col(&self.file.text, s.start).0 + 1),
            None => Origin::Unknown,
        }
    }

    /// A location suffix for messages: `, line 57`, ` (--set limits.window=-1)` or nothing.
    pub fn at(&self, key: &str) -> String {
        match self.locate(key) {
            Origin::Line(l) => format!(", line {l}"),
            Origin::Set(arg) => format!(" (--set {arg})"),
            Origin::Unknown => String::new(),
        }
    }
}

/// Set one override in the document.
fn set(doc: &mut DocumentMut, o: &Override) -> Result<(), ConfigError> {
    let fail = |msg: String| ConfigError::OverridePath {
        arg: o.arg.clone(),
        msg,
    };
    let steps = &o.path.0;
    let mut cur: &mut Item = doc.as_item_mut();
    for (i, step) in steps.iter().enumerate() {
        let here = KeyPath(steps[..i].to_vec());
        match step {
            Step::Key(k) => {
                if cur.is_none() {
                    *cur = Item::Value(Value::InlineTable(toml_edit::InlineTable::new()));
                }
                let Some(t) = cur.as_table_like_mut() else {
                    return Err(fail(format!(
                        "`{here}` is not a table, cannot set `{k}` inside it"
                    )));
                };
                cur = t.entry(k).or_insert(Item::None);
            }
            Step::Index(j) => {
                let len = match &*cur {
                    Item::ArrayOfTables(a) => a.len(),
                    Item::Value(Value::Array(a)) => a.len(),
                    _ => {
                        return Err(fail(format!(
                            "`{here}` is not an array, it has no element {j}"
                        )));
                    }
                };
                if *j >= len {
                    return Err(fail(format!(
                        "`{here}` has {len} element(s) (indices 0 to {}), not {j}",
                        len.saturating_sub(1)
                    )));
                }
                cur = cur
                    .get_mut(*j)
                    .ok_or_else(|| fail(format!("`{here}` has no element {j}")))?;
            }
        }
    }
    let value = o.value();
    match cur {
        Item::Value(old) => {
            let decor = old.decor().clone();
            *old = value;
            *old.decor_mut() = decor;
        }
        Item::None => *cur = Item::Value(value),
        Item::Table(_) => match value {
            Value::InlineTable(t) => *cur = Item::Table(t.into_table()),
            other => {
                return Err(fail(format!(
                    "`{}` is a table: give an inline table {{ key = value, … }} or set its keys \
                     (got `{}`)",
                    o.path,
                    other.to_string().trim()
                )));
            }
        },
        Item::ArrayOfTables(_) => {
            let tables = match value {
                Value::Array(a) => a
                    .into_iter()
                    .map(|v| match v {
                        Value::InlineTable(t) => Some(t.into_table()),
                        _ => None,
                    })
                    .collect::<Option<Vec<_>>>(),
                _ => None,
            };
            let Some(tables) = tables else {
                return Err(fail(format!(
                    "`{}` is an array of tables: give [{{ … }}, …] or set the keys of one \
                     element (`{}.0.key=value`)",
                    o.path, o.path
                )));
            };
            let mut aot = ArrayOfTables::new();
            for t in tables {
                aot.push(t);
            }
            *cur = Item::ArrayOfTables(aot);
        }
    }
    Ok(())
}

/// Line (from 0) and column (from 0, in characters) of byte `pos` of `text`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = text.get(..pos).unwrap_or(text);
    let line = before.matches('\n').count();
    let col = before
        .rsplit_once('\n')
        .map_or(before, |(_, l)| l)
        .chars()
        .count();
    (line, col)
}

/// For each line of `edited`, its line number (from 1) in `original`, or `None` for lines the
/// edit wrote: a longest common subsequence of the lines.
fn line_map(original: &str, edited: &str) -> Vec<Option<usize>> {
    let a: Vec<&str> = original.lines().collect();
    let b: Vec<&str> = edited.lines().collect();
    if a == b {
        return (1..=b.len()).map(Some).collect();
    }
    let (n, m) = (a.len(), b.len());
    if n.saturating_mul(m) > 16_000_000 {
        // A huge description: keep only the identical prefix.
        return b
            .iter()
            .enumerate()
            .map(|(i, l)| (a.get(i) == Some(l)).then_some(i + 1))
            .collect();
    }
    // lcs[i][j]: length of the LCS of a[i..] and b[j..].
    let w = m + 1;
    let mut lcs = vec![0u32; (n + 1) * w];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i * w + j] = if a[i] == b[j] {
                lcs[(i + 1) * w + j + 1] + 1
            } else {
                lcs[(i + 1) * w + j].max(lcs[i * w + j + 1])
            };
        }
    }
    let mut map = vec![None; m];
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        if a[i] == b[j] {
            map[j] = Some(i + 1);
            i += 1;
            j += 1;
        } else if lcs[(i + 1) * w + j] >= lcs[i * w + j + 1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    map
}
