//! The output folder of a command holds the files of its own run only.
//!
//! Every command that writes a folder (`dss simulate`, `reproduce`, `sweep`, `run`, `identify`)
//! first *claims* it ([`OutDir::claim`]):
//!
//! * a folder that does not exist is created; an empty one is taken as it is;
//! * a folder that an earlier dss command wrote holds a manifest, [`MANIFEST`] (`.dss-run.json`:
//!   the command and the files it wrote). Those files are removed — an old `timeseries.csv`, a
//!   figure that this run would not redraw, a `summary.json` of another test never mix with the
//!   new run's;
//! * any other file (not in the manifest, not one of the command's own inputs) is *foreign*: the
//!   folder is refused, the foreign files named, unless `--force`, which writes beside them and
//!   leaves them untouched (dss never deletes a file it did not write). An earlier run that was
//!   killed before it could record its files left them unrecorded: they count as foreign, so a
//!   crashed real-time test's log is never deleted silently;
//! * the record of a real-time test (a `dss run` that moved the rig) is irreplaceable: a folder
//!   holding one is refused unless `--force`, which replaces it.
//!
//! When the command ends — with success, a verdict or an error — [`OutDir::finish`] records in the
//! manifest every file that appeared in the folder since the claim.
//!
//! A command whose output is one file named by the user (`dss rig identify-test --out FILE.csv`)
//! replaces that file and touches nothing else.

use std::collections::BTreeSet;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::DssError;

/// The manifest's file name inside an output folder.
pub const MANIFEST: &str = ".dss-run.json";

/// Foreign files named in a refusal (the rest are counted).
const NAMED: usize = 10;

/// `.dss-run.json`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
struct Manifest {
    /// The command that wrote the folder (e.g. `simulate`).
    command: String,
    /// The command ended and recorded its files (false while it runs, or if it was killed).
    complete: bool,
    /// The files it wrote, relative to the folder, `/`-separated.
    files: Vec<String>,
    /// They cannot be made again (a real-time test's record): not replaced unless forced.
    #[serde(default)]
    irreplaceable: bool,
}

/// A claimed output folder.
#[derive(Clone, Debug)]
pub struct OutDir {
    dir: PathBuf,
    command: String,
    /// Files present at the claim that are not this run's: foreign ones kept by `--force`, and
    /// the command's inputs.
    not_ours: BTreeSet<String>,
}

