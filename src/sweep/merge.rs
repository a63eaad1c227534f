//! Merging the trials files of a sharded sweep into the file one unsharded run writes. Only
//! a complete, consistent set merges: every file must match its manifest byte for byte, all
//! must come from the same sweep (version, seed, plan, flow parameters, backend, shard
//! count), every shard must be there exactly once, and each must hold exactly its shard's rows.

use std::path::PathBuf;

use super::files::{Ending, read_trials};
use super::journal::check_hash;
use super::manifest::{MergedPart, SweepManifest};
use super::trials::Row;
use crate::error::{Error, Result};

/// A merged sweep: its rows in canonical order and the manifest of the whole.
pub struct Merged<R> {
    pub rows: Vec<R>,
    pub manifest: SweepManifest,
}

fn shard_name(m: &SweepManifest) -> String {
    m.shard.map_or("the whole sweep".to_string(), |s| format!("shard {}/{}", s.index, s.count))
}

/// The manifests of `parts`, each read beside its file: what `merge` reads first, to know
/// which kind of sweep it merges.
pub fn part_manifests(parts: &[PathBuf]) -> Result<Vec<SweepManifest>> {
    if parts.is_empty() {
        return Err(Error::Input("merge needs at least one trials file".into()));
    }
    parts.iter().map(|p| SweepManifest::read_beside(p)).collect()
}

/// Merges `parts` (with their manifests, from `part_manifests`), refusing (with the file and
/// the problem named) anything but a complete, consistent set of shards.
pub fn merge_parts<R: Row>(
    parts: &[PathBuf],
    read: Vec<SweepManifest>,
    command: Option<Vec<String>>,
) -> Result<Merged<R>> {
    let Some(first_path) = parts.first() else {
        return Err(Error::Input("merge needs at least one trials file".into()));
    };
    let mut manifests = Vec::with_capacity(parts.len());
    for (p, m) in parts.iter().zip(read) {
        if m.output != "sweep trials" {
            let why = if m.output == "sweep journal" {
                "the journal of an unfinished sweep: finish it with --resume first"
            } else {
                "not a trials file"
            };
            return Err(Error::Input(format!("{}: {why} (its manifest says '{}')", p.display(), m.output)));
        }
        check_hash(p, &m)?;
        manifests.push(m);
    }
    // A whole sweep merges only alone.
    if let Some(i) = manifests.iter().position(|m| m.shard.is_none())
        && parts.len() > 1
    {
        return Err(Error::Input(format!(
            "{}: holds the whole sweep, not a shard; merged with other files its rows would appear twice",
            parts[i].display()
        )));
    }
    let first = &manifests[0];
    // Then one sweep, every shard of it exactly once.
    for (p, m) in parts.iter().zip(&manifests).skip(1) {
        let d = m.differences(first, true);
        if !d.is_empty() {
            return Err(Error::Input(format!(
                "{}: not from the same sweep as {} ({})",
                p.display(),
                first_path.display(),
                d.join(", ")
            )));
        }
    }
    if let Some(count) = first.shard.map(|s| s.count) {
        let mut owner: Vec<Option<usize>> = vec![None; count as usize];
        for (i, m) in manifests.iter().enumerate() {
            let index = m.shard.map_or(0, |s| s.index) as usize;
            if let Some(j) = owner[index] {
                return Err(Error::Input(format!(
                    "{} and {} are both shard {index}/{count}",
                    parts[j].display(),
                    parts[i].display()
                )));
            }
            owner[index] = Some(i);
        }
        let missing: Vec<String> = owner
            .iter()
            .enumerate()
            .filter(|(_, o)| o.is_none())
            .map(|(i, _)| format!("{i}/{count}"))
            .collect();
        if !missing.is_empty() {
            return Err(Error::Input(format!(
                "shard{} {} of the sweep {} missing: a merge needs all {count}",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                if missing.len() > 1 { "are" } else { "is" }
            )));
        }
    }
    let mut rows = Vec::new();
    let mut merged_from = Vec::with_capacity(parts.len());
    for (p, m) in parts.iter().zip(&manifests) {
        let got: Vec<R> = read_trials(p, m, Ending::Whole)?;
        let mut keys: Vec<_> = got.iter().map(R::key).collect();
        keys.sort_by(|a, b| a.canonical_cmp(b));
        let plan = m.plan()?;
        let expected = plan.row_keys(&plan.shard_units(m.shard_pair()));
        let same = keys.len() == expected.len()
            && keys.iter().zip(&expected).all(|(a, b)| a.canonical_cmp(b).is_eq());
        if !same {
            return Err(Error::Input(format!(
                "{}: does not hold exactly the rows of {} ({} rows, {} expected)",
                p.display(),
                shard_name(m),
                got.len(),
                expected.len()
            )));
        }
        merged_from.push(MergedPart {
            file: p.display().to_string(),
            shard: m.shard,
            sha256: m.sha256.clone().unwrap_or_default(),
        });
        rows.extend(got);
    }
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    let mut manifest = first.clone();
    manifest.command = command;
    manifest.shard = None;
    manifest.units = manifest.plan()?.units().len() as u64;
    manifest.rows = None;
    manifest.sha256 = None;
    manifest.merged_from = merged_from;
    Ok(Merged { rows, manifest })
}
