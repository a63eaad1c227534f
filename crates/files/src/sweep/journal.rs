//! Running a sweep with a journal: its manifest `OUT.partial.json` first, then rows appended
//! to `OUT.partial` as batches finish, so that an interrupted sweep can resume where it
//! stopped — and only a sweep with the same parameters, seed, backend and shard.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::files::{Ending, read_trials};
use super::manifest::{SweepManifest, journal_path, manifest_path};
use crate::error::{Error, Result};
use crate::output::file_sha256;
use navfield_analysis::sweep::plan::RowKey;
use navfield_analysis::sweep::plan::Unit;
use navfield_analysis::sweep::trials::Row;

/// The rows a resumed sweep keeps: those in `out` (a finished earlier run) and in its journal,
/// each file checked against its manifest and against `manifest`, the command's. A file made
/// by another sweep is refused, naming what differs.
pub fn resumable_rows<R: Row>(out: &Path, manifest: &SweepManifest) -> Result<Vec<R>> {
    let plan = manifest.plan()?;
    let keys = plan.row_keys(&plan.shard_units(manifest.shard_pair()));
    let mut done = Vec::new();
    for (path, ending) in [(out.to_path_buf(), Ending::Whole), (journal_path(out), Ending::MayBeTorn)] {
        if !path.exists() {
            continue;
        }
        let theirs = SweepManifest::read_beside(&path)?;
        let differs = theirs.differences(manifest, false);
        if !differs.is_empty() {
            return Err(Error::input(format!(
                "--resume: {} was made with other parameters ({}: the file's, then this command's); run with the same ones, or without --resume to start again",
                path.display(),
                differs.join(", ")
            )));
        }
        if ending == Ending::Whole {
            check_hash(&path, &theirs)?;
        }
        let rows: Vec<R> = read_trials(&path, &theirs, ending)?;
        if let Some(r) = rows.iter().find(|r| keys.binary_search_by(|k| k.canonical_cmp(&r.key())).is_err()) {
            return Err(Error::input(format!(
                "{}: row '{}' is not part of this sweep",
                path.display(),
                r.line(manifest.eta.len() > 1)
            )));
        }
        done.extend(rows);
    }
    done.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    done.dedup_by(|a, b| a.key().canonical_cmp(&b.key()).is_eq());
    Ok(done)
}

/// Refuses a finished file whose bytes are not those its manifest records.
pub fn check_hash(path: &Path, manifest: &SweepManifest) -> Result<()> {
    let Some(expected) = &manifest.sha256 else {
        return Err(Error::input(format!("{}: its manifest records no SHA-256", path.display())));
    };
    if &file_sha256(path)? != expected {
        return Err(Error::input(format!(
            "{}: its bytes are not those its manifest {} records (SHA-256 differs): the file was cut or changed after it was written",
            path.display(),
            manifest_path(path).display()
        )));
    }
    Ok(())
}

/// The journal of a running sweep. An `--out` that is not a regular file (`/dev/null`, a
/// FIFO) has none: nothing can be created beside it.
pub struct Journal {
    file: Option<(PathBuf, std::io::BufWriter<std::fs::File>)>,
    with_eta: bool,
    rows: usize,
}

impl Journal {
    /// Starts the journal of `out`: its manifest, then the header and the rows kept from
    /// before.
    pub fn start<R: Row>(out: &Path, manifest: &SweepManifest, kept: &[R]) -> Result<Journal> {
        let with_eta = manifest.eta.len() > 1;
        if crate::output::is_special(out) {
            return Ok(Journal { file: None, with_eta, rows: 0 });
        }
        let path = journal_path(out);
        let mut m = manifest.clone();
        m.output = "sweep journal".into();
        let meta = manifest_path(&path);
        let text = serde_json::to_string_pretty(&m.to_json()).map_err(|e| Error::internal(e.to_string()))?;
        std::fs::write(&meta, text + "\n").map_err(|e| Error::io(&meta, e))?;
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| Error::io(&path, e))?);
        writeln!(w, "{}", R::header(with_eta)).map_err(|e| Error::io(&path, e))?;
        let mut j = Journal { file: Some((path, w)), with_eta, rows: 0 };
        j.append(kept)?;
        Ok(j)
    }

    /// Appends rows and flushes them, so an interruption loses at most a torn last line.
    pub fn append<R: Row>(&mut self, rows: &[R]) -> Result<()> {
        if let Some((path, w)) = &mut self.file {
            for r in rows {
                writeln!(w, "{}", r.line(self.with_eta)).map_err(|e| Error::io(&*path, e))?;
            }
            w.flush().map_err(|e| Error::io(&*path, e))?;
        }
        self.rows += rows.len();
        Ok(())
    }

    /// Removes the journal and its manifest: the sweep's outputs are in place.
    pub fn remove(self) -> Result<()> {
        let Some((path, w)) = self.file else { return Ok(()) };
        drop(w);
        std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        let meta = manifest_path(&path);
        std::fs::remove_file(&meta).map_err(|e| Error::io(&meta, e))
    }

    /// After a failure: a journal with no rows helps no resume, so it goes; one with rows stays.
    pub fn keep_if_useful(self) {
        if self.rows == 0 {
            let _ = self.remove();
        }
    }
}

/// Computes the rows of some units, skipping the row keys the second argument says are done.
pub type RunUnits<'a, R> = dyn Fn(&[Unit], &dyn Fn(&RowKey) -> bool) -> Result<Vec<R>> + 'a;

/// Runs what `kept` lacks of the sweep's `units`, `per_chunk` units at a time (so an
/// interruption loses little), appending each chunk's rows to the journal; `progress` gets the units done
/// and the total. Returns every row, kept and new, in canonical order.
pub fn run_sweep<R: Row>(
    units: &[Unit],
    per_chunk: usize,
    run: &RunUnits<R>,
    journal: &mut Journal,
    kept: Vec<R>,
    progress: &dyn Fn(usize, usize),
) -> Result<Vec<R>> {
    let per_chunk = per_chunk.max(1);
    let is_done = |k: &RowKey| kept.binary_search_by(|r| r.key().canonical_cmp(k)).is_ok();
    let mut rows = Vec::new();
    for (n, chunk) in units.chunks(per_chunk).enumerate() {
        let new = run(chunk, &is_done)?;
        journal.append(&new)?;
        rows.extend(new);
        progress(((n + 1) * per_chunk).min(units.len()), units.len());
    }
    rows.extend(kept);
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    Ok(rows)
}
