//! Running a sweep with a journal: its manifest `OUT.partial.json` first, then rows appended
//! to `OUT.partial` as batches finish, so that an interrupted sweep can resume where it
//! stopped — and only a sweep with the same parameters, seed, backend and shard.
//!
//! A resume keeps no row it cannot vouch for:
//! * the journal is sealed: `OUT.partial.sha256` holds, for each row, the SHA-256 of the
//!   previous row's digest and the row (the first row's previous digest: the journal
//!   manifest's). A row whose digest differs is refused (the journal was changed); rows
//!   after the last digest (an interruption between the two writes, or a journal made by
//!   hand) are recomputed. The chain catches changes by anything but someone who recomputes
//!   it, as the manifest's SHA-256 does for a finished file.
//! * what the chain cannot catch, a rerun can: before the sweep goes on, `RERUN_SAMPLE`
//!   kept rows, drawn anew by each run, are computed again and must be the same bytes (a
//!   sweep's rows are deterministic for one backend, which the manifest pins). A row edited
//!   with its digests recomputed is caught with the sample's odds; every edit is caught by
//!   `navfield sweep` without `--resume`.

use std::hash::BuildHasher;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::files::{Ending, read_trials};
use super::manifest::{SweepManifest, journal_path, manifest_path};
use crate::error::{Error, Result};
use crate::output::file_sha256;
use crate::provenance::sha256_hex;
use navfield_analysis::sweep::plan::RowKey;
use navfield_analysis::sweep::plan::Unit;
use navfield_analysis::sweep::trials::Row;

/// How many kept rows a resume computes again to compare.
const RERUN_SAMPLE: usize = 8;

/// The seal of a journal: one digest a row.
fn seal_path(journal: &Path) -> PathBuf {
    let mut s = journal.as_os_str().to_owned();
    s.push(".sha256");
    PathBuf::from(s)
}

/// The files of the journal `path`: its seal, its rows and its manifest.
fn journal_files(path: &Path) -> [PathBuf; 3] {
    [seal_path(path), path.to_path_buf(), manifest_path(path)]
}

/// The digest that seals `line` after the digest `previous`.
fn next_digest(previous: &str, line: &str) -> String {
    sha256_hex(format!("{previous}\n{line}").as_bytes())
}

/// The journal `path`'s rows that its seal vouches for, in order: refused where a digest
/// differs, cut after the last digest.
fn sealed<R: Row>(path: &Path, rows: Vec<R>, with_eta: bool) -> Result<Vec<R>> {
    let meta = manifest_path(path);
    let seed = sha256_hex(&std::fs::read(&meta).map_err(|e| Error::io(&meta, e))?);
    let seal = seal_path(path);
    let text = match std::fs::read(&seal) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(Error::io(&seal, e)),
    };
    // Only whole lines count: the last may be torn by an interruption.
    let digests: Vec<&str> = text.split_inclusive('\n').filter_map(|l| l.strip_suffix('\n')).collect();
    let mut previous = seed;
    let mut kept = Vec::with_capacity(rows.len().min(digests.len()));
    for (i, (row, digest)) in rows.into_iter().zip(digests).enumerate() {
        let line = row.line(with_eta);
        let expected = next_digest(&previous, &line);
        if digest != expected {
            return Err(Error::input(format!(
                "--resume: {} line {}, '{line}', is not the row the sweep wrote (its digest in {} differs): the journal was changed; run without --resume to start again",
                path.display(),
                i + 2,
                seal.display()
            )));
        }
        previous = expected;
        kept.push(row);
    }
    Ok(kept)
}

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
        let rows = match ending {
            Ending::Whole => rows,
            Ending::MayBeTorn => sealed(&path, rows, manifest.eta.len() > 1)?,
        };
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
    file: Option<JournalFiles>,
    with_eta: bool,
    rows: usize,
}

/// A journal's rows and their seal, with the last digest written.
struct JournalFiles {
    path: PathBuf,
    rows: std::io::BufWriter<std::fs::File>,
    seal: std::io::BufWriter<std::fs::File>,
    last: String,
}

