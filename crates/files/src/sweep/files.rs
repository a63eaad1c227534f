//! The files a sweep writes: `trials.csv` with its manifest, the summary CSV with its
//! manifest, and reading trials files back (for `--resume` and `merge`).

use std::io::{BufRead, Read};
use std::path::Path;

use super::manifest::{SweepManifest, manifest_path};
use crate::error::{Error, Result};
use crate::output::OutputSet;
use navfield_analysis::sweep::trials::Row;

/// Stages `path` (rows in canonical order) and its manifest `path.json` (with the row count
/// and the CSV's SHA-256 filled in). Both must have been declared.
pub fn write_trials<R: Row>(
    outputs: &mut OutputSet,
    path: &Path,
    rows: &[R],
    manifest: &SweepManifest,
) -> Result<SweepManifest> {
    let with_eta = manifest.eta.len() > 1;
    let digest = outputs.write_hashed(path, |w| {
        writeln!(w, "{}", R::header(with_eta))?;
        rows.iter().try_for_each(|r| writeln!(w, "{}", r.line(with_eta)))
    })?;
    let mut m = manifest.clone();
    m.output = "sweep trials".into();
    m.rows = Some(rows.len() as u64);
    m.sha256 = Some(digest);
    outputs.write_json(&manifest_path(path), &m.to_json())?;
    Ok(m)
}

/// Stages the summary CSV `text` (`rows` data lines) and its manifest `path.json`.
pub fn write_summary(
    outputs: &mut OutputSet,
    path: &Path,
    text: &str,
    rows: usize,
    manifest: &SweepManifest,
) -> Result<()> {
    outputs.write(path, |w| w.write_all(text.as_bytes()))?;
    let mut m = manifest.clone();
    m.output = "sweep summary".into();
    m.rows = Some(rows as u64);
    m.sha256 = Some(crate::provenance::sha256_hex(text.as_bytes()));
    outputs.write_json(&manifest_path(path), &m.to_json())
}

/// How a trials file may end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// A finished file: every line whole.
    Whole,
    /// A journal: its last line may be torn by an interruption, and is then dropped.
    MayBeTorn,
}

const MAX_LINE: u64 = 4096;

/// The rows of a trials file written for `manifest`'s sweep.
pub fn read_trials<R: Row>(path: &Path, manifest: &SweepManifest, ending: Ending) -> Result<Vec<R>> {
    let with_eta = manifest.eta.len() > 1;
    let expect = R::header(with_eta);
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut r = std::io::BufReader::new(f);
    let mut rows = Vec::new();
    let mut line = String::new();
    let mut number = 0usize;
    loop {
        line.clear();
        // No row is near this long: a bound keeps a garbage file from filling the memory.
        let n = (&mut r).take(MAX_LINE).read_line(&mut line).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        number += 1;
        let whole = line.ends_with('\n');
        let text = line.trim_end_matches('\n');
        if number == 1 {
            if !whole && ending == Ending::MayBeTorn {
                break;
            }
            if text != expect || !whole {
                return Err(Error::input(format!(
                    "{}: header '{text}' is not this sweep's '{expect}'",
                    path.display()
                )));
            }
            continue;
        }
        match R::parse(text, &manifest.k, &manifest.eta) {
            Some(row) if whole => rows.push(row),
            // Only an interrupted journal's last line may be cut.
            _ if !whole && ending == Ending::MayBeTorn => break,
            _ => {
                return Err(Error::input(format!(
                    "{}: line {number} is not a whole trial row{}",
                    path.display(),
                    if whole { "" } else { " (the file is cut)" }
                )));
            }
        }
    }
    if number == 0 && ending == Ending::Whole {
        return Err(Error::input(format!("{}: empty, not a trials file", path.display())));
    }
    Ok(rows)
}