fn io(path: &Path, source: std::io::Error) -> DssError {
    DssError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Every file below `dir` (not directories), relative and `/`-separated, without the manifest.
fn files_below(dir: &Path) -> Result<BTreeSet<String>, DssError> {
    fn walk(root: &Path, rel: &str, out: &mut BTreeSet<String>) -> Result<(), DssError> {
        let here = if rel.is_empty() {
            root.to_path_buf()
        } else {
            root.join(rel)
        };
        for e in std::fs::read_dir(&here).map_err(|e| io(&here, e))? {
            let e = e.map_err(|e| io(&here, e))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let path = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let kind = e.file_type().map_err(|err| io(&e.path(), err))?;
            if kind.is_dir() {
                walk(root, &path, out)?;
            } else if path != MANIFEST {
                out.insert(path);
            }
        }
        Ok(())
    }
    let mut out = BTreeSet::new();
    walk(dir, "", &mut out)?;
    Ok(out)
}

/// `path` relative to `dir`, if it lies inside it.
fn relative_to(dir: &Path, path: &Path) -> Option<String> {
    let dir = std::path::absolute(dir).ok()?;
    let path = std::path::absolute(path).ok()?;
    let rel = path.strip_prefix(&dir).ok()?;
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    (!parts.is_empty()).then(|| parts.join("/"))
}

impl OutDir {
    /// Claim `dir` for `command` (see the [module](self) for the policy). `inputs` are files the
    /// command reads, which may lie in the folder: they are neither removed nor foreign.
    ///
    /// Returns the folder and notes for the user (the foreign files kept by `force`).
    ///
    /// # Errors
    /// [`DssError::Io`] naming the folder: it is not a directory, cannot be read or written, or
    /// holds foreign files and `force` is false (the message names them and the way out).
    pub fn claim(
        dir: &Path,
        command: &str,
        inputs: &[&Path],
        force: bool,
    ) -> Result<(OutDir, Vec<String>), DssError> {
        let mut notes = Vec::new();
        if dir.exists() && !dir.is_dir() {
            return Err(io(
                dir,
                std::io::Error::new(
                    ErrorKind::AlreadyExists,
                    "exists and is not a directory (the output must be a folder)",
                ),
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let present = files_below(dir)?;
        let manifest_path = dir.join(MANIFEST);
        let manifest: Option<Manifest> = match std::fs::read_to_string(&manifest_path) {
            Ok(text) => serde_json::from_str(&text).ok(),
            Err(e) if e.kind() == ErrorKind::NotFound => None,
            Err(e) => return Err(io(&manifest_path, e)),
        };
        let inputs: BTreeSet<String> = inputs.iter().filter_map(|p| relative_to(dir, p)).collect();
        let ours: BTreeSet<&str> = manifest
            .iter()
            .flat_map(|m| m.files.iter().map(String::as_str))
            .collect();
        let stale: Vec<&String> = present
            .iter()
            .filter(|f| ours.contains(f.as_str()) && !inputs.contains(*f))
            .collect();
        let foreign: Vec<&String> = present
            .iter()
            .filter(|f| !ours.contains(f.as_str()) && !inputs.contains(*f))
            .collect();
        if !foreign.is_empty() {
            let mut names: Vec<&str> = foreign.iter().take(NAMED).map(|s| s.as_str()).collect();
            let more = foreign.len().saturating_sub(NAMED);
            let more = if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            };
            let why = match &manifest {
                Some(m) if !m.complete => format!(
                    " (an earlier `dss {}` there did not finish and could not record its files)",
                    m.command
                ),
                Some(_) => String::new(),
                None if manifest_path.exists() => format!(" ({MANIFEST} is unreadable)"),
                None => format!(" (no {MANIFEST}: not a folder dss wrote)"),
            };
            if !force {
                names.sort_unstable();
                return Err(io(
                    dir,
                    std::io::Error::new(
                        ErrorKind::AlreadyExists,
                        format!(
                            "the output folder holds files that dss did not write there: {}{more}{why}; choose another --out, move them away, or pass --force to write beside them (they are kept)",
                            names.join(", ")
                        ),
                    ),
                ));
            }
            notes.push(format!(
                "{}: --force: writing beside files dss did not write there (kept): {}{more}",
                dir.display(),
                names.join(", ")
            ));
        }
        if let Some(m) = manifest
            .as_ref()
            .filter(|m| m.irreplaceable && !stale.is_empty())
        {
            let names: Vec<&str> = stale.iter().take(NAMED).map(|s| s.as_str()).collect();
            if !force {
                return Err(io(
                    dir,
                    std::io::Error::new(
                        ErrorKind::AlreadyExists,
                        format!(
                            "the output folder holds the record of a real-time test (`dss {}`: {}), which cannot be made again; choose another --out, or pass --force to replace it",
                            m.command,
                            names.join(", ")
                        ),
                    ),
                ));
            }
            notes.push(format!(
                "{}: --force: replacing the record of an earlier real-time test",
                dir.display()
            ));
        }
        let mut parents = BTreeSet::new();
        for f in &stale {
            let p = dir.join(f.as_str());
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == ErrorKind::NotFound => {}
                Err(e) => return Err(io(&p, e)),
            }
            let mut q = p.parent();
            while let Some(d) = q {
                if d == dir {
                    break;
                }
                parents.insert(d.to_path_buf());
                q = d.parent();
            }
        }
        // Folders the old files were in, deepest first, where they are now empty.
        for d in parents.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
        let not_ours: BTreeSet<String> = foreign
            .into_iter()
            .cloned()
            .chain(inputs.iter().cloned())
            .collect();
        let out = OutDir {
            dir: dir.to_path_buf(),
            command: command.to_string(),
            not_ours,
        };
        out.write_manifest(&Manifest {
            command: command.to_string(),
            complete: false,
            files: Vec::new(),
            irreplaceable: false,
        })?;
        Ok((out, notes))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Record every file that appeared in the folder since the claim as this run's;
    /// `irreplaceable`: they are a real-time test's record, which a later claim does not replace
    /// unless forced.
    ///
    /// # Errors
    /// [`DssError::Io`]: the folder cannot be read or the manifest written.
    pub fn finish(&self, irreplaceable: bool) -> Result<Vec<String>, DssError> {
        let files: Vec<String> = files_below(&self.dir)?
            .into_iter()
            .filter(|f| !self.not_ours.contains(f))
            .collect();
        self.write_manifest(&Manifest {
            command: self.command.clone(),
            complete: true,
            files: files.clone(),
            irreplaceable,
        })?;
        Ok(files)
    }

    fn write_manifest(&self, m: &Manifest) -> Result<(), DssError> {
        let path = self.dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(m).map_err(|e| DssError::Other(e.to_string()))?;
        std::fs::write(&path, text + "\n").map_err(|e| io(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(dir: &Path, rel: &str) {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, rel).unwrap();
    }

    fn listing(dir: &Path) -> Vec<String> {
        files_below(dir).unwrap().into_iter().collect()
    }

    #[test]
    fn a_new_or_empty_folder_is_claimed_and_its_files_recorded() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("a/b");
        let (out, notes) = OutDir::claim(&dir, "simulate", &[], false).unwrap();
        assert!(notes.is_empty());
        touch(&dir, "timeseries.csv");
        touch(&dir, "figs/time-history.png");
        assert_eq!(
            out.finish(false).unwrap(),
            ["figs/time-history.png", "timeseries.csv"]
        );
        let m: Manifest =
            serde_json::from_str(&std::fs::read_to_string(dir.join(MANIFEST)).unwrap()).unwrap();
        assert!(m.complete && m.command == "simulate" && m.files.len() == 2);
    }

    #[test]
    fn the_files_of_an_earlier_run_are_removed_and_only_the_new_ones_stay() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let (out, _) = OutDir::claim(dir, "run", &[], false).unwrap();
        touch(dir, "timeseries.csv");
        touch(dir, "summary.json");
        touch(dir, "time-history.png");
        touch(dir, "cases/hs/hysteresis.svg");
        out.finish(false).unwrap();
        // A second run (another command) that draws no figures.
        let (out, notes) = OutDir::claim(dir, "simulate", &[], false).unwrap();
        assert!(notes.is_empty());
        assert!(listing(dir).is_empty(), "{:?}", listing(dir));
        assert!(!dir.join("cases").exists(), "emptied folders go too");
        touch(dir, "timeseries.csv");
        touch(dir, "summary.json");
        assert_eq!(
            out.finish(false).unwrap(),
            ["summary.json", "timeseries.csv"]
        );
        assert_eq!(listing(dir), ["summary.json", "timeseries.csv"]);
    }

    #[test]
    fn foreign_files_refuse_the_folder_unless_forced_and_are_never_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        touch(dir, "notes.txt");
        touch(dir, "old/timeseries.csv");
        let e = OutDir::claim(dir, "sweep", &[], false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("notes.txt")
                && e.contains("old/timeseries.csv")
                && e.contains("--force")
                && e.contains(&dir.display().to_string()),
            "{e}"
        );
        assert!(
            !dir.join(MANIFEST).exists(),
            "a refused folder is not touched"
        );
        let (out, notes) = OutDir::claim(dir, "sweep", &[], true).unwrap();
        assert!(
            notes.len() == 1 && notes[0].contains("notes.txt"),
            "{notes:?}"
        );
        touch(dir, "sweep.csv");
        assert_eq!(out.finish(false).unwrap(), ["sweep.csv"]);
        // The next run removes its own file only, and is still refused for the foreign ones.
        assert!(OutDir::claim(dir, "sweep", &[], false).is_err());
        OutDir::claim(dir, "sweep", &[], true).unwrap();
        assert_eq!(listing(dir), ["notes.txt", "old/timeseries.csv"]);
    }

    #[test]
    fn a_run_that_did_not_finish_leaves_files_that_are_not_deleted() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let (_killed, _) = OutDir::claim(dir, "run", &[], false).unwrap();
        touch(dir, "timeseries.csv"); // the log of a test that never finished
        let e = OutDir::claim(dir, "run", &[], false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("timeseries.csv") && e.contains("did not finish"),
            "{e}"
        );
        assert!(dir.join("timeseries.csv").exists());
    }

    #[test]
    fn inputs_inside_the_folder_are_kept_and_not_recorded() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        touch(dir, "record.csv"); // written by `dss rig identify-test --out DIR/record.csv`
        let input = dir.join("record.csv");
        let (out, _) = OutDir::claim(dir, "identify", &[&input], false).unwrap();
        touch(dir, "identified.toml");
        assert_eq!(out.finish(false).unwrap(), ["identified.toml"]);
        let (out, _) = OutDir::claim(dir, "identify", &[&input], false).unwrap();
        assert_eq!(listing(dir), ["record.csv"]);
        out.finish(false).unwrap();
        // Another command there: the record is not its input, so it is foreign.
        assert!(OutDir::claim(dir, "simulate", &[], false).is_err());
    }

    #[test]
    fn a_real_time_record_is_replaced_only_when_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let (out, _) = OutDir::claim(dir, "run", &[], false).unwrap();
        touch(dir, "timeseries.csv");
        out.finish(true).unwrap();
        let e = OutDir::claim(dir, "run", &[], false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("real-time test") && e.contains("timeseries.csv"),
            "{e}"
        );
        assert!(dir.join("timeseries.csv").exists());
        let (out, notes) = OutDir::claim(dir, "run", &[], true).unwrap();
        assert!(notes[0].contains("replacing"), "{notes:?}");
        assert!(listing(dir).is_empty());
        out.finish(false).unwrap();
        // A dry run's summary is not irreplaceable.
        OutDir::claim(dir, "run", &[], false).unwrap();
    }

    #[test]
    fn a_file_is_not_a_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("x");
        std::fs::write(&f, "").unwrap();
        let e = OutDir::claim(&f, "simulate", &[], false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a directory"), "{e}");
    }
}