/// Creates `path` for writing, through a buffer.
fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>> {
    Ok(std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::io(path, e))?))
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
        let text =
            serde_json::to_string_pretty(&m.to_json()).map_err(|e| Error::internal(e.to_string()))? + "\n";
        std::fs::write(&meta, &text).map_err(|e| Error::io(&meta, e))?;
        let mut rows = create(&path)?;
        writeln!(rows, "{}", R::header(with_eta)).map_err(|e| Error::io(&path, e))?;
        let seal = create(&seal_path(&path))?;
        let last = sha256_hex(text.as_bytes());
        let mut j = Journal { file: Some(JournalFiles { path, rows, seal, last }), with_eta, rows: 0 };
        j.append(kept)?;
        Ok(j)
    }

    /// Appends rows and flushes them, then their digests, so an interruption loses at most
    /// a torn last line (and rows written but not sealed, which a resume recomputes).
    pub fn append<R: Row>(&mut self, rows: &[R]) -> Result<()> {
        if let Some(f) = &mut self.file {
            let lines: Vec<String> = rows.iter().map(|r| r.line(self.with_eta)).collect();
            let seal = seal_path(&f.path);
            for line in &lines {
                writeln!(f.rows, "{line}").map_err(|e| Error::io(&f.path, e))?;
            }
            f.rows.flush().map_err(|e| Error::io(&f.path, e))?;
            for line in &lines {
                f.last = next_digest(&f.last, line);
                writeln!(f.seal, "{}", f.last).map_err(|e| Error::io(&seal, e))?;
            }
            f.seal.flush().map_err(|e| Error::io(&seal, e))?;
        }
        self.rows += rows.len();
        Ok(())
    }

    /// Removes the journal, its seal and its manifest: the sweep's outputs are in place.
    pub fn remove(self) -> Result<()> {
        let Some(JournalFiles { path, rows, seal, .. }) = self.file else { return Ok(()) };
        drop((rows, seal));
        for p in journal_files(&path) {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
        Ok(())
    }

    /// Removes the journal, its seal and its manifest now (what removal fails on stays: it
    /// was refused already); nothing more is written.
    fn discard(&mut self) {
        if let Some(JournalFiles { path, rows, seal, .. }) = self.file.take() {
            drop((rows, seal));
            for p in journal_files(&path) {
                let _ = std::fs::remove_file(&p);
            }
        }
        self.rows = 0;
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
    if let Some(mismatch) = rerun_sample(&kept, run)? {
        // `start` has already sealed the kept rows anew: a journal left behind would carry
        // the changed row past the seal next time.
        journal.discard();
        return Err(Error::input(mismatch));
    }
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

/// Computes `RERUN_SAMPLE` of the `kept` rows again, drawn at random, and says how the first
/// that differs does: what neither the journal's seal nor a finished file's SHA-256 can
/// vouch for (someone who recomputed them) the computation can.
fn rerun_sample<R: Row>(kept: &[R], run: &RunUnits<R>) -> Result<Option<String>> {
    // A fresh random state draws a new sample each run, so no sample can be foreseen.
    let draw = std::collections::hash_map::RandomState::new();
    let mut order: Vec<usize> = (0..kept.len()).collect();
    order.sort_by_key(|&i| draw.hash_one(i));
    let sample: Vec<&R> = order.iter().take(RERUN_SAMPLE).map(|&i| &kept[i]).collect();
    if sample.is_empty() {
        return Ok(None);
    }
    let keys: Vec<RowKey> = sample.iter().map(|r| r.key()).collect();
    let mut units: Vec<Unit> = keys.iter().map(|k| Unit { m: k.m, trial: k.trial }).collect();
    units.sort();
    units.dedup();
    let again = run(&units, &|k| !keys.iter().any(|s| s.canonical_cmp(k).is_eq()))?;
    for row in sample {
        let line = row.line(true);
        let rerun = again.iter().find(|r| r.key().canonical_cmp(&row.key()).is_eq()).map(|r| r.line(true));
        if rerun.as_deref() != Some(line.as_str()) {
            return Ok(Some(format!(
                "--resume: the kept row '{line}' is not what computing it again gives ('{}'): the journal or the earlier output was changed; run without --resume to start again",
                rerun.unwrap_or_default()
            )));
        }
    }
    Ok(None)
}
